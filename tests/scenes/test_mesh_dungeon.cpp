// The dungeon mesh from Recast/Detour's demo (../shared/data, label data): scanned with stations on its floors and
// its stairs labelled.
#include "scenes/scenes.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>

TEST(MeshScene, DungeonIsScannedWithItsStairsLabelled) {
    const auto path = testsupport::dataFile("meshes/recast_dungeon.obj");
    WS_REQUIRE_DATA(path);
    host::Context ctx;
    scenes::MeshSceneConfig mc;
    mc.yUp = true;
    auto s = scenes::loadMeshScene(ctx, mc, path);
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_GE(s->stations.size(), 6u);
    ASSERT_GE(s->truth.stairs.size(), 1u);
    for (const auto& st : s->truth.stairs) {
        // Its stairs rise 0.2 m per step (see the up-facing faces' heights).
        EXPECT_NEAR(st.riser, 0.2, 0.03) << st.name;
        EXPECT_GE(st.treadIds.size(), 3u);
    }
    scenes::ScanConfig cfg;
    cfg.targetPoints = 200000;
    auto scan = scenes::scanScene(ctx, cfg, *s);
    ASSERT_TRUE(scan.ok());
    EXPECT_NEAR(double(scan->cloud.size()), 200000.0, 20000.0);
    std::map<scenes::SurfaceClass, size_t> n;
    for (auto l : scan->cloud.label) n[scenes::SurfaceClass(l)]++;
    EXPECT_GT(n[scenes::SurfaceClass::Floor], 20000u);
    EXPECT_GT(n[scenes::SurfaceClass::Wall], 10000u);
    EXPECT_GT(n[scenes::SurfaceClass::StairTread], 200u);
    EXPECT_GT(n[scenes::SurfaceClass::StairRiser], 50u);
    // Every stair found is seen and labelled on several treads (spiral stairs hide most treads from one station).
    for (const auto& st : s->truth.stairs) {
        std::map<int, size_t> perTread;
        for (size_t i = 0; i < scan->cloud.size(); ++i)
            if (std::find(st.treadIds.begin(), st.treadIds.end(), scan->cloud.labelId[i]) != st.treadIds.end())
                perTread[scan->cloud.labelId[i]]++;
        EXPECT_GE(perTread.size(), 5u) << st.name;
    }
    // Treads carry the id of a stair tread surface, and lie at its height.
    for (size_t i = 0; i < scan->cloud.size(); ++i)
        if (scan->cloud.label[i] == uint16_t(scenes::SurfaceClass::StairTread)) {
            const auto* surf = s->truth.surface(scan->cloud.labelId[i]);
            ASSERT_NE(surf, nullptr);
            EXPECT_EQ(surf->kind, "stair_tread");
            EXPECT_NEAR(scan->cloud.positions[i].z, surf->zMin, 0.02);
        }
}
