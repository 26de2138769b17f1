// The stair walks' sagittal joint peaks against healthy adults' stair gait (Camargo et al. 2021): over the flight's
// middle steps, over the steps onto and off a landing between two flights, and over the steps that join the flight to
// level walking at its top (going up) and off the top floor (going down).
#include "stair_walks.h"

#include "gait/database.h"
#include "walk/legs.h"
#include "walk/metrics_json.h"
#include "walk/reference.h"
#include "walk/stair_peaks.h"
#include "walk/terrain.h"
#include "walk/validate.h"
#include "walk/walk.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>

using namespace host;
using namespace host::walkdetail;
using namespace stairwalks;

namespace {

// The peaks as walk/stair_peaks.h measures them (from the joint positions, as any tool reading motion.bvh would).
using Peaks = StairPeaks;

// Each sagittal peak of an ascent `a` and a descent `d` within ±2.5 SD of healthy adults' stair gait (Camargo 2021).
void expectWithinStairNorms(const Peaks& a, const Peaks& d) {
    const StairNorms& up = camargoStairNorms(StepMode::StairsUp);
    const StairNorms& down = camargoStairNorms(StepMode::StairsDown);
    EXPECT_GT(a.steps, 0);
    EXPECT_GT(d.steps, 0);
    EXPECT_TRUE(withinStairNorm(a.kneeMax, up.kneeMax)) << "ascent knee " << a.kneeMax;
    EXPECT_TRUE(withinStairNorm(a.hipMax, up.hipMax)) << "ascent hip " << a.hipMax;
    EXPECT_TRUE(withinStairNorm(a.ankleMax, up.ankleMax)) << "ascent ankle dorsiflexion " << a.ankleMax;
    EXPECT_TRUE(withinStairNorm(a.ankleMin, up.ankleMin)) << "ascent ankle plantarflexion " << a.ankleMin;
    EXPECT_TRUE(withinStairNorm(d.kneeMax, down.kneeMax)) << "descent knee " << d.kneeMax;
    EXPECT_TRUE(withinStairNorm(d.hipMax, down.hipMax)) << "descent hip " << d.hipMax;
    EXPECT_TRUE(withinStairNorm(d.ankleMax, down.ankleMax)) << "descent ankle dorsiflexion " << d.ankleMax;
    EXPECT_TRUE(withinStairNorm(d.ankleMin, down.ankleMin)) << "descent ankle plantarflexion " << d.ankleMin;
}

// A peak `v` of a step that joins level walking to a stair mode, within that mode's envelope: within ±2.5 SD of its
// mean (Camargo 2021), or no further out than the same walk's level steps' peak `level`.
bool between(double v, double level, const StairNorm& n) {
    return v >= std::min(level, n.mean - 2.5 * n.sd) - 1e-9 && v <= std::max(level, n.mean + 2.5 * n.sd) + 1e-9;
}

// Two flights of RISERS risers with a 1.2 m landing between them, as the office's staircase: floor to X0, the first
// flight, the landing at RISERS * RISER, the second flight, a top landing 3 m long.
constexpr double LANDING = 1.2;
EnvironmentModel flightsWithLanding() {
    testsupport::SyntheticModel m(0.03);
    m.floor(0, 0, X0, 1.6, 0.0, 0);
    double x = X0;
    int id = 1;
    for (int f = 0; f < 2; ++f)
        for (int k = 1; k <= RISERS; ++k, ++id) {
            const int n = f * RISERS + k;
            const double depth = k < RISERS ? TREAD : f == 0 ? LANDING : 3.0;
            m.riserAcrossY(0, 1.6, x, (n - 1) * RISER, n * RISER, false);
            m.floor(x, 0, x + depth, 1.6, n * RISER, id);
            x += depth;
        }
    return m.build();
}
double groundWithLandingAt(double x) {
    double x0 = X0;
    for (int f = 0; f < 2; ++f)
        for (int k = 1; k <= RISERS; ++k) {
            const double depth = k < RISERS ? TREAD : f == 0 ? LANDING : 3.0;
            if (x < x0) return (f * RISERS + k - 1) * RISER;
            x0 += depth;
        }
    return 2 * RISERS * RISER;
}
Trajectory alongWithLanding(double x0, double x1) {
    Trajectory t = along(x0, x1);
    for (auto& f : t.floor) f.z = groundWithLandingAt(f.x);
    for (size_t i = 0; i < t.points.size(); ++i) t.points[i] = t.floor[i] + glm::dvec3(0, 0, 0.95);
    return t;
}

// The steps onto and off a landing between two flights, as the office's, walked up and down: their sagittal peaks and
// the feet's contact. Returns the ascent's and the descent's peaks (the first and last two stair steps left out, the
// landing's steps in).
// With `twist` the flat stance foot of the level steps twists as the clip's (WalkConfig::stanceFootTwist).
std::pair<Peaks, Peaks> midFlightLandingPeaks(bool twist = WalkConfig{}.stanceFootTwist) {
    Context ctx;
    const auto model = flightsWithLanding();
    const double top = X0 + 2 * (RISERS - 1) * TREAD + LANDING;
    WalkConfig cfg;
    cfg.stanceFootTwist = twist;
    auto up = synthesiseWalk(ctx, cfg, model, alongWithLanding(0.5, top + 1.5), builtin(), builtin().motion.body);
    auto down = synthesiseWalk(ctx, cfg, model, alongWithLanding(top + 1.5, 0.5), builtin(), builtin().motion.body);
    EXPECT_TRUE(up && down);
    if (!up || !down) return {};
    for (const auto* w : {&*up, &*down}) {
        EXPECT_TRUE(w->reachedGoal) << describe(*w);
        EXPECT_LE(w->metrics.penetrationMm, 5.0) << describe(*w);
        EXPECT_LE(w->metrics.floatMm, 5.0) << describe(*w);
        EXPECT_LE(w->metrics.footSlipMm, 1.0) << describe(*w);
        for (const auto& s : w->steps)
            if (s.mode == StepMode::StairsUp || s.mode == StepMode::StairsDown) {
                EXPECT_GE(s.minClearance, 0.02) << "step " << s.index << "\n" << describe(*w);
            }
    }
    const Peaks a = sagittalPeaks(*up, StepMode::StairsUp), d = sagittalPeaks(*down, StepMode::StairsDown);
    std::printf("ascent knee %.1f, hip %.1f, ankle %.1f to %.1f; descent knee %.1f, hip %.1f, ankle %.1f to %.1f\n",
                a.kneeMax, a.hipMax, a.ankleMin, a.ankleMax, d.kneeMax, d.hipMax, d.ankleMin, d.ankleMax);
    return {a, d};
}

} // namespace

// Measured on this flight: ascent knee 94.7°, hip 56.4°, ankle -15.1° to 16.5°; descent knee 99.3°, hip 36.1°, ankle
// -28.1° to 25.5°. Before the stance and trailing ankles kept to the stair gait's curve (the heel rising on the ball
// where the foot flat would take more): ascent knee 102°, ankle to 37° dorsiflexion; descent knee 134°, hip 58°, ankle
// -45° to 78°, the feet flat on their treads with the shank leaning far forward and the swing legs folding to reach.
TEST(WalkStairs, SagittalPeaksLieWithinTwoAndAHalfSdOfHealthyAdults) {
    // Camargo et al. (2021), 15 adults, risers 10-18 cm: mean ± SD of the peaks; the DHM's within ±2.5 SD.
    Context ctx;
    const auto model = flight();
    auto up = synthesiseWalk(ctx, WalkConfig{}, model, along(0.5, 7.5), builtin(), builtin().motion.body);
    auto down = synthesiseWalk(ctx, WalkConfig{}, model, along(7.5, 0.5), builtin(), builtin().motion.body);
    ASSERT_TRUE(up && down);
    const Peaks a = sagittalPeaks(*up, StepMode::StairsUp), d = sagittalPeaks(*down, StepMode::StairsDown);
    std::printf("ascent knee %.1f, hip %.1f, ankle %.1f to %.1f; descent knee %.1f, hip %.1f, ankle %.1f to %.1f\n",
                a.kneeMax, a.hipMax, a.ankleMin, a.ankleMax, d.kneeMax, d.hipMax, d.ankleMin, d.ankleMax);
    expectWithinStairNorms(a, d);
}

// The same where the walk points stop 12 cm short of each riser, 3.16 cm apart (the office's model: 3.16 cm voxels,
// some treads' walk points ending 12 cm before the riser above). The swing's check in its last tenth found no walk
// point within 3 cm of the toe tip and read the terrain's segments 3 cm either side of it: 1-3 cm short of the next
// riser, that read the tread above as the tip's ground, and the foot was lifted a whole riser just before contact
// (on the office's ascents knee 109°, hip 73°).
TEST(WalkStairs, TheAscentsPeaksStayWithinTheNormsWhereTheWalkPointsStopShortOfEachRiser) {
    Context ctx;
    const auto model = flight(0, 0.0316, 0.12);
    auto up = synthesiseWalk(ctx, WalkConfig{}, model, along(0.5, 7.5), builtin(), builtin().motion.body);
    ASSERT_TRUE(up) << up.error().message;
    const Peaks a = sagittalPeaks(*up, StepMode::StairsUp);
    double lift = 0;
    for (const auto& st : up->steps)
        if (st.mode == StepMode::StairsUp) lift = std::max(lift, st.clearanceLift);
    std::printf("ascent knee %.1f, hip %.1f, ankle %.1f to %.1f; largest swing lift %.3f m\n", a.kneeMax, a.hipMax,
                a.ankleMin, a.ankleMax, lift);
    const StairNorms& n = camargoStairNorms(StepMode::StairsUp);
    EXPECT_TRUE(withinStairNorm(a.kneeMax, n.kneeMax)) << "ascent knee " << a.kneeMax << "\n" << describe(*up);
    EXPECT_TRUE(withinStairNorm(a.hipMax, n.hipMax)) << "ascent hip " << a.hipMax;
    EXPECT_LE(up->metrics.penetrationMm, 5.0) << describe(*up);
}

// Measured: ascent knee 94.7, hip 63.7, ankle -15.9 to 16.8; descent knee 99.3, hip 40.0, ankle -35.7 to 32.3.
// Before, going up, the foot landed flat on the landing, the stance ankle there did not keep to the stair gait's
// curve, and the swing over the last tread took the landing's height for the nosing it passes; going down, the swing
// foot came over its footprint on a tread held at the height of the landing behind it (two risers above the
// footprint), onto the landing it stayed at the height of the tread it left, and the stance knee on the landing stayed
// bent through the step: ascent ankle to 37.7 dorsiflexion, descent knee 119.6 and ankle to 38.6 (on the office's
// flight 101.7 up, 122.2 down). The descent's plantarflexion reached -48.5 for one frame in every other step below the
// landing (the swing ankle's pitch-keeping solve under a clearance lift ran to the ankle's range), and the step off the
// landing, twice a tread long, reached its footprint with the swing hip at 43 degrees and peaked at 53.4 as the
// foot crossed the landing's edge (the pelvis already lowered, the toe-down foot lifted over the landing).
// #17's acceptance over the landing's steps: every peak within ±2.5 SD (the descent's hip, 40.0 against 40.2, with
// the least margin).
TEST(WalkStairs, TheStepsOntoAndOffAMidFlightLandingLieWithinTwoAndAHalfSdOfHealthyAdults) {
    const auto [a, d] = midFlightLandingPeaks();
    expectWithinStairNorms(a, d);
}

// The same after stance feet that twisted as the clip's on the level floors. The first stair step down from the top
// floor ends with its stance ankle at its dorsiflexion limit, the heel rising and the foot rolled onto its toe tip;
// held at the heel then, the body turned the foot about a heel in the air and the toe tip that carried it slid 1.4 mm
// over the floor (the held foot's stands 1.5 mm above the walk points there, off the metrics' 1 mm contact band).
TEST(WalkStairs, TheStepsOntoAndOffAMidFlightLandingKeepTheirBoundsWithTheTwistingStanceFoot) {
    const auto [a, d] = midFlightLandingPeaks(true);
    expectWithinStairNorms(a, d);
}

// The step after the top going up (the trailing foot leaves the last tread, the footprint on the top floor beside the
// stance foot) joins the stair gait to the level one. Camargo et al.'s curves are of steady stair gait; a transition
// lasts at most a stride, starting in stance and ending in swing, and its joints pass from one mode's trajectory to
// the other's (Grimmer et al. 2020, PLoS ONE 15(9), 12 adults). So its peaks are held to the envelope of the two modes:
// within ±2.5 SD of the ascent's, or no further out than the same walk's level steps. Measured: knee 79.1, hip 56.6,
// ankle -16.6 to 19.3 (level: knee 63.4, hip 36.5, ankle -17.9 to 14.2). Before, the foot landed flat on the top
// floor, the stance foot stayed flat there and the trailing foot stayed pinned to the last tread: ankle -43.5 to 31.1
// here, -38.9 to 24.3 on the office's flight (bounds -25.1 and 21.2).
TEST(WalkStairs, TheStepAfterTheTopGoingUpLiesBetweenTheAscentAndLevelWalking) {
    Context ctx;
    const auto model = flight();
    auto w = synthesiseWalk(ctx, WalkConfig{}, model, along(0.5, 7.5), builtin(), builtin().motion.body);
    ASSERT_TRUE(w) << w.error().message;
    ASSERT_TRUE(w->reachedGoal) << describe(*w);
    // The level steps: those on the floor before the flight, after the walk's first.
    int first = -1, top = -1;
    for (const auto& s : w->steps)
        if (s.mode == StepMode::StairsUp) top = s.index, first = first < 0 ? s.index : first;
    ASSERT_GE(first, 3) << describe(*w);
    const Peaks t = stepPeaks(*w, top, top), l = stepPeaks(*w, 1, first - 1);
    const StairNorms& up = camargoStairNorms(StepMode::StairsUp);
    std::printf("step after the top: knee %.1f, hip %.1f, ankle %.1f to %.1f; level: knee %.1f, hip %.1f, "
                "ankle %.1f to %.1f\n",
                t.kneeMax, t.hipMax, t.ankleMin, t.ankleMax, l.kneeMax, l.hipMax, l.ankleMin, l.ankleMax);
    EXPECT_TRUE(between(t.kneeMax, l.kneeMax, up.kneeMax)) << "knee " << t.kneeMax;
    EXPECT_TRUE(between(t.hipMax, l.hipMax, up.hipMax)) << "hip " << t.hipMax;
    EXPECT_TRUE(between(t.ankleMax, l.ankleMax, up.ankleMax)) << "ankle dorsiflexion " << t.ankleMax;
    EXPECT_TRUE(between(t.ankleMin, l.ankleMin, up.ankleMin)) << "ankle plantarflexion " << t.ankleMin;
    EXPECT_LE(w->metrics.penetrationMm, 5.0) << describe(*w);
    EXPECT_LE(w->metrics.floatMm, 5.0) << describe(*w);
    EXPECT_LE(w->metrics.footSlipMm, 1.0) << describe(*w);
}

// The first two stair steps down from the top floor (the swing foot from the floor onto the first tread, then the
// trailing foot off the floor onto the second), which `SagittalPeaks...` leaves out. They join level walking to the
// descent, so each peak lies within the descent's ±2.5 SD (Camargo 2021) or no further out than the same walk's level
// steps, as `TheStepAfterTheTopGoingUp...` holds the ascent's. Both swing off a level above the flight as off a landing
// between two flights, and the first one's stance ankle keeps to the descent's peak dorsiflexion. Measured: knee 66.1,
// hip 37.8, ankle -6.6 to 24.8; knee 88.9, hip 28.4, ankle -26.5 to 25.8. Before, as steps between treads with the
// stance foot laid flat on the floor: knee 105.3, hip 59.7, ankle -24.9 to 67.2; knee 117.8, hip 46.7, ankle -24.6 to
// 66.6. The first step's plantarflexion falls short of both modes (-6.6 against level's -18 and the descent's -29 ±
// 4.5: the swing ankle goes straight from toe-off to its contact angle off a level), so only its excess is bounded.
TEST(WalkStairs, TheFirstStepsDownFromTheTopFloorLieBetweenTheDescentAndLevelWalking) {
    Context ctx;
    const auto model = flight();
    auto w = synthesiseWalk(ctx, WalkConfig{}, model, along(8.3, 0.5), builtin(), builtin().motion.body);
    ASSERT_TRUE(w) << w.error().message;
    ASSERT_TRUE(w->reachedGoal) << describe(*w);
    int first = -1;
    for (const auto& s : w->steps)
        if (s.mode == StepMode::StairsDown && first < 0) first = s.index;
    ASSERT_GE(first, 3) << describe(*w);
    const Peaks l = stepPeaks(*w, 1, first - 1);
    const StairNorms& down = camargoStairNorms(StepMode::StairsDown);
    for (int k = first; k <= first + 1; ++k) {
        const Peaks d = stepPeaks(*w, k, k);
        std::printf("step %d: knee %.1f, hip %.1f, ankle %.1f to %.1f\n", k, d.kneeMax, d.hipMax, d.ankleMin,
                    d.ankleMax);
        EXPECT_TRUE(between(d.kneeMax, l.kneeMax, down.kneeMax)) << "step " << k << ": knee " << d.kneeMax;
        EXPECT_TRUE(between(d.hipMax, l.hipMax, down.hipMax)) << "step " << k << ": hip " << d.hipMax;
        EXPECT_TRUE(between(d.ankleMax, l.ankleMax, down.ankleMax))
            << "step " << k << ": ankle dorsiflexion " << d.ankleMax;
        // Plantarflexion no further than the envelope (the first step's falls short of it, above).
        EXPECT_GE(d.ankleMin, std::min(l.ankleMin, down.ankleMin.mean - 2.5 * down.ankleMin.sd) - 1e-9)
            << "step " << k << ": ankle plantarflexion " << d.ankleMin;
    }
    EXPECT_LE(w->metrics.penetrationMm, 5.0) << describe(*w);
    EXPECT_LE(w->metrics.floatMm, 5.0) << describe(*w);
    EXPECT_LE(w->metrics.footSlipMm, 1.0) << describe(*w);
}

// metrics.json's `stair_peaks` and the printed lines carry the same peaks as the tests hold to Camargo's norms: the
// ascent's block on the walk up, null with the reason for the mode the walk does not take, and a walk's printed line.
TEST(WalkStairs, StairPeaksJsonCarriesEachModesPeaksAndTheirBounds) {
    Context ctx;
    const auto model = flight();
    auto up = synthesiseWalk(ctx, WalkConfig{}, model, along(0.5, 7.5), builtin(), builtin().motion.body);
    ASSERT_TRUE(up) << up.error().message;
    const Peaks a = sagittalPeaks(*up, StepMode::StairsUp);
    ASSERT_GT(a.steps, 0);
    const nlohmann::json j = stairPeaksJson(*up);
    ASSERT_TRUE(j.contains("ascent") && j["ascent"].is_object()) << j.dump(2);
    const auto& ja = j["ascent"];
    EXPECT_EQ(ja["steps"].get<int>(), a.steps);
    EXPECT_DOUBLE_EQ(ja["hip_flexion_max_deg"].get<double>(), a.hipMax);
    EXPECT_DOUBLE_EQ(ja["knee_flexion_max_deg"].get<double>(), a.kneeMax);
    EXPECT_DOUBLE_EQ(ja["ankle_dorsi_max_deg"].get<double>(), a.ankleMax);
    EXPECT_DOUBLE_EQ(ja["ankle_plantar_min_deg"].get<double>(), a.ankleMin);
    const StairNorms& n = camargoStairNorms(StepMode::StairsUp);
    EXPECT_EQ(ja["within_2_5_sd"]["knee_flexion_max"].get<bool>(), withinStairNorm(a.kneeMax, n.kneeMax));
    EXPECT_EQ(ja["within_2_5_sd"]["hip_flexion_max"].get<bool>(), withinStairNorm(a.hipMax, n.hipMax));
    EXPECT_EQ(ja["within_2_5_sd"]["ankle_dorsi_max"].get<bool>(), withinStairNorm(a.ankleMax, n.ankleMax));
    EXPECT_EQ(ja["within_2_5_sd"]["ankle_plantar_min"].get<bool>(), withinStairNorm(a.ankleMin, n.ankleMin));
    EXPECT_TRUE(ja["within_2_5_sd"]["all"].get<bool>()) << ja.dump(2);
    // The walk up takes no step down: null, with the reason.
    ASSERT_TRUE(j.contains("descent"));
    EXPECT_TRUE(j["descent"].is_null());
    EXPECT_NE(j.value("descent_reason", std::string()).find("0 stairs_down steps"), std::string::npos) << j.dump(2);
    const std::string line = stairPeaksLine(*up, StepMode::StairsUp);
    EXPECT_EQ(line.rfind("stairs up: hip ", 0), 0u) << line;
    EXPECT_NE(line.find("(Camargo 2021 ±2.5 SD: all within)"), std::string::npos) << line;
    EXPECT_TRUE(stairPeaksLine(*up, StepMode::StairsDown).empty());
}

namespace {

// The flight of stair_walks.h with walk points `voxel` apart whose first row on each tread lies `lead` metres past
// its riser (on a model's voxel grid it lies anywhere within a voxel of it).
EnvironmentModel flightWithTreadsFrom(double voxel, double lead) {
    testsupport::SyntheticModel m(voxel);
    m.floor(0, 0, X0, 1.6, 0.0, 0);
    for (int k = 1; k <= RISERS; ++k) {
        const double x = X0 + (k - 1) * TREAD;
        m.riserAcrossY(0, 1.6, x, (k - 1) * RISER, k * RISER, false);
        m.floor(x - 0.5 * voxel + lead, 0, x + (k < RISERS ? TREAD : 3.0), 1.6, k * RISER, k);
    }
    return m.build();
}

} // namespace

// Where the toe tip leaves its tread at the walk metrics' 3 cm from the first walk points of the tread ahead (3.5 cm
// apart, 1.6 cm past each riser), it came within them a frame or two after toe-off while still a riser below them:
// the clearance lift raised the foot 0.2 m in three frames, the knee folding to 78 degrees with the hip at 28, and the
// ankle that kept the foot's pitch reached its range (ascent dorsiflexion 21.6 degrees from the joint positions, as
// on the office's ascents; people's 13.9 ± 2.9, 2.5 SD 21.1). The swing's first knot now raises the toe in front of
// the riser before the foot goes forward: 16.5 degrees, the largest lift 0.073 m (0.209 before).
TEST(WalkStairs, TheAscentsSwingAnkleStaysWithinTheNormsWhereTheToeLeavesItsTreadAtTheReachOfTheTreadAhead) {
    Context ctx;
    const auto model = flightWithTreadsFrom(0.035, 0.016);
    auto up = synthesiseWalk(ctx, WalkConfig{}, model, along(0.5, 7.5), builtin(), builtin().motion.body);
    ASSERT_TRUE(up) << up.error().message;
    EXPECT_TRUE(up->reachedGoal) << describe(*up);
    const Peaks a = sagittalPeaks(*up, StepMode::StairsUp);
    double lift = 0;
    for (const auto& st : up->steps)
        if (st.mode == StepMode::StairsUp) {
            lift = std::max(lift, st.clearanceLift);
            EXPECT_GE(st.minClearance, WalkConfig{}.nosingClearance - 1e-4) << "step " << st.index << "\n"
                                                                            << describe(*up);
        }
    std::printf("ascent knee %.1f, hip %.1f, ankle %.1f to %.1f; largest swing lift %.3f m\n", a.kneeMax, a.hipMax,
                a.ankleMin, a.ankleMax, lift);
    const StairNorms& n = camargoStairNorms(StepMode::StairsUp);
    EXPECT_TRUE(withinStairNorm(a.ankleMax, n.ankleMax)) << "ascent ankle dorsiflexion " << a.ankleMax;
    EXPECT_TRUE(withinStairNorm(a.ankleMin, n.ankleMin)) << "ascent ankle plantarflexion " << a.ankleMin;
    EXPECT_TRUE(withinStairNorm(a.kneeMax, n.kneeMax)) << "ascent knee " << a.kneeMax;
    EXPECT_TRUE(withinStairNorm(a.hipMax, n.hipMax)) << "ascent hip " << a.hipMax;
    EXPECT_LE(up->metrics.penetrationMm, 5.0) << describe(*up);
    EXPECT_LE(up->metrics.floatMm, 5.0) << describe(*up);
}

namespace {

// Two flights of RISERS risers with a landing `landing` metres long between them (the lower flight from X0, a top
// landing 3 m long), and the walk down them from the top landing to the floor.
EnvironmentModel flightsWithLandingOf(double landing) {
    testsupport::SyntheticModel m(0.03);
    m.floor(0, 0, X0, 1.6, 0.0, 0);
    double x = X0;
    for (int n = 1; n <= 2 * RISERS; ++n) {
        const double depth = n == RISERS ? landing : n == 2 * RISERS ? 3.0 : TREAD;
        m.riserAcrossY(0, 1.6, x, (n - 1) * RISER, n * RISER, false);
        m.floor(x, 0, x + depth, 1.6, n * RISER, n);
        x += depth;
    }
    return m.build();
}
Trajectory downWithLandingOf(double landing) {
    const double top = X0 + 2 * (RISERS - 1) * TREAD + landing;
    Trajectory t = along(top + 1.5, 0.5);
    for (auto& f : t.floor) {
        double x0 = X0, z = 0;
        for (int n = 1; n <= 2 * RISERS && f.x >= x0; ++n) z = n * RISER, x0 += n == RISERS ? landing : TREAD;
        f.z = z;
    }
    for (size_t i = 0; i < t.points.size(); ++i) t.points[i] = t.floor[i] + glm::dvec3(0, 0, 0.95);
    return t;
}

} // namespace

// The step off a landing between two flights going down is a stair step, not a long reach over the landing: the
// landing's last foot stands at its front (toe 5 cm short of the edge), so that the footprint on the first tread below
// lies no further ahead of its heel than the foot, the edge's margins (5 cm before it, 3.5 cm past it) and the 10 cm
// a level step on the landing is worth, and the step's hip peak lies within the descent's ±2.5 SD (Camargo 2021), its
// knee and ankle no further out (a step from a level bends the knee less than one between treads). Before, a level step
// on the landing had to be 25 cm long: on the office's 1.22 m landing (1.2 m here) the last foot stood 21 cm short of
// the front and the step off reached 0.52 m ahead (0.575 m on the office's, hip 41.8 degrees there); on a 0.55 m
// landing the one foot on it stood at its back and the step off reached 0.48 m, hip 62.8 and knee 109.9. Measured now:
// 0.31 and 0.32 m, hip 33.6 and 36.6, knee 71.4 and 71.7.
TEST(WalkStairs, TheStepOffAMidFlightLandingGoingDownIsAStairStepFromTheLandingsFront) {
    const StairNorms& n = camargoStairNorms(StepMode::StairsDown);
    for (const double landing : {0.55, 1.2}) {
        Context ctx;
        auto w = synthesiseWalk(ctx, WalkConfig{}, flightsWithLandingOf(landing), downWithLandingOf(landing), builtin(),
                                builtin().motion.body);
        ASSERT_TRUE(w) << w.error().message;
        EXPECT_TRUE(w->reachedGoal) << describe(*w);
        EXPECT_LE(w->metrics.penetrationMm, 5.0) << describe(*w);
        EXPECT_LE(w->metrics.floatMm, 5.0) << describe(*w);
        EXPECT_LE(w->metrics.footSlipMm, 1.0) << describe(*w);
        for (const auto& s : w->steps)
            if (s.mode == StepMode::StairsDown) {
                EXPECT_GE(s.minClearance, 0.02) << "step " << s.index << "\n" << describe(*w);
            }
        // The step off: its footprint on the first tread below the landing.
        int off = -1;
        for (const auto& f : w->footprints)
            if (f.step >= 0 && off < 0 && std::abs(f.heel.z - (RISERS - 1) * RISER) < 0.01) off = f.step;
        ASSERT_GE(off, 1) << describe(*w);
        const WalkStep& st = w->steps[size_t(off)];
        const Peaks p = stepPeaks(*w, off, off);
        std::printf("landing %.2f m: step off %d, %.3f m ahead, hip %.1f, knee %.1f, ankle %.1f to %.1f\n", landing,
                    off, st.length, p.hipMax, p.kneeMax, p.ankleMin, p.ankleMax);
        EXPECT_LE(st.length, footGeometry(w->motion.body).length + 0.05 + 0.035 + 0.1 + 0.01) << describe(*w);
        EXPECT_TRUE(withinStairNorm(p.hipMax, n.hipMax)) << "landing " << landing << ": hip " << p.hipMax;
        EXPECT_LE(p.kneeMax, n.kneeMax.mean + 2.5 * n.kneeMax.sd) << "landing " << landing;
        EXPECT_LE(p.ankleMax, n.ankleMax.mean + 2.5 * n.ankleMax.sd) << "landing " << landing;
        EXPECT_GE(p.ankleMin, n.ankleMin.mean - 2.5 * n.ankleMin.sd) << "landing " << landing;
    }
}

// The step onto a landing going down (from the tread two above it, over the last tread's nosing) lands flat, as the
// steps onto the landing's level after it do: its swing ankle goes from toe-off to its flat landing, and the step
// plantarflexes no further than the flight's steps between treads. On the stair gait's curve, made for a forefoot
// landing on a tread, the toe went down over the nosing, the clearance lift raised the foot 0.26 m with the ankle
// keeping its pitch and the ankle reached -35.7 degrees here (-40.8 on the office's flight, people's peak -29.1 ±
// 4.5, 2.5 SD -40.35), against -28.0 in the flight's steps. Measured now: -4.2 (to 29.2; hip 33.4, knee 88.4).
TEST(WalkStairs, TheStepOntoAMidFlightLandingGoingDownPlantarflexesNoFurtherThanTheFlightsSteps) {
    const double landing = 1.2;
    Context ctx;
    auto w = synthesiseWalk(ctx, WalkConfig{}, flightsWithLandingOf(landing), downWithLandingOf(landing), builtin(),
                            builtin().motion.body);
    ASSERT_TRUE(w) << w.error().message;
    ASSERT_TRUE(w->reachedGoal) << describe(*w);
    int first = -1, onto = -1;
    for (const auto& s : w->steps)
        if (s.mode == StepMode::StairsDown && first < 0) first = s.index;
    for (const auto& f : w->footprints)
        if (f.step >= 0 && onto < 0 && std::abs(f.heel.z - RISERS * RISER) < 0.01) onto = f.step;
    ASSERT_GE(onto, first + 4) << describe(*w);
    const Peaks flightSteps = stepPeaks(*w, first + 2, onto - 1), p = stepPeaks(*w, onto, onto);
    std::printf("step onto the landing %d: ankle %.1f to %.1f, hip %.1f, knee %.1f; the flight's steps: ankle %.1f\n",
                onto, p.ankleMin, p.ankleMax, p.hipMax, p.kneeMax, flightSteps.ankleMin);
    EXPECT_GE(p.ankleMin, flightSteps.ankleMin - 1.0) << describe(*w);
    EXPECT_LE(w->metrics.penetrationMm, 5.0) << describe(*w);
    EXPECT_LE(w->metrics.floatMm, 5.0) << describe(*w);
    EXPECT_LE(w->metrics.footSlipMm, 1.0) << describe(*w);
    EXPECT_GE(w->steps[size_t(onto)].minClearance, 0.02) << describe(*w);
}
