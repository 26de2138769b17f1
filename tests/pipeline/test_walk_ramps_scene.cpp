// The ramps preset at its own default density (`walkscan scene ramps`, the model's voxel from the scan's spacing),
// end to end: scan → model → graph → route → walk, every truth pair both ways. At this density the ramps' walk points
// lie in lines 0.1-0.25 m apart and the model's spans on them come in plateaus; the routes must enter each ramp at
// its foot (never step onto it over its open side) and the walker must take the ramp as a slope (never as stairs).
#include "builtin_gait.h"
#include "model/model_build.h"
#include "navgraph/navgraph.h"
#include "route/route.h"
#include "scenes/scenes.h"
#include "walk/walk.h"

#include <gtest/gtest.h>

#include <cstdio>

using namespace host;

TEST(WalkRampsScene, EveryTruthPairBothWaysWalksWithinFiveMillimetresAtDefaultDensity) {
    Context ctx;
    auto scene = scenes::loadPreset(ctx, "ramps");
    ASSERT_TRUE(scene.ok()) << scene.error().message;
    auto scan = scenes::scanScene(ctx, scenes::ScanConfig{}, *scene);
    ASSERT_TRUE(scan.ok()) << scan.error().message;
    ModelConfig mc;
    mc.device = Device::Cpu;
    auto built = buildEnvironmentModel(ctx, mc, scan->cloud);
    ASSERT_TRUE(built.ok()) << built.error().message;
    auto graph = buildNavGraph(ctx, NavGraphConfig{}, built->model);
    ASSERT_TRUE(graph.ok()) << graph.error().message;
    RoutePlanner planner(built->model, *graph);
    const auto& gait = testsupport::builtinGait();
    int walks = 0;
    for (const auto& pair : scene->truth.pairs) {
        if (!pair.reachable) continue;
        for (const bool back : {false, true}) {
            const glm::dvec3 start = back ? pair.goal : pair.start, goal = back ? pair.start : pair.goal;
            const std::string name = pair.name + (back ? " (back)" : "");
            const RouteQuery q{start, goal, *loadProfile("adult"), *parsePreference("shortest")};
            auto r = planner.plan(ctx, RouteConfig{}, q);
            ASSERT_TRUE(r.ok()) << name << ": " << r.error().message;
            ASSERT_TRUE(r->reachable) << name << ": " << r->reason;
            auto w = synthesiseWalk(ctx, WalkConfig{}, built->model, r->trajectory, gait, gait.motion.body);
            ASSERT_TRUE(w.ok()) << name << ": " << w.error().message;
            ++walks;
            std::printf("%s: penetration %.2f mm, float %.2f mm, slip %.2f mm\n", name.c_str(),
                        w->metrics.penetrationMm, w->metrics.floatMm, w->metrics.footSlipMm);
            EXPECT_TRUE(w->reachedGoal) << name << ": " << w->stopReason;
            // The acceptance for ramps: penetration and float within 5 mm of the walk points.
            EXPECT_LE(w->metrics.penetrationMm, 5.0) << name;
            EXPECT_LE(w->metrics.floatMm, 5.0) << name;
        }
    }
    EXPECT_EQ(walks, 8);
}
