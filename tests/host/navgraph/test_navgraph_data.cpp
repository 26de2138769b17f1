// The navigation graph on real third-party data (label data): the PCL room scan and the Recast dungeon mesh.
#include "io/scan_reader.h"
#include "model/model_build.h"
#include "navgraph/navgraph.h"
#include "scenes/scenes.h"
#include "test_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <map>

namespace {

/// Share of the nodes' cylinder area (over the nodes that `keep` selects) in the largest component among them.
double largestShare(const host::NavGraph& g, const std::function<bool(const host::NavNode&)>& keep, int32_t* which) {
    std::map<int32_t, double> area;
    double total = 0;
    for (const auto& n : g.nodes) {
        if (!keep(n)) continue;
        const double a = double(n.radius) * double(n.radius);
        area[n.component] += a;
        total += a;
    }
    double best = 0;
    for (const auto& [c, a] : area)
        if (a > best) best = a, *which = c;
    return total > 0 ? best / total : 0;
}

} // namespace

TEST(NavGraphData, PclRoomFloorIsOneConnectedGraph) {
    const auto path = testsupport::dataFile("scans/pcl_room/room_scan1.pcd");
    WS_REQUIRE_DATA(path);
    host::Context ctx;
    auto cloud = host::readScans(ctx, {}, {{path, {}, {}}});
    ASSERT_TRUE(cloud.ok()) << cloud.error().message;
    host::ModelConfig mcfg;
    mcfg.device = host::Device::Cpu;
    auto built = host::buildEnvironmentModel(ctx, mcfg, *cloud);
    ASSERT_TRUE(built.ok()) << built.error().message;
    const auto& m = built->model;
    auto g = host::buildNavGraph(ctx, {}, m);
    ASSERT_TRUE(g.ok()) << g.error().message;
    ASSERT_FALSE(m.surfaces.empty());
    const float floorZ = m.surfaces[0].centroid.z; // the largest walk surface (z ≈ -1.3 m world)
    auto onFloor = [&](const host::NavNode& n) { return std::abs(n.position.z - floorZ) < 0.15f; };
    int32_t comp = -1;
    const double share = largestShare(*g, onFloor, &comp);
    size_t floorNodes = 0;
    for (const auto& n : g->nodes) floorNodes += onFloor(n);
    std::cout << "pcl_room: " << g->nodes.size() << " nodes (" << floorNodes << " on the floor), " << g->edges.size()
              << " edges, " << g->componentCount << " components; largest holds " << share * 100
              << " % of the floor's cylinder area; covered " << g->coveredArea << " of " << g->freeArea << " m2\n";
    EXPECT_GT(floorNodes, 20u);
    // One connected graph covers the floor: the furniture's shadows may leave specks, not a second floor.
    EXPECT_GE(share, 0.95);
}

// The Recast dungeon (about 70 m by 100 m, its levels from 0 m to 23 m joined by spiral stairs and ramps) scanned
// as a survey of it would be: 40 stations (the scenes module places them on its floors and stairs; its default of
// 12 leaves the 0 m and 5 m levels with one each), 8 million points, 5 cm voxels. The mesh's stairs are 0.2 m steps
// overlaid by inclined planes of 19-42 deg, so the walk surfaces take Recast's own agent slope, 45 deg (walkscan
// model --max-slope 45), not a building's 20 deg. With the default 12 stations and 2 million points the graph falls
// apart into 295 components; with 12 stations and 8 million points into 60, the largest holding 59 % of the area.
TEST(NavGraphData, DungeonLevelsAreConnectedThroughStairsAndRamps) {
    const auto path = testsupport::dataFile("meshes/recast_dungeon.obj");
    WS_REQUIRE_DATA(path);
    host::Context ctx;
    scenes::MeshSceneConfig mc;
    mc.yUp = true;
    mc.maxStations = 40;
    auto s = scenes::loadMeshScene(ctx, mc, path);
    ASSERT_TRUE(s.ok()) << s.error().message;
    scenes::ScanConfig sc;
    sc.targetPoints = 8000000;
    auto scan = scenes::scanScene(ctx, sc, *s);
    ASSERT_TRUE(scan.ok()) << scan.error().message;
    host::ModelConfig mcfg;
    mcfg.device = host::Device::Cpu;
    mcfg.grid.voxelSize = 0.05;
    mcfg.classify.maxSlopeDeg = 45;
    auto built = host::buildEnvironmentModel(ctx, mcfg, scan->cloud);
    ASSERT_TRUE(built.ok()) << built.error().message;
    // The dungeon's steps rise 0.2 m; with the scanner's noise on top, a step height of 0.25 m walks them.
    host::NavGraphConfig cfg;
    cfg.stepHeight = 0.25;
    auto g = host::buildNavGraph(ctx, cfg, built->model);
    ASSERT_TRUE(g.ok()) << g.error().message;
    int32_t comp = -1;
    const double share = largestShare(
        *g, [](const host::NavNode&) { return true; }, &comp);
    float zLo = 1e9f, zHi = -1e9f, cLo = 1e9f, cHi = -1e9f;
    for (const auto& n : g->nodes) {
        zLo = std::min(zLo, n.position.z), zHi = std::max(zHi, n.position.z);
        if (n.component == comp) cLo = std::min(cLo, n.position.z), cHi = std::max(cHi, n.position.z);
    }
    size_t stairs = 0;
    for (const auto& e : g->edges) stairs += e.isStair;
    std::cout << "dungeon: " << g->nodes.size() << " nodes, " << g->edges.size() << " edges (" << stairs
              << " on stairs), " << g->componentCount << " components; largest holds " << share * 100
              << " % of the cylinder area and spans z " << cLo << ".." << cHi << " of " << zLo << ".." << zHi << "\n";
    EXPECT_GE(share, 0.9) << "the levels are one connected graph";
    EXPECT_GE(cHi - cLo, 0.8f * (zHi - zLo)) << "the connected graph reaches the top and bottom levels";
    EXPECT_GT(stairs, 0u);
}
