// The GPU model kernels against their CPU reference on the real PCL room scan (labels gpu, data): the issue's
// agreement criteria (the same voxel set, centroids within 1e-5 m, labels ≥ 99.9 % equal) and every normal within
// |dot| ≥ 0.999 of the reference's.
#include "gpu_test.h"
#include "test_data.h"
#include "voxel_agreement.h"

#include "io/scan_reader.h"

using testsupport::GpuTest;

TEST_F(GpuTest, VoxelModelKernelsMatchTheCpuReferenceOnThePclRoomScan) {
    const auto path = testsupport::dataFile("scans/pcl_room/room_scan1.pcd");
    WS_REQUIRE_DATA(path);
    host::Context hc;
    auto cloud = host::readScans(hc, {}, {{path, {}, {}}});
    ASSERT_TRUE(cloud.ok()) << cloud.error().message;
    for (const bool refined : {false, true}) {
        SCOPED_TRACE(refined ? "refined edges" : "default normals");
        const auto a = agreement::compare(ctx(), *cloud, {}, 0, refined); // the default density's voxel (3.16 cm)
        EXPECT_GT(a.voxels, 30000u);
        EXPECT_LE(a.maxCentroidError, 1e-5);
        // Both paths run the same float steps; the device's own rounding (fused multiply-adds, acos) can still put a
        // neighbourhood at a validity threshold (spread, separation) on either side: the issue allows 0.1 % of labels.
        EXPECT_LE(double(a.definedMismatch), 0.001 * double(a.voxels));
        EXPECT_EQ(a.normalsBelow, 0u) << "of " << a.normalsCompared << " normals defined on both paths";
        EXPECT_LE(double(a.labelMismatch), 0.001 * double(a.voxels));
    }
}
