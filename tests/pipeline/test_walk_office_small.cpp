// #17's acceptance on office-small, end to end: scan → model → graph → route → walk, every pair the truth says an
// adult reaches and each stair pair walked back the other way, against the contact bounds (penetration and float
// ≤ 5 mm against the walk points, stance slip ≤ 1 mm, the swing sole ≥ 2 cm over every nosing, one foot per tread).
// The walks are the command line's (`walkscan scene`, `model --device cpu`, `walk --subject builtin`): the same
// scan file, stages and defaults, so a figure printed here is the one `walkscan walk` prints.
// It runs at 2 M and 3 M points (0.64° and 0.52° scanner steps), where every walk meets the bounds (at 2 M the last
// level step before the flight read the first riser's face as a ramp until the level step's slope kept clear of it).
// At the preset's own density (142 k points, 2.4° steps) every walk meets the bounds too. Going down, one footprint per
// tread was 16-17 of 18 until the terrain profile read the upper landing, unseen under the path for 0.9 m before its
// nosing, as a level with a riser at its edge: the graph's floor line there slopes down into the flight, and taken for
// the landing it put the top riser past tread 18, the first footprint down then at tread 18's height 7-12 cm out over
// tread 17 and the last landing footprints 7-8 cm under the floor (docs/design/measurements.md, "office-small at its
// default density"). The level pairs there meet the bounds (WalkOfficeSmallDefaultLevel). Each walk's figures are
// printed.
#include "scene_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <string>

using namespace host;

namespace {

class WalkOfficeSmall : public ::testing::TestWithParam<size_t> {};
class WalkOfficeSmallDefault : public WalkOfficeSmall {};

/// An unsupported step's height over the walk points below it, or why it is not measured.
std::string unsupportedHeight(const WalkStep& s) {
    if (std::isnan(s.unsupportedFloatMm)) return std::string("not measured: ") + UNSUPPORTED_UNMEASURED;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.1f mm over the walk points below", s.unsupportedFloatMm);
    return buf;
}

/// Footprints per tread of the truth's stair: each footprint goes to the tread nearest its heel's height among those
/// within 0.25 m of the heel in plan and 8 cm in height (going down the heel rides a few cm above its tread).
std::map<int, int> footprintsPerTread(const WalkResult& w, const scenes::SceneTruth& truth, const glm::dvec3& origin) {
    std::map<int, int> out;
    if (truth.stairs.empty()) return out;
    for (const auto& f : w.footprints) {
        if (f.step < 0) continue;
        const glm::dvec3 h = f.heel + origin;
        int best = -1;
        double bestDz = 0.08;
        for (const auto& s : truth.surfaces) {
            const auto& ids = truth.stairs.front().treadIds;
            if (std::find(ids.begin(), ids.end(), s.id) == ids.end() || s.patches.empty()) continue;
            const scenes::Rect& r = s.patches.front().rect;
            const double dx = std::max({r.x0 - h.x, 0.0, h.x - r.x1}), dy = std::max({r.y0 - h.y, 0.0, h.y - r.y1});
            const double dz = std::abs(s.patches.front().zLow - h.z);
            if (std::hypot(dx, dy) <= 0.25 && dz < bestDz) best = s.id, bestDz = dz;
        }
        if (best >= 0) ++out[best];
    }
    return out;
}

void walkEveryPair(size_t points) {
    Context ctx;
    // What `walkscan scene office-small [--points N]`, `walkscan model --device cpu` and `walkscan walk --subject
    // builtin` walk: the same files, stages and defaults (testsupport::cliSceneModel, runWalkStage).
    const auto dir = std::filesystem::path(::testing::TempDir()) / ("walkscan-office-small-" + std::to_string(points));
    auto m = testsupport::cliSceneModel(ctx, "office-small", dir, points);
    ASSERT_TRUE(m.ok()) << m.error().message;
    const EnvironmentModel& model = *m->built.model;
    std::printf("office-small: %zu points, voxel %.4f m\n", m->points, model.voxelSize);
    auto subject = loadSubject(ctx, "builtin", std::nullopt);
    ASSERT_TRUE(subject.ok()) << subject.error().message;
    const auto& truth = m->scene.truth;
    ASSERT_FALSE(truth.stairs.empty());
    const size_t treads = truth.stairs.front().treadIds.size();
    int walks = 0;
    for (const auto& pair : truth.pairs) {
        if (!pair.reachable) continue;
        const bool stairs = std::any_of(pair.routes.begin(), pair.routes.end(), [](const auto& n) { return n.stairs; });
        for (const bool back : {false, true}) {
            if (back && !stairs) continue;
            const glm::dvec3 start = back ? pair.goal : pair.start, goal = back ? pair.start : pair.goal;
            const std::string name = pair.name + (back ? " (back)" : "");
            const RouteQuery q{start, goal, *loadProfile("adult"), *parsePreference("shortest")};
            auto out = runWalkStage(ctx, PipelineConfig{}, m->built, WalkRequest{q, *subject, 0, {}});
            EXPECT_TRUE(out.ok()) << name << ": " << out.error().message; // an unreachable goal is an error here
            if (!out.ok()) continue;
            const WalkResult* w = &out->walk;
            ++walks;
            double nosing = 1e9;
            for (const auto& s : w->steps)
                if (s.mode == StepMode::StairsUp || s.mode == StepMode::StairsDown)
                    nosing = std::min(nosing, s.minClearance);
            const auto perTread = footprintsPerTread(*w, truth, model.origin);
            size_t once = 0;
            for (const auto& [id, n] : perTread) once += n == 1;
            std::printf("%s: %s, slip %.2f mm, penetration %.2f mm, float %.2f mm, %d unsupported (%.1f mm up, %d "
                        "not measured)",
                        name.c_str(), w->reachedGoal ? "reached" : "stopped", w->metrics.footSlipMm,
                        w->metrics.penetrationMm, w->metrics.floatMm, w->metrics.unsupportedSteps,
                        std::isnan(w->metrics.unsupportedFloatMm) ? 0.0 : w->metrics.unsupportedFloatMm,
                        w->metrics.unmeasuredUnsupportedSteps);
            if (stairs) std::printf(", nosing %.1f mm, %zu of %zu treads stepped on once", nosing * 1000, once, treads);
            std::printf("\n");
            EXPECT_TRUE(w->reachedGoal) << name << ": " << w->stopReason;
            EXPECT_LE(w->metrics.penetrationMm, 5.0) << name;
            EXPECT_LE(w->metrics.floatMm, 5.0) << name;
            EXPECT_LE(w->metrics.footSlipMm, 1.0) << name;
            if (!stairs) continue;
            EXPECT_GE(nosing, 0.02 - 1e-4) << name;
            EXPECT_EQ(once, treads) << name << ": a tread skipped or stepped on twice";
            EXPECT_EQ(perTread.size(), treads) << name;
        }
    }
    EXPECT_EQ(walks, 7) << "five truth pairs an adult reaches, two of them by the stairs and back";
}

/// office-small at `points` (0: the preset's own density) as the command line models it, in TempDir's `dirName`, and
/// its truth pair `name` walked by the built-in subject (back: from the pair's goal to its start), the walk's contact
/// figures printed after `label`; a failure on the way is the test's, and the walk must reach its goal.
std::optional<WalkOutput> walkTruthPair(const char* dirName, size_t points, const std::string& name, bool back,
                                        const PipelineConfig& cfg, const char* label) {
    Context ctx;
    auto m =
        testsupport::cliSceneModel(ctx, "office-small", std::filesystem::path(::testing::TempDir()) / dirName, points);
    if (!m.ok()) {
        ADD_FAILURE() << m.error().message;
        return std::nullopt;
    }
    auto subject = loadSubject(ctx, "builtin", std::nullopt);
    if (!subject.ok()) {
        ADD_FAILURE() << subject.error().message;
        return std::nullopt;
    }
    const auto& pairs = m->scene.truth.pairs;
    const auto pair = std::find_if(pairs.begin(), pairs.end(), [&](const auto& p) { return p.name == name; });
    if (pair == pairs.end()) {
        ADD_FAILURE() << "no truth pair " << name;
        return std::nullopt;
    }
    const RouteQuery q{back ? pair->goal : pair->start, back ? pair->start : pair->goal, *loadProfile("adult"),
                       *parsePreference("shortest")};
    auto out = runWalkStage(ctx, cfg, m->built, WalkRequest{q, *subject, 0, {}});
    if (!out.ok()) {
        ADD_FAILURE() << out.error().message;
        return std::nullopt;
    }
    const WalkMetrics& w = out->walk.metrics;
    std::printf("%s: slip %.2f mm, penetration %.2f mm, float %.2f mm\n", label, w.footSlipMm, w.penetrationMm,
                w.floatMm);
    EXPECT_TRUE(out->walk.reachedGoal) << out->walk.stopReason;
    return std::move(*out);
}

} // namespace

TEST_P(WalkOfficeSmall, EveryTruthPairAndEachStairPairBackWalksWithinTheContactBounds) {
    walkEveryPair(GetParam());
}

TEST_P(WalkOfficeSmallDefault, EveryTruthPairAndEachStairPairBackWalksWithinTheContactBounds) {
    walkEveryPair(GetParam());
}

// With the flat stance foot twisting as the clip's (WalkConfig::stanceFootTwist), at 3 M points. Room C to room D: a
// stance toe tip's plant, read on a lone walk point 2.8 cm above the floor at the edge of the 3 cm disc about the
// tip's layout place, kept that height where the tip touched down 1.4 mm away, and the foot stood 5-28 mm above the
// floor through its stance (float 27.78 mm) until the level stance lowered such a plant onto the walk points beneath
// (Walker::lowerRaisedPlants). Room A to room C: the ball of a foot twisting about its heel came under a walk point
// 5.5 mm up at the edge of its 3 cm disc and the foot was turned about it at its plant on the floor (penetration
// 5.53 mm) until the twist raised an untouched carrier's plant onto the walk points beneath it. Corridor to
// mezzanine: the walk reached the landing between the flights with its stance heel 2 cm further back than the held
// walk's, no walk point within 3 cm of the ball, and the stair stance laid the foot flat heel to tip, its ball
// sinking 14.1 mm into the landing as the heel rose (slip 3.50 mm), until the ball rested where heel and tip do.
TEST(WalkOfficeSmallTwist, RoomsAToCAndCToDKeepTheTwistingStanceFootOnTheFloor) {
    Context ctx;
    const auto dir = std::filesystem::path(::testing::TempDir()) / "walkscan-office-small-twist-3000000";
    auto m = testsupport::cliSceneModel(ctx, "office-small", dir, 3000000);
    ASSERT_TRUE(m.ok()) << m.error().message;
    auto subject = loadSubject(ctx, "builtin", std::nullopt);
    ASSERT_TRUE(subject.ok()) << subject.error().message;
    const auto& pairs = m->scene.truth.pairs;
    PipelineConfig cfg;
    cfg.walk.stanceFootTwist = true;
    for (const std::string name : {"room A to room C", "room C to room D", "corridor to mezzanine"}) {
        const auto pair = std::find_if(pairs.begin(), pairs.end(), [&](const auto& p) { return p.name == name; });
        ASSERT_NE(pair, pairs.end()) << name;
        const RouteQuery q{pair->start, pair->goal, *loadProfile("adult"), *parsePreference("shortest")};
        auto out = runWalkStage(ctx, cfg, m->built, WalkRequest{q, *subject, 0, {}});
        ASSERT_TRUE(out.ok()) << name << ": " << out.error().message;
        const WalkMetrics& w = out->walk.metrics;
        std::printf("%s, twisting stance foot: slip %.2f mm, penetration %.2f mm, float %.2f mm\n", name.c_str(),
                    w.footSlipMm, w.penetrationMm, w.floatMm);
        EXPECT_TRUE(out->walk.reachedGoal) << name << ": " << out->walk.stopReason;
        EXPECT_LE(w.floatMm, 5.0) << name;
        EXPECT_LE(w.penetrationMm, 5.0) << name;
        EXPECT_LE(w.footSlipMm, 1.0) << name;
    }
}

// At 3 M points, room C to room D with the held stance foot: a trailing toe tip came down under the highest walk point
// within 3 cm, its plant 2.3 mm under that point and the tip still over its plant's contact band, so the walker left
// it free while the metrics had it as the loaded point, and it slid 2.5 mm (slip 2.61 mm) until it touched down where
// the metrics see it touch (Walker::pinLeg).
TEST(WalkOfficeSmallTrailing, RoomCToRoomDAt3MTouchesTheTrailingToeTipDownWhereTheMetricsSeeIt) {
    const auto out = walkTruthPair("walkscan-office-small-trailing-3000000", 3000000, "room C to room D", false,
                                   PipelineConfig{}, "room C to room D, 3 M points");
    ASSERT_TRUE(out);
    const WalkMetrics& w = out->walk.metrics;
    EXPECT_LE(w.footSlipMm, 1.0);
    EXPECT_LE(w.penetrationMm, 5.0);
    EXPECT_LE(w.floatMm, 5.0);
}

// At 2 M points, mezzanine to room D with the held stance foot (the truth pair walked back): in a level turning step
// near room D's door the swing toe fell short of its clearance and the vault rolled the stance foot onto its toe tip,
// while the ball, its plant 2.4 mm under the highest walk point within 3 cm, stood within the metrics' contact band
// of that point: the metrics' loaded point, free in the walker, it moved about the tip (slip 1.61 mm) until the vault's
// re-placement held the foot on the point the metrics load (Walker::liftSwing, restOnFootTracked's `ground`).
TEST(WalkOfficeSmallVault, MezzanineToRoomDAt2MHoldsTheVaultedStanceFootWhereTheMetricsLoadIt) {
    const auto out = walkTruthPair("walkscan-office-small-vault-2000000", 2000000, "room D to mezzanine above it", true,
                                   PipelineConfig{}, "mezzanine to room D, 2 M points");
    ASSERT_TRUE(out);
    const WalkMetrics& w = out->walk.metrics;
    EXPECT_LE(w.footSlipMm, 1.0);
    EXPECT_LE(w.penetrationMm, 5.0);
    EXPECT_LE(w.floatMm, 5.0);
    for (const auto& st : out->walk.steps) {
        if (st.mode == StepMode::Level) {
            EXPECT_LE(st.slipMm, 1.0) << "step " << st.index;
        }
    }
}

// With the twisting stance foot at 2 M points, mezzanine to room D (the truth pair walked back): the walk reaches the
// head of the flight a step earlier than the held walk, and its feet take the other sides of the treads. On tread 3
// the right foot's footprint found the walk points under heel and ball 4.9 mm apart and moved 1 cm on to where the
// ball's only walk point lay 3-3.5 cm off, which the footprint search counted as level; the foot stood on its ball
// 6.5 mm short of the nosing with no walk point the metrics see under it, over the tread below (float 155.55 mm),
// until a level sole needed a walk point within the metrics' 3 cm under its ball (Walker::stairPlanAt). The first two
// steps down, after a 34° turn at the head whose footprint's heel overhangs the nosing, slipped 3.19 and 2.26 mm: the
// stance foot on its ball with the heel up laid its toes flat, and their oblique joint swung the loaded toe tip about
// the ball, until those toes kept the flat foot's direction (Walker::stairStance).
TEST(WalkOfficeSmallTwist, MezzanineToRoomDAt2MStandsEachStairFootOnItsTread) {
    PipelineConfig cfg;
    cfg.walk.stanceFootTwist = true;
    const auto out = walkTruthPair("walkscan-office-small-twist-2000000", 2000000, "room D to mezzanine above it", true,
                                   cfg, "mezzanine to room D, twisting stance foot, 2 M points");
    ASSERT_TRUE(out);
    const WalkMetrics& w = out->walk.metrics;
    EXPECT_LE(w.floatMm, 5.0);
    EXPECT_LE(w.penetrationMm, 5.0);
    EXPECT_LE(w.footSlipMm, 1.0);
    for (const auto& st : out->walk.steps) {
        if (st.mode == StepMode::StairsDown) {
            EXPECT_LE(st.floatMm, 5.0) << "step " << st.index;
            EXPECT_LE(st.slipMm, 1.0) << "step " << st.index;
        }
    }
}

// At 3 M points, mezzanine to room D (the truth pair walked back), the held stance foot: on the first tread after the
// head's turn the stance foot stands on its ball, its heel over the nosing and its toe tip on no walk point. The
// stair stance held the foot's heel-to-toe yaw on a foot pitched 50-70 degrees with its roll at the inversion's
// limit, and the hip's rotation jumped between two solutions frame to frame: the toe tip swung 43 degrees about the
// ball and dipped 7.95 mm into the tread, until those toes too kept the flat foot's direction (Walker::stairStance).
TEST(WalkOfficeSmallStairToes, MezzanineToRoomDAt3MKeepsTheBallCarriedToesOutOfTheTread) {
    const auto out = walkTruthPair("walkscan-office-small-3000000", 3000000, "room D to mezzanine above it", true,
                                   PipelineConfig{}, "mezzanine to room D, 3 M points");
    ASSERT_TRUE(out);
    const WalkMetrics& w = out->walk.metrics;
    EXPECT_LE(w.footSlipMm, 1.0);
    EXPECT_LE(w.penetrationMm, 5.0);
    for (const auto& st : out->walk.steps) {
        if (st.mode == StepMode::StairsDown) {
            EXPECT_LE(st.penetrationMm, 5.0) << "step " << st.index;
        }
    }
}

// At the preset's own density (14.3 cm voxels, one centroid per cell on a tread) the stair walks that reach their
// goal keep the sole out of the walk points: a stair footprint whose search found no place, taken at the profile's
// height, read tread 0.32 m 2.4 cm low and put room D to mezzanine's ball 24.14 mm into the tread
// (Walker::stairPlanAt). Mezzanine to room D reaches too: it stopped on the top landing, whose few walk points (x
// 26.25-26.63 m, one centroid per 14 cm cell) and the flight's treads beyond a 3 cm disc every 10 cm along the path
// missed, so the gap ahead was not taken for one the floor goes on across (Walker::levelFootprint's resumeRadius). The
// other bounds are met there too (the default-density instance above; docs/design/measurements.md).
TEST(WalkOfficeSmallDefaultStairs, TheStairWalksThatReachKeepTheSoleOutOfTheTreads) {
    Context ctx;
    const auto dir = std::filesystem::path(::testing::TempDir()) / "walkscan-office-small-stairs-0";
    auto m = testsupport::cliSceneModel(ctx, "office-small", dir, 0);
    ASSERT_TRUE(m.ok()) << m.error().message;
    auto subject = loadSubject(ctx, "builtin", std::nullopt);
    ASSERT_TRUE(subject.ok()) << subject.error().message;
    const auto& pairs = m->scene.truth.pairs;
    for (const auto& walk : {std::pair<std::string, bool>{"corridor to mezzanine", false},
                             {"corridor to mezzanine", true},
                             {"room D to mezzanine above it", false},
                             {"room D to mezzanine above it", true}}) {
        const std::string& name = walk.first; // (a lambda may not capture a structured binding in C++20)
        const bool back = walk.second;
        const auto pair = std::find_if(pairs.begin(), pairs.end(), [&](const auto& p) { return p.name == name; });
        ASSERT_NE(pair, pairs.end()) << name;
        const RouteQuery q{back ? pair->goal : pair->start, back ? pair->start : pair->goal, *loadProfile("adult"),
                           *parsePreference("shortest")};
        auto out = runWalkStage(ctx, PipelineConfig{}, m->built, WalkRequest{q, *subject, 0, {}});
        ASSERT_TRUE(out.ok()) << name << ": " << out.error().message;
        std::printf("%s%s: penetration %.2f mm, float %.2f mm, %d unsupported steps\n", name.c_str(),
                    back ? " (back)" : "", out->walk.metrics.penetrationMm, out->walk.metrics.floatMm,
                    out->walk.metrics.unsupportedSteps);
        for (const auto& s : out->walk.steps)
            if (s.unsupported)
                std::printf("  unsupported step %d (%s): %s%s%s\n", s.index, stepModeName(s.mode),
                            unsupportedHeight(s).c_str(), s.unsupportedReason.empty() ? "" : "; ",
                            s.unsupportedReason.c_str());
        EXPECT_TRUE(out->walk.reachedGoal) << name << ": " << out->walk.stopReason;
        EXPECT_LE(out->walk.metrics.penetrationMm, 5.0) << name << (back ? " (back)" : "");
    }
}

// At the preset's own density the truth pairs walked on one level meet every contact bound. Room C to room D's toe
// tip passed a door jamb's foot in early swing over the walk voxel there, which holds the floor and the jamb's bottom
// 14 cm and whose centroid lay 6.6 cm above the floor with the floor's normal (penetration 75.52 mm); the walk-point
// grid now holds a walk voxel with a non-walk voxel on it at the level of the floor voxels beside it
// (WalkPointGrid::build), and the toe clears the floor there.
TEST(WalkOfficeSmallDefaultLevel, TheLevelPairsKeepEveryContactBound) {
    Context ctx;
    const auto dir = std::filesystem::path(::testing::TempDir()) / "walkscan-office-small-level-0";
    auto m = testsupport::cliSceneModel(ctx, "office-small", dir, 0);
    ASSERT_TRUE(m.ok()) << m.error().message;
    auto subject = loadSubject(ctx, "builtin", std::nullopt);
    ASSERT_TRUE(subject.ok()) << subject.error().message;
    int walks = 0;
    for (const auto& pair : m->scene.truth.pairs) {
        if (!pair.reachable ||
            std::any_of(pair.routes.begin(), pair.routes.end(), [](const auto& n) { return n.stairs; }))
            continue;
        const RouteQuery q{pair.start, pair.goal, *loadProfile("adult"), *parsePreference("shortest")};
        auto out = runWalkStage(ctx, PipelineConfig{}, m->built, WalkRequest{q, *subject, 0, {}});
        ASSERT_TRUE(out.ok()) << pair.name << ": " << out.error().message;
        ++walks;
        const WalkMetrics& w = out->walk.metrics;
        std::printf("%s: slip %.2f mm, penetration %.2f mm, float %.2f mm\n", pair.name.c_str(), w.footSlipMm,
                    w.penetrationMm, w.floatMm);
        EXPECT_TRUE(out->walk.reachedGoal) << pair.name << ": " << out->walk.stopReason;
        EXPECT_LE(w.penetrationMm, 5.0) << pair.name;
        EXPECT_LE(w.floatMm, 5.0) << pair.name;
        EXPECT_LE(w.footSlipMm, 1.0) << pair.name;
    }
    EXPECT_EQ(walks, 3) << "rooms A to C, A to B and C to D";
}

// At the preset's own density the held stance foot of a level turning step on the ground floor (room D to mezzanine,
// 3 m before the lower flight, and back) stands with its heel and toe tip over no walk point within the metrics' 3 cm
// (going back: its ball over none, the toe tip's walk point 4.8 mm below the heel's). Planted at the heel's height, 2.1
// mm below the ball's walk point, the foot rocked from one plant to another as the clip's ankle and toe move, and the
// point that the walk points carry by the metrics' rule drifted while another plant held the foot: slip 1.12 and 1.09
// mm. Such a plant now lies on the sole line fitted under the foot (Walker::planeMissingPlants): 0.45 and 0.75 mm.
TEST(WalkOfficeSmallDefaultSlip, TheLevelTurningStepsBeforeTheFlightKeepTheLoadedPointInPlace) {
    Context ctx;
    const auto dir = std::filesystem::path(::testing::TempDir()) / "walkscan-office-small-slip-0";
    auto m = testsupport::cliSceneModel(ctx, "office-small", dir, 0);
    ASSERT_TRUE(m.ok()) << m.error().message;
    auto subject = loadSubject(ctx, "builtin", std::nullopt);
    ASSERT_TRUE(subject.ok()) << subject.error().message;
    const auto& pairs = m->scene.truth.pairs;
    const auto pair = std::find_if(pairs.begin(), pairs.end(),
                                   [](const auto& p) { return p.name == "room D to mezzanine above it"; });
    ASSERT_NE(pair, pairs.end());
    for (const bool back : {false, true}) {
        const RouteQuery q{back ? pair->goal : pair->start, back ? pair->start : pair->goal, *loadProfile("adult"),
                           *parsePreference("shortest")};
        auto out = runWalkStage(ctx, PipelineConfig{}, m->built, WalkRequest{q, *subject, 0, {}});
        ASSERT_TRUE(out.ok()) << out.error().message;
        const WalkMetrics& w = out->walk.metrics;
        std::printf("room D to mezzanine%s: slip %.2f mm, penetration %.2f mm, float %.2f mm\n", back ? " (back)" : "",
                    w.footSlipMm, w.penetrationMm, w.floatMm);
        EXPECT_TRUE(out->walk.reachedGoal) << out->walk.stopReason;
        EXPECT_LE(w.footSlipMm, 1.0) << (back ? "back" : "");
        EXPECT_LE(w.penetrationMm, 5.0) << (back ? "back" : "");
        EXPECT_LE(w.floatMm, 5.0) << (back ? "back" : "");
    }
}

// At the preset's own density with the twisting stance foot, room D to mezzanine: the walk reaches the landing between
// the flights with the stance foot of the first step up the upper flight flat on the landing, no walk point within the
// metrics' 3 cm of its ball or toe tip (one centroid per 14 cm cell). Its heel alone rested by the walk points, so the
// stair stance held the foot at its heel and, the ankle capped as the shank leaned, its forefoot sank 53.05 mm into the
// landing (slip 7.14 mm as the next steps' trailing foot) until a forefoot point the terrain profile puts on the
// stance foot's own level short of the riser up rests on that level (Walker::stairStep).
TEST(WalkOfficeSmallTwist, RoomDToMezzanineAtTheDefaultDensityRestsTheForefootOnTheLandingBeforeTheUpperFlight) {
    PipelineConfig cfg;
    cfg.walk.stanceFootTwist = true;
    const auto out = walkTruthPair("walkscan-office-small-twist-0", 0, "room D to mezzanine above it", false, cfg,
                                   "room D to mezzanine, twisting stance foot, default density");
    ASSERT_TRUE(out);
    const WalkMetrics& w = out->walk.metrics;
    EXPECT_LE(w.penetrationMm, 5.0);
    EXPECT_LE(w.footSlipMm, 1.0);
    for (const auto& st : out->walk.steps) {
        if (st.mode == StepMode::StairsUp) {
            EXPECT_LE(st.penetrationMm, 5.0) << "step " << st.index;
        }
    }
}

// 2 and 3 million points (3 M: 0.52° steps, the densest measured), and the preset's own density.
INSTANTIATE_TEST_SUITE_P(Points, WalkOfficeSmall, ::testing::Values(size_t(2000000), size_t(3000000)),
                         [](const auto& p) { return std::to_string(p.param); });
INSTANTIATE_TEST_SUITE_P(Points, WalkOfficeSmallDefault, ::testing::Values(size_t(0)),
                         [](const auto&) { return std::string("default"); });
