// The GPU model kernels against their CPU reference on a synthetic room (lavapipe): the same voxel set, centroids
// within 1e-5 m, normals |dot| ≥ 0.999, walk labels ≥ 99.9 % equal — the agreement criteria — on the
// single-binding path and on the chunked / split-dispatch path (down-sampling, normals and classification in chunks
// below a small binding limit, as the device's limit splits a 50-million-point cloud).
#include "../host/model/synthetic_room.h"
#include "gpu_test.h"
#include "voxel_agreement.h"

namespace {

using agreement::compare;
using testsupport::GpuTest;

void expectAgreement(const agreement::Agreement& a) {
    EXPECT_LE(a.maxCentroidError, 1e-5);
    // Both paths run the same float steps; the device's own rounding (fused multiply-adds, acos) can still put a
    // neighbourhood at a validity threshold (spread, separation) on either side: the issue allows 0.1 % of labels.
    EXPECT_LE(double(a.definedMismatch), 0.001 * double(a.voxels));
    EXPECT_EQ(a.normalsBelow, 0u) << "of " << a.normalsCompared << " normals defined on both paths";
    EXPECT_LE(double(a.labelMismatch), 0.001 * double(a.voxels));
}

} // namespace

TEST_F(GpuTest, VoxelModelKernelsMatchTheCpuReferenceWithAScanner) {
    auto room = synth::makeRoom(1500);
    expectAgreement(compare(ctx(), room.cloud, {}));
}

TEST_F(GpuTest, VoxelModelKernelsMatchWithoutAScannerAndThroughSplits) {
    auto room = synth::makeRoom(1000, {1e6, 1e6, 0}, false);
    gpu::VoxelModelConfig small;
    small.downsampleBindingBytes = 256 * 1024; // the down-sampling runs in many chunks
    small.maxGroupsPerDispatch = 7;            // every kernel dispatches in parts
    small.normalsBindingBytes = 160 * 1024;    // the normal kernels bind windows of the arrays, chunk by chunk
    const auto a = compare(ctx(), room.cloud, small, 0.04, true); // and the refined edge handling
    expectAgreement(a);
    EXPECT_GT(a.normalChunks, 2u);
}

TEST_F(GpuTest, VoxelModelKernelsMatchOnSparseScanRingsThroughTheWideSphere) {
    // Every voxel's 3-voxel sphere holds one ring: the normals all come from the wide fallback sphere.
    const auto a = compare(ctx(), synth::makeRingFloor(), {}, 0.05, true);
    expectAgreement(a);
    EXPECT_GE(double(a.normalsCompared), 0.99 * double(a.voxels));
}
