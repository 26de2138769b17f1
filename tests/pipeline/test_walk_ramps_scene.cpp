// The ramps preset at its own default density (`walkscan scene ramps`, the model's voxel from the scan's spacing),
// end to end: scan → model → graph → route → walk, every truth pair both ways. At this density the ramps' walk points
// lie in lines 0.1-0.25 m apart and the model's spans on them come in plateaus; the routes must enter each ramp at
// its foot (never step onto it over its open side) and the walker must take the ramp as a slope (never as stairs).
#include "builtin_gait.h"
#include "gait/database.h"
#include "route/route.h"
#include "scene_model.h"
#include "walk/walk.h"

#include <gtest/gtest.h>

#include <cstdio>

using namespace host;

namespace {

// Every truth pair walked both ways with `cfg`, against the bounds for ramps: with the built-in gait's steps
// headed as by default and, where `overStrideToo`, also with their headings over their strides
// (GaitConfig::strideHeading). With the latter the walk from platform to platform came to the foot of the 1:6 ramp
// after its U-turn in the hall where the terrain had put a 6 cm "riser" (a platform and the ramp down from it fitted
// as one line, against the hall floor's), took it as a stair step down and put its heel 40.8 mm into the ramp.
void walkEveryPairBothWays(const WalkConfig& cfg, bool overStrideToo) {
    Context ctx;
    auto m = testsupport::sceneModel(ctx, "ramps");
    ASSERT_TRUE(m.ok()) << m.error().message;
    RoutePlanner planner(m->model, m->graph);
    int walks = 0;
    for (const bool overStride : {false, true}) {
        if (overStride && !overStrideToo) continue;
        const GaitReference& gait = overStride ? testsupport::builtinGaitOverStrides() : testsupport::builtinGait();
        for (const auto& pair : m->scene.truth.pairs) {
            if (!pair.reachable) continue;
            for (const bool back : {false, true}) {
                const glm::dvec3 start = back ? pair.goal : pair.start, goal = back ? pair.start : pair.goal;
                const std::string name = pair.name + (back ? " (back)" : "") + (overStride ? ", stride headings" : "");
                const RouteQuery q{start, goal, *loadProfile("adult"), *parsePreference("shortest")};
                auto r = planner.plan(ctx, RouteConfig{}, q);
                ASSERT_TRUE(r.ok()) << name << ": " << r.error().message;
                ASSERT_TRUE(r->reachable) << name << ": " << r->reason;
                auto w = synthesiseWalk(ctx, cfg, m->model, r->trajectory, gait, gait.motion.body);
                ASSERT_TRUE(w.ok()) << name << ": " << w.error().message;
                ++walks;
                std::printf("%s: penetration %.2f mm, float %.2f mm, slip %.2f mm\n", name.c_str(),
                            w->metrics.penetrationMm, w->metrics.floatMm, w->metrics.footSlipMm);
                EXPECT_TRUE(w->reachedGoal) << name << ": " << w->stopReason;
                // The acceptance for ramps: penetration and float within 5 mm of the walk points.
                EXPECT_LE(w->metrics.penetrationMm, 5.0) << name;
                EXPECT_LE(w->metrics.floatMm, 5.0) << name;
                // The scene has no stairs: a ramp is walked as a slope. Crossing the 1:12 ramp's foot obliquely, the
                // profile read the hall floor beside the ramp for its first metre and the walker took two stair
                // steps onto it (risers 0.13 and 0.1 m) and two off it.
                for (const auto& st : w->steps)
                    EXPECT_TRUE(st.mode != StepMode::StairsUp && st.mode != StepMode::StairsDown)
                        << name << ": step " << st.index << " is a stair step (riser " << st.riser << " m)";
            }
        }
    }
    EXPECT_EQ(walks, overStrideToo ? 16 : 8);
}

} // namespace

TEST(WalkRampsScene, EveryTruthPairBothWaysWalksWithinFiveMillimetresAtDefaultDensity) {
    walkEveryPairBothWays(WalkConfig{}, true);
}

// The same with the flat stance foot twisting as the clip's turns (WalkConfig::stanceFootTwist), under both headings.
// On the ramps it holds its yaw: twisting there, a forefoot plant over none of the sparse ramp's walk points kept the
// height it had and the trailing toe tip went 16.7 mm into the 1:12 ramp (hall east to the 1:12 platform). With stride
// headings a toe tip planted level with its heel over the 1:12 ramp's foot sank 5.8 mm into it in the next step
// (plantFoot), and a heel landed at the search cylinder's mean stood 5.2 mm above the hall's points around it (the
// landing's HEEL_RISE).
TEST(WalkRampsScene, EveryTruthPairBothWaysWalksWithinFiveMillimetresWithTheTwistingStanceFoot) {
    WalkConfig cfg;
    cfg.stanceFootTwist = true;
    walkEveryPairBothWays(cfg, true);
}
