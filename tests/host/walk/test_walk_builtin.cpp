// The micro level with the project's built-in reference gait (no external data): a flat walk and bad input.
#include "gait/database.h"
#include "walk/walk.h"

#include <gtest/gtest.h>

using namespace host;

namespace {

const GaitReference& builtin() {
    static const GaitReference ref = [] {
        Context ctx;
        auto r = defaultReferenceGait(ctx);
        EXPECT_TRUE(r) << r.error().message;
        return r ? std::move(r).value() : GaitReference{};
    }();
    return ref;
}

Trajectory straight(double length) {
    Trajectory t;
    for (double x = 0; x <= length + 1e-9; x += 0.1) t.points.emplace_back(x, 0.5, 0.95);
    t.length = length;
    return t;
}

} // namespace

TEST(WalkBuiltin, WalksAStraightLineOnFlatGround) {
    const GaitReference& ref = builtin();
    ASSERT_FALSE(ref.steps.empty());
    const auto plane = flatWalkPlane(-2, 8, -1.5, 2.5, 0.0, 0.02);
    Context ctx;
    auto w = synthesiseWalk(ctx, WalkConfig{}, plane, straight(5.0), ref, ref.motion.body);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_TRUE(w->reachedGoal);
    // One step of the clip's length is about half a stride; 5 m take 6 to 9 steps depending on where the last ends.
    EXPECT_GE(w->metrics.steps, int(5.0 / ref.strideLength * 2) - 1);
    for (const auto& s : w->steps) EXPECT_EQ(s.endFrame - s.startFrame, 100u); // φ += 0.01 per frame
    EXPECT_NEAR(w->motion.frameTime * 100, 60.0 / ref.cadence, 1e-9);          // the clip's cadence
    // Steps alternate feet, footprints alternate sides of the path.
    for (size_t i = 1; i < w->steps.size(); ++i) EXPECT_NE(w->steps[i].leading, w->steps[i - 1].leading);
    const auto& m = w->metrics;
    // The acceptance values: 1 mm slip (a sole point within the 1 mm contact band), 5 mm penetration and
    // float. The built-in gait, made from published key values rather than recorded, brings its trailing toes down
    // fast at toe-off: the toe joint takes part in the trailing foot's pin, so the tip and the ball both stay.
    EXPECT_LE(m.footSlipMm, 1.0);
    EXPECT_LE(m.penetrationMm, 5.0);
    EXPECT_LE(m.floatMm, 5.0);
    EXPECT_GE(m.minSwingClearanceMm, 9.5);
    EXPECT_GT(m.minFootSeparation, 0.0);
    EXPECT_NEAR(m.speed, ref.speed, 0.1 * ref.speed);
    // The end of the walk is near the trajectory's end.
    EXPECT_NEAR(w->motion.frames.back()[0], 5.0, 0.6);
}

TEST(WalkBuiltin, BadInputIsAClearError) {
    const GaitReference& ref = builtin();
    ASSERT_FALSE(ref.steps.empty());
    const auto plane = flatWalkPlane(-2, 8, -1.5, 2.5, 0.0, 0.02);
    Context ctx;
    for (double stride : {-0.1, 2.01}) {
        WalkConfig cfg;
        cfg.stride = stride;
        auto w = synthesiseWalk(ctx, cfg, plane, straight(5.0), ref, ref.motion.body);
        ASSERT_FALSE(w);
        EXPECT_EQ(w.error().code, ErrorCode::BadInput);
        EXPECT_NE(w.error().message.find("stride"), std::string::npos) << w.error().message;
    }
    GaitReference noSteps = ref;
    noSteps.steps.clear();
    auto w0 = synthesiseWalk(ctx, WalkConfig{}, plane, straight(5.0), noSteps, ref.motion.body);
    ASSERT_FALSE(w0);
    EXPECT_NE(w0.error().message.find("no detected steps"), std::string::npos);
    // Walk points without a single walk flag.
    EnvironmentModel noWalk = plane;
    for (auto& f : noWalk.isWalk) f = 0;
    auto w1 = synthesiseWalk(ctx, WalkConfig{}, noWalk, straight(5.0), ref, ref.motion.body);
    ASSERT_FALSE(w1);
    EXPECT_NE(w1.error().message.find("no walk-surface points"), std::string::npos);
    // A trajectory shorter than one step, and one with a NaN.
    EXPECT_FALSE(synthesiseWalk(ctx, WalkConfig{}, plane, straight(0.1), ref, ref.motion.body));
    Trajectory nan = straight(5.0);
    nan.points[3].y = std::numeric_limits<double>::quiet_NaN();
    auto w2 = synthesiseWalk(ctx, WalkConfig{}, plane, nan, ref, ref.motion.body);
    ASSERT_FALSE(w2);
    EXPECT_NE(w2.error().message.find("non-finite"), std::string::npos);
    // The walk points end 1.5 m in: the walk stops there, reported, without hanging.
    const auto shortPlane = flatWalkPlane(-2, 1.5, -1.5, 2.5, 0.0, 0.02);
    auto w3 = synthesiseWalk(ctx, WalkConfig{}, shortPlane, straight(5.0), ref, ref.motion.body);
    ASSERT_TRUE(w3) << w3.error().message;
    EXPECT_FALSE(w3->reachedGoal);
    EXPECT_LT(w3->motion.frames.back()[0], 2.0);
    // A cancelled context stops the walk with a cancellation error.
    Context cancelled;
    cancelled.cancel();
    auto w4 = synthesiseWalk(cancelled, WalkConfig{}, plane, straight(5.0), ref, ref.motion.body);
    ASSERT_FALSE(w4);
    EXPECT_EQ(w4.error().code, ErrorCode::Cancelled);
}
