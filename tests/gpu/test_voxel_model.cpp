// The GPU model kernels against their CPU reference on a synthetic room (lavapipe): the same voxel set, centroids
// within 1e-5 m, normals |dot| ≥ 0.999, walk labels ≥ 99.9 % equal — the agreement criteria — on the
// single-binding path and on the chunked / split-dispatch path.
#include "gpu/kernels/voxel_model.h"

#include "../host/model/synthetic_room.h"
#include "core/context.h"
#include "gpu_test.h"

#include <gtest/gtest.h>

#include <iostream>

namespace {

using testsupport::GpuTest;

struct Agreement {
    double maxCentroidError = 0;
    size_t normalsCompared = 0, normalsBelow = 0, definedMismatch = 0, labelMismatch = 0, voxels = 0;
};

Agreement compare(gpu::Context& ctx, const host::PointCloud& cloud, const gpu::VoxelModelConfig& kcfg) {
    auto kernels = gpu::VoxelModelKernels::create(ctx, kcfg);
    EXPECT_TRUE(kernels.ok()) << kernels.error().message;
    host::Context hc;
    host::ModelConfig cfg;
    cfg.grid.voxelSize = 0.04;
    cfg.device = host::Device::Cpu;
    auto cpu = host::buildEnvironmentModel(hc, cfg, cloud);
    cfg.device = host::Device::Gpu;
    auto gpu = host::buildEnvironmentModel(hc, cfg, cloud, kernels->get());
    Agreement a;
    if (!cpu.ok() || !gpu.ok()) {
        ADD_FAILURE() << (gpu.ok() ? cpu.error().message : gpu.error().message);
        return a;
    }
    const auto& c = cpu->model;
    const auto& g = gpu->model;
    EXPECT_EQ(c.voxels, g.voxels) << "the same voxel set";
    EXPECT_NE(g.device.find("gpu"), std::string::npos);
    a.voxels = c.size();
    for (size_t i = 0; i < c.size() && i < g.size(); ++i) {
        a.maxCentroidError = std::max(a.maxCentroidError, double(glm::distance(c.points[i], g.points[i])));
        const bool dc = c.normals[i] != glm::vec3(0.f), dg = g.normals[i] != glm::vec3(0.f);
        if (dc != dg) ++a.definedMismatch;
        if (dc && dg) {
            ++a.normalsCompared;
            if (std::abs(glm::dot(c.normals[i], g.normals[i])) < 0.999f) ++a.normalsBelow;
        }
        if (c.isWalk[i] != g.isWalk[i]) ++a.labelMismatch;
    }
    std::cout << "voxels " << a.voxels << ", max centroid difference " << a.maxCentroidError
              << " m, normals below |dot| 0.999: " << a.normalsBelow << " of " << a.normalsCompared
              << ", defined on one side only: " << a.definedMismatch << ", walk labels differing: " << a.labelMismatch
              << "\n";
    return a;
}

void expectAgreement(const Agreement& a) {
    EXPECT_LE(a.maxCentroidError, 1e-5);
    // Float (GPU) against double (CPU) PCA: a neighbourhood at a validity threshold (count, spread) or an edge-repair
    // tie can fall either way; the issue allows 0.1 % of labels to differ, and we hold normals to the same share.
    EXPECT_LE(double(a.normalsBelow + a.definedMismatch), 0.001 * double(a.voxels));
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
    expectAgreement(compare(ctx(), room.cloud, small));
}
