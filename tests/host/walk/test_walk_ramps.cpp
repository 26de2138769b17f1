// The micro level on ramps, on analytic geometry with the built-in reference gait (no external data): a 1:12 and a
// 1:6 ramp between a floor and a platform, walked up and down (with the steps' headings at mid-step and over their
// strides). The sole rests on the slope (penetration and float
// within 5 mm, the bound for ramps), the steps on the ramp are ramp steps with the ramp's slope (never stair
// steps).
#include "synthetic_model.h"

#include "builtin_gait.h"
#include "walk/legs.h"
#include "walk/walk.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>

using namespace host;

namespace {

constexpr double X0 = 3.0, RISE = 0.5, PI = 3.14159265358979323846;

// A step of STEP_UP metres at STEP_X, before the ramp (a riser elsewhere on the walk).
constexpr double STEP_X = 1.5, STEP_UP = 0.16;

// Floor to X0, a ramp of `run` metres rising RISE along +x, a platform 3 m long; y ∈ [0, 1.6]. With `step`, the floor
// rises by STEP_UP at STEP_X and the ramp starts from there.
EnvironmentModel ramp(double run, bool step = false) {
    testsupport::SyntheticModel m(0.03);
    const double z0 = step ? STEP_UP : 0.0;
    if (step) {
        m.floor(0, 0, STEP_X, 1.6, 0.0, 3);
        m.riserAcrossY(0, 1.6, STEP_X, 0.0, STEP_UP, false);
        m.floor(STEP_X, 0, X0, 1.6, z0, 0);
    } else {
        m.floor(0, 0, X0, 1.6, 0.0, 0);
    }
    m.rampX(X0, 0, X0 + run, 1.6, z0, z0 + RISE, 1);
    m.floor(X0 + run, 0, X0 + run + 3.0, 1.6, z0 + RISE, 2);
    return m.build();
}

double groundAt(double x, double run, bool step = false) {
    const double z0 = step ? (x < STEP_X ? 0.0 : STEP_UP) : 0.0;
    return z0 + std::clamp((x - X0) / run, 0.0, 1.0) * RISE;
}

Trajectory along(double x0, double x1, double run, bool step = false) {
    Trajectory t;
    const double dir = x1 > x0 ? 1 : -1;
    for (double x = x0; dir * (x1 - x) >= -1e-9; x += 0.1 * dir) {
        const glm::dvec3 f(x, 0.8, groundAt(x, run, step));
        t.floor.push_back(f);
        t.points.push_back(f + glm::dvec3(0, 0, 0.95));
    }
    t.length = std::abs(x1 - x0);
    return t;
}

std::string describe(const WalkResult& w) {
    std::string out;
    char buf[256];
    for (const auto& s : w.steps) {
        std::snprintf(buf, sizeof buf, "step %d %s slope %.2f len %.3f pen %.1f float %.1f slip %.1f %s\n", s.index,
                      stepModeName(s.mode), s.slopeDeg, s.length, s.penetrationMm, s.floatMm, s.slipMm,
                      s.fallback.c_str());
        out += buf;
    }
    return out;
}

struct RampCase {
    double run;
    bool up;
    bool step = false; // a riser on the walk before the ramp
};
void rampSteps(const RampCase& c, const GaitReference& gait, bool twist, bool heelSettle = false);

void PrintTo(const RampCase& c, std::ostream* os) {
    *os << "1:" << c.run / RISE << (c.up ? " up" : " down") << (c.step ? " after a step" : "");
}

class WalkRamps : public ::testing::TestWithParam<RampCase> {};

} // namespace

// With the flat stance foot twisting (WalkConfig::stanceFootTwist, --twist) and held: on the 1:6 ramp down the
// twisting walk's trailing toe tip, let go at the contact band in the step onto the bottom landing, turned about the
// ball and slid 6.28 mm.
TEST_P(WalkRamps, TheSoleRestsOnTheSlopeInRampSteps) {
    const RampCase c = GetParam();
    for (const bool twist : {true, false})
        for (const bool overStrides : {false, true}) {
            SCOPED_TRACE(std::string(twist ? "twisting stance foot, " : "held stance foot, ") +
                         (overStrides ? "steps' headings over their strides" : "steps' headings at mid-step"));
            rampSteps(c, overStrides ? testsupport::builtinGaitOverStrides() : testsupport::builtinGait(), twist);
        }
}

// With the heel settle (WalkConfig::heelSettle, `walkscan walk --heel-settle`), the same bounds. Going down the 1:12
// ramp a settled heel stood 1.5 mm over the walk points, outside the metrics' contact band, while the forefoot lay
// within it: the metrics loaded the toe tip, the foot went on pivoting about its heel (its forefoot's plants under
// the walk points) and the tip slid 5.84 mm. Going down the 1:6 ramp the first step off the platform was 5.2 mm out
// of the stance ankle's range, and the heel floated 5.31 mm.
TEST_P(WalkRamps, TheSoleRestsOnTheSlopeWithTheHeelSettle) {
    const RampCase c = GetParam();
    for (const bool twist : {true, false})
        for (const bool overStrides : {false, true}) {
            SCOPED_TRACE(std::string(twist ? "twisting stance foot, " : "held stance foot, ") +
                         (overStrides ? "steps' headings over their strides" : "steps' headings at mid-step"));
            rampSteps(c, overStrides ? testsupport::builtinGaitOverStrides() : testsupport::builtinGait(), twist, true);
        }
}

namespace {
void rampSteps(const RampCase& c, const GaitReference& gait, bool twist, bool heelSettle) {
    Context ctx;
    const auto model = ramp(c.run, c.step);
    const double end = X0 + c.run + 2.5;
    WalkConfig cfg;
    cfg.stanceFootTwist = twist;
    cfg.heelSettle = heelSettle;
    auto w = synthesiseWalk(ctx, cfg, model, c.up ? along(0.5, end, c.run, c.step) : along(end, 0.5, c.run, c.step),
                            gait, gait.motion.body);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_TRUE(w->reachedGoal) << w->stopReason;
    // The bound for ramps: penetration and float within 5 mm of the walk points. After a step the walk is
    // here for its stair steps (below); the riser is the stair steps' business (test_walk_stairs).
    std::printf("%s: penetration %.2f mm, float %.2f mm, slip %.2f mm\n", c.up ? "up" : "down",
                w->metrics.penetrationMm, w->metrics.floatMm, w->metrics.footSlipMm);
    if (!c.step) {
        EXPECT_LE(w->metrics.penetrationMm, 5.0) << describe(*w);
        EXPECT_LE(w->metrics.floatMm, 5.0) << describe(*w);
    }
    // The stance foot holds its place on the slope: planted on the ramp's plane itself, the loaded point of a stance
    // foot on the 1:12 ramp slid 23.7 mm going down.
    EXPECT_LE(w->metrics.footSlipMm, 3.0) << describe(*w);
    const double slopeDeg = std::atan2(RISE, c.run) * 180 / PI;
    int onRamp = 0;
    // Stair steps only over the riser before the ramp (one to cross it, one to bring the trailing foot over): never on
    // the ramp, where the two feet of a step differ in height by its slope but stand on one surface.
    int stairSteps = 0;
    for (const auto& s : w->steps) {
        stairSteps += s.mode == StepMode::StairsUp || s.mode == StepMode::StairsDown;
        if (s.mode != (c.up ? StepMode::RampUp : StepMode::RampDown)) continue;
        ++onRamp;
    }
    EXPECT_LE(stairSteps, c.step ? 2 : 0) << describe(*w);
    // A ramp of `run` metres takes about run / step length steps; the heels of the steps wholly on it rise by its
    // slope (within 2°: the first and last straddle its ends).
    EXPECT_GE(onRamp, int(c.run / 0.64) - 1) << describe(*w);
    double steepest = 0;
    for (const auto& s : w->steps) steepest = std::max(steepest, std::abs(s.slopeDeg));
    EXPECT_NEAR(steepest, slopeDeg, 2.0) << describe(*w);
}
} // namespace

INSTANTIATE_TEST_SUITE_P(RampsUpAndDown, WalkRamps,
                         ::testing::Values(RampCase{6.0, true}, RampCase{6.0, false}, RampCase{3.0, true},
                                           RampCase{3.0, false}, RampCase{6.0, true, true}, RampCase{3.0, false, true}),
                         [](const ::testing::TestParamInfo<RampCase>& p) {
                             return std::string(p.param.run > 4 ? "OneIn12" : "OneIn6") + (p.param.up ? "Up" : "Down") +
                                    (p.param.step ? "AfterAStep" : "");
                         });

namespace {
// The mean over a walk's steps of one mode of the stance leg's DOF `d` (left-leg index) at step phase φ, degrees.
double stanceMeanDeg(const WalkResult& w, StepMode mode, DhmDof d, double phi, int* count) {
    double sum = 0;
    int n = 0;
    for (const auto& s : w.steps) {
        if (s.mode != mode || s.endFrame <= s.startFrame) continue;
        const size_t f = s.startFrame + size_t(std::lround(phi * double(s.endFrame - s.startFrame)));
        const int dof = int(d) + (s.leading == Side::Left ? 0 : 7);
        sum += w.motion.frames[f][size_t(dof)] * 180 / PI, ++n;
    }
    *count = n;
    return n ? sum / n : 0.0;
}
} // namespace

// Incline and decline walking against level walking (McIntosh et al. 2006, Lay et al. 2006; level_step.cpp): on the
// 1:6 ramp (9.5°) going up, the stance leg's hip and knee flex further at heel strike (by the slope in the
// key-frames) and the ankle dorsiflexes in mid-stance (half the slope); going down, the stance knee flexes further in
// loading (half the slope). Measured against the same walk's level steps; the bounds (half the key-frames' shift at
// least, twice the slope at most) leave room for the target posture's IK, which moves the hips, knees and stance
// ankle to reach each footprint. Without the shift each difference is within 1° of zero.
TEST(WalkRamps, LegsShiftAsInclineAndDeclineWalkingDo) {
    const double run = 3.0, slopeDeg = std::atan2(RISE, run) * 180 / PI;
    const auto model = ramp(run);
    const double end = X0 + run + 2.5;
    Context ctx;
    auto up = synthesiseWalk(ctx, WalkConfig{}, model, along(0.5, end, run), testsupport::builtinGait(),
                             testsupport::builtinGait().motion.body);
    auto down = synthesiseWalk(ctx, WalkConfig{}, model, along(end, 0.5, run), testsupport::builtinGait(),
                               testsupport::builtinGait().motion.body);
    ASSERT_TRUE(up && down);
    struct Check {
        const WalkResult* w;
        StepMode mode;
        DhmDof dof;
        double phi, minDeg, maxDeg;
        const char* what;
    };
    const Check checks[] = {
        {&*up, StepMode::RampUp, DhmDof::HipLFlexion, 0.0, 0.5 * slopeDeg, 2 * slopeDeg, "hip flexion at heel strike"},
        {&*up, StepMode::RampUp, DhmDof::KneeLFlexion, 0.0, 0.5 * slopeDeg, 2 * slopeDeg,
         "knee flexion at heel strike"},
        {&*up, StepMode::RampUp, DhmDof::AnkleLDorsiflexion, 0.5, 0.25 * slopeDeg, 2 * slopeDeg,
         "ankle dorsiflexion in mid-stance"},
        {&*down, StepMode::RampDown, DhmDof::KneeLFlexion, 0.4, 0.25 * slopeDeg, 2 * slopeDeg,
         "knee flexion in loading"},
    };
    for (const Check& c : checks) {
        int nRamp = 0, nLevel = 0;
        const double onRamp = stanceMeanDeg(*c.w, c.mode, c.dof, c.phi, &nRamp);
        const double level = stanceMeanDeg(*c.w, StepMode::Level, c.dof, c.phi, &nLevel);
        ASSERT_GE(nRamp, 2);
        ASSERT_GE(nLevel, 4);
        std::printf("%s %s: ramp %.1f deg, level %.1f deg (%+.1f, slope %.1f)\n", stepModeName(c.mode), c.what, onRamp,
                    level, onRamp - level, slopeDeg);
        EXPECT_GE(onRamp - level, c.minDeg) << c.what;
        EXPECT_LE(onRamp - level, c.maxDeg) << c.what;
    }
}

// A foot planted on a coarse model's ramp (5 cm voxels, a sparse scan's) with its heel a few millimetres above the
// slope and its toe tip down a 1:6 ramp, between four walk points 3.5 cm away: the tip rests on the slope, not at the
// heel's height. No walk point lies within the 3 cm under the tip, and those beyond lie 4.7 cm below the heel;
// planted at the heel's height, the tip carried the stance foot and the body 5 cm above the ramp (the ramps scene at
// 2M points, the step after the 1:6 ramp's head going down: float 87 mm).
TEST(WalkRamps, AFootPlantedDownASparseRampRestsOnTheSlope) {
    testsupport::SyntheticModel m(0.05);
    m.rampX(0.0, 0.0, 3.0, 1.0, 0.0, 0.5, 1);
    auto grid = WalkPointGrid::build(m.build());
    ASSERT_TRUE(grid) << grid.error().message;
    const WalkPointQuery q(*grid);
    walkdetail::FootGeometry g;
    g.offset[walkdetail::HEEL] = {0.0, 0.0}, g.offset[walkdetail::BALL] = {0.19, 0.0};
    g.offset[walkdetail::TIP] = {0.255, 0.0};
    auto slope = [](double x) { return x / 6.0; };
    // Facing -x (down the ramp): the tip at (2.0, 0.5), a corner of four voxels.
    const glm::dvec3 heel(2.255, 0.5, slope(2.255) + 0.005);
    const auto foot = walkdetail::plantFoot({heel, heel, heel}, PI, walkdetail::HEEL, Side::Left, g, &q);
    EXPECT_NEAR(foot.sole[walkdetail::HEEL].z, heel.z, 1e-12);
    EXPECT_NEAR(foot.sole[walkdetail::TIP].x, 2.0, 1e-9);
    EXPECT_NEAR(foot.sole[walkdetail::TIP].z, slope(2.0), 0.002);
    EXPECT_NEAR(foot.sole[walkdetail::BALL].z, slope(2.065), 0.005);
    // Up the ramp the same: the tip 4.3 cm above the heel.
    const glm::dvec3 low(1.745, 0.5, slope(1.745) + 0.005);
    const auto up = walkdetail::plantFoot({low, low, low}, 0.0, walkdetail::HEEL, Side::Left, g, &q);
    EXPECT_NEAR(up.sole[walkdetail::TIP].z, slope(2.0), 0.002);
}

// Up a 1:12 ramp scanned on a 3.2 cm grid with a gap of 4 cm about the toe tip (a scan shadow, a sparse line): the
// tip rests on the slope 2 cm above the heel, not at the heel's height. Planted there, it left the next heel 13.5 mm
// above its footprint on the ramps scene at 2M points.
TEST(WalkRamps, AFootPlantedOverAGapInARampRestsOnTheSlope) {
    testsupport::SyntheticModel s(0.032);
    s.rampX(0.0, 0.0, 6.0, 1.0, 0.0, 0.5, 1);
    EnvironmentModel m = s.build();
    const glm::dvec2 tip(2.0, 0.5);
    EnvironmentModel gap = m;
    gap.points.clear(), gap.normals.clear(), gap.isWalk.clear(), gap.surfaceId.clear();
    for (size_t i = 0; i < m.points.size(); ++i) {
        if (glm::length(glm::dvec2(m.points[i].x, m.points[i].y) - tip) < 0.04) continue;
        gap.points.push_back(m.points[i]), gap.normals.push_back(m.normals[i]);
        gap.isWalk.push_back(m.isWalk[i]), gap.surfaceId.push_back(m.surfaceId[i]);
    }
    ASSERT_LT(gap.points.size(), m.points.size());
    auto grid = WalkPointGrid::build(gap);
    ASSERT_TRUE(grid) << grid.error().message;
    const WalkPointQuery q(*grid);
    walkdetail::FootGeometry g;
    g.offset[walkdetail::HEEL] = {0.0, 0.0}, g.offset[walkdetail::BALL] = {0.19, 0.0};
    g.offset[walkdetail::TIP] = {0.255, 0.0};
    auto slope = [](double x) { return x / 12.0; };
    const glm::dvec3 heel(tip.x - 0.255, tip.y, slope(tip.x - 0.255));
    const auto foot = walkdetail::plantFoot({heel, heel, heel}, 0.0, walkdetail::HEEL, Side::Left, g, &q);
    EXPECT_NEAR(foot.sole[walkdetail::TIP].x, tip.x, 1e-9);
    EXPECT_NEAR(foot.sole[walkdetail::TIP].z, slope(tip.x), 0.002);
}
