// The model pipeline on the real PCL room scan (label data): Point Cloud Library registration tutorial data, BSD-3.
#include "model/model_build.h"

#include "core/context.h"
#include "io/scan_reader.h"
#include "test_data.h"

#include <gtest/gtest.h>

#include <iostream>

namespace {

/// fromSpacing false: the voxel of the default density alone (3.16 cm), as before the scan's spacing could coarsen it.
host::ModelBuild buildFrom(const std::vector<host::ScanInput>& scans, bool fromSpacing = false) {
    host::Context ctx;
    auto cloud = host::readScans(ctx, {}, scans);
    EXPECT_TRUE(cloud.ok()) << cloud.error().message;
    host::ModelConfig cfg; // defaults: 1000 points/m², 20°, 3 voxels
    cfg.voxelFromSpacing = fromSpacing;
    auto built = host::buildEnvironmentModel(ctx, cfg, *cloud);
    EXPECT_TRUE(built.ok()) << built.error().message;
    return std::move(built).value();
}

} // namespace

TEST(ModelData, PclRoomFloorIsTheLargestWalkSurfaceAndTheCeilingIsNone) {
    const auto path = testsupport::dataFile("scans/pcl_room/room_scan1.pcd");
    WS_REQUIRE_DATA(path);
    const auto b = buildFrom({{path, {}, {}}});
    const auto& m = b.model;
    ASSERT_FALSE(m.surfaces.empty());
    const auto& floor = m.surfaces[0];
    const double floorZ = double(floor.centroid.z) + m.origin.z;
    std::cout << "floor: " << floor.area << " m², mean z " << floorZ << " m, " << m.surfaces.size() << " surfaces\n";
    EXPECT_NEAR(floorZ, -1.3, 0.1) << "the data README puts the floor near z = -1.35 m";
    for (size_t s = 1; s < m.surfaces.size(); ++s) EXPECT_LT(m.surfaces[s].area, floor.area);
    // No walk surface at ceiling height (1.6–1.7 m), and no ceiling voxel is a walk point.
    for (const auto& s : m.surfaces) EXPECT_LT(double(s.zMax) + m.origin.z, 1.0) << "surface " << s.id;
    size_t ceilingVoxels = 0;
    for (size_t i = 0; i < m.size(); ++i)
        if (double(m.points[i].z) + m.origin.z > 1.45) {
            ++ceilingVoxels;
            EXPECT_EQ(m.isWalk[i], 0);
        }
    EXPECT_GT(ceilingVoxels, 1000u) << "the ceiling is in the scan";
}

// `walkscan model`'s own default: the scan is sparser than 1000 points/m² over most of its surface (coverage spacing
// 0.10 m), so the voxel comes from its spacing, and the floor is one walk surface of the room's size (about 17 m²,
// against 4.8 m² as the largest of several at 3.16 cm), still the largest, with none at ceiling height.
TEST(ModelData, PclRoomFloorIsOneSurfaceAtTheVoxelOfItsSpacing) {
    const auto path = testsupport::dataFile("scans/pcl_room/room_scan1.pcd");
    WS_REQUIRE_DATA(path);
    const auto b = buildFrom({{path, {}, {}}}, true);
    const auto& m = b.model;
    EXPECT_EQ(m.voxelFrom, "spacing");
    EXPECT_GT(m.voxelSize, 0.05);
    ASSERT_FALSE(m.surfaces.empty());
    EXPECT_NEAR(double(m.surfaces[0].centroid.z) + m.origin.z, -1.3, 0.1);
    EXPECT_GT(m.surfaces[0].area, 15.0);
    for (const auto& s : m.surfaces) EXPECT_LT(double(s.zMax) + m.origin.z, 1.0) << "surface " << s.id;
}

TEST(ModelData, PclRoomAtAMillionMetresGivesTheSameModel) {
    const auto path = testsupport::dataFile("scans/pcl_room/room_scan1.pcd");
    WS_REQUIRE_DATA(path);
    glm::dmat4 shift(1.0);
    shift[3] = glm::dvec4(1e6, 2e6, 1e6, 1);
    const auto a = buildFrom({{path, {}, {}}});
    const auto b = buildFrom({{path, shift, {}}});
    ASSERT_EQ(a.model.size(), b.model.size());
    EXPECT_EQ(a.model.points, b.model.points);
    EXPECT_EQ(a.model.normals, b.model.normals);
    EXPECT_EQ(a.model.isWalk, b.model.isWalk);
    EXPECT_EQ(a.model.surfaceId, b.model.surfaceId);
    EXPECT_EQ(b.model.origin - a.model.origin, glm::dvec3(1e6, 2e6, 1e6));
}
