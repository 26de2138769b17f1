// The macro level on built-in scenes, end to end: simulated scan → environment model → navigation graph → routes,
// checked against each scene's truth (its start/goal pairs and its walls).
#include "model/model_build.h"
#include "navgraph/navgraph.h"
#include "route/route.h"
#include "route/search_graph.h"
#include "scene_model.h"
#include "scenes/scenes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>

using namespace host;

namespace {

struct Pipeline {
    scenes::BuiltScene scene;
    EnvironmentModel model;
    NavGraph graph;
    std::unique_ptr<RoutePlanner> planner;
};

const Pipeline& pipeline(const std::string& preset) {
    static std::map<std::string, std::unique_ptr<Pipeline>> cache;
    auto& slot = cache[preset];
    if (slot) return *slot;
    slot = std::make_unique<Pipeline>();
    Context ctx;
    // Scans dense enough for 5 cm voxels everywhere on the floors (the graph's own scene tests use the same); the
    // ramps at a grazing angle need more points than the flat presets.
    const size_t points = preset == "office-small" ? 3000000 : preset == "ramps" ? 2000000 : 600000;
    auto m = testsupport::sceneModel(ctx, preset, points, 0.05);
    if (!m) {
        ADD_FAILURE() << m.error().message;
        return *slot;
    }
    slot->scene = std::move(m->scene);
    slot->model = std::move(m->model);
    slot->graph = std::move(m->graph);
    slot->planner = std::make_unique<RoutePlanner>(slot->model, slot->graph);
    return *slot;
}

RouteQuery queryFor(const scenes::PairSpec& pair, const glm::dvec3& origin, const std::string& profile) {
    // Truth coordinates are the scene's; the model's world frame is the scan's, which is the scene's frame.
    (void)origin;
    return {pair.start, pair.goal, *loadProfile(profile), *parsePreference("shortest")};
}

scenes::AbilityLimits limitsOf(const AbilityProfile& p) {
    scenes::AbilityLimits l;
    l.maxStep = p.maxStepUp;
    l.minWidth = p.minPassageWidth;
    l.stairs = p.mayUseStairs;
    l.maxSlopeDeg = p.maxSlopeDeg;
    return l;
}

class RouteOnScene : public ::testing::TestWithParam<std::string> {};
class RouteAtDefaultDensity : public ::testing::TestWithParam<std::string> {};

} // namespace

TEST_P(RouteOnScene, EveryKnownPairGetsTheKnownAnswerForEachProfile) {
    const Pipeline& p = pipeline(GetParam());
    ASSERT_TRUE(p.planner) << "pipeline failed";
    ASSERT_FALSE(p.scene.truth.pairs.empty());
    Context ctx;
    for (const std::string profile : {"adult", "wheelchair"}) {
        for (const auto& pair : p.scene.truth.pairs) {
            const RouteQuery q = queryFor(pair, p.model.origin, profile);
            const scenes::Reachability truth = scenes::reachableFor(pair, limitsOf(q.profile));
            auto r = p.planner->plan(ctx, RouteConfig{}, q);
            ASSERT_TRUE(r.ok()) << pair.name << " (" << profile << "): " << r.error().message;
            EXPECT_EQ(r->reachable, truth.reachable)
                << GetParam() << ": " << pair.name << " (" << profile << "): truth says '" << truth.reason
                << "', route says '" << r->reason << "'";
            // The reason names the truth's obstacle.
            if (!truth.reachable && !r->reachable && !truth.reason.empty()) {
                // The reason names the same kind of obstacle as the truth (a step over a floor barrier is a threshold).
                for (const char* word : {"stairs", "narrower", "no door", "step"}) {
                    if (truth.reason.find(word) == std::string::npos) continue;
                    const std::string w = word;
                    const bool named = w == "no door" ? r->reason.find("not connected") != std::string::npos
                                       : w == "step"  ? r->reason.find("step") != std::string::npos ||
                                                           r->reason.find("threshold") != std::string::npos
                                                     : r->reason.find(w) != std::string::npos;
                    EXPECT_TRUE(named) << GetParam() << ": " << pair.name << ": truth '" << truth.reason << "' vs '"
                                       << r->reason << "'";
                }
            }
        }
    }
}

TEST_P(RouteOnScene, TrajectoriesKeepTheirPromiseAgainstTheTrueWalls) {
    const Pipeline& p = pipeline(GetParam());
    ASSERT_TRUE(p.planner);
    Context ctx;
    const double voxel = p.model.voxelSize;
    for (const auto& pair : p.scene.truth.pairs) {
        if (!pair.reachable) continue;
        auto r = p.planner->plan(ctx, RouteConfig{}, queryFor(pair, p.model.origin, "adult"));
        ASSERT_TRUE(r.ok() && r->reachable) << pair.name;
        const auto& t = r->trajectory;
        for (size_t i = 0; i < t.floor.size(); ++i) {
            const glm::dvec3 w = t.floor[i] + p.model.origin;
            const double d = p.scene.truth.distanceToNearestObstacle(w);
            // Node radii carry up to one voxel of error (the graph's own acceptance), scan noise a few mm more.
            EXPECT_GE(d + voxel + 0.01, t.promised[i]) << pair.name << " point " << i << " at " << w.x << "," << w.y;
        }
        for (size_t i = 1; i < r->paths.size(); ++i) EXPECT_NE(r->paths[i].nodes, r->paths[0].nodes);
    }
}

TEST(RouteOnOffice, WheelchairAvoidsTheStairsAndTheNarrowPassage) {
    const Pipeline& p = pipeline("office-small");
    ASSERT_TRUE(p.planner);
    Context ctx;
    for (const auto& pair : p.scene.truth.pairs) {
        RouteQuery q = queryFor(pair, p.model.origin, "wheelchair");
        auto r = p.planner->plan(ctx, RouteConfig{}, q);
        ASSERT_TRUE(r.ok()) << r.error().message;
        if (!r->reachable) continue;
        for (const auto& c : r->paths) {
            EXPECT_FALSE(c.usesStairs) << pair.name;
            EXPECT_GE(c.minWidth + 0.06, 0.80) << pair.name << ": a wheelchair path is at least 0.80 m wide";
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Presets, RouteOnScene, ::testing::Values("office-small", "narrow", "ramps"));

// Each preset at its own default density (`walkscan scene NAME`, no --points) through the default model: the voxel
// from --density 1000 or, where the scan is sparser, from its own point spacing. Every pair the truth says an adult
// reaches is routed.
TEST_P(RouteAtDefaultDensity, EveryReachablePairRoutesForAnAdult) {
    Context ctx;
    auto m = testsupport::sceneModel(ctx, GetParam());
    ASSERT_TRUE(m.ok()) << m.error().message;
    RoutePlanner planner(m->model, m->graph);
    for (const auto& pair : m->scene.truth.pairs) {
        if (!pair.reachable) continue;
        auto r = planner.plan(ctx, RouteConfig{}, queryFor(pair, m->model.origin, "adult"));
        ASSERT_TRUE(r.ok()) << pair.name << ": " << r.error().message;
        EXPECT_TRUE(r->reachable) << GetParam() << " (" << m->points << " points, voxel " << m->model.voxelSize
                                  << " m from " << m->model.voxelFrom << "): " << pair.name << ": " << r->reason;
    }
}

INSTANTIATE_TEST_SUITE_P(Presets, RouteAtDefaultDensity, ::testing::Values("ramps", "narrow"), [](const auto& p) {
    std::string s = p.param;
    std::replace(s.begin(), s.end(), '-', '_');
    return s;
});

namespace {
class RouteOnOfficeSmallScan : public ::testing::TestWithParam<size_t> {};
} // namespace

// The office scanned coarsely, with the voxel the model picks from the scan's spacing (0.091 m at 400 k points,
// 0.077 m at 600 k, 0.05 m at 1.5 M): every pair gets the truth's answer for an adult and a wheelchair user. These are
// the densities where unseen floor used to read as obstacles: the last tread before the landing, in the blind cone
// of the scanner standing on it (its sides a few millimetres apart, parted by the normals' noise); a tread filled at
// the landing scanner's floor height under the next tread up, its riser then a wall across the flight; and the
// mezzanine's unseen floor beside room D's floor and ceiling seen below it, taken for the edge of a drop (phantom
// passages of 0.1-0.45 m on the landing and the mezzanine). The store stays closed, the stairs stay out of a
// wheelchair's reach.
TEST_P(RouteOnOfficeSmallScan, StairPairsConnectAndEveryPairGetsTheTruthsAnswer) {
    Context ctx;
    auto m = testsupport::sceneModel(ctx, "office-small", GetParam());
    ASSERT_TRUE(m.ok()) << m.error().message;
    RoutePlanner planner(m->model, m->graph);
    size_t stairPairs = 0;
    for (const std::string profile : {"adult", "wheelchair"}) {
        for (const auto& pair : m->scene.truth.pairs) {
            const RouteQuery q = queryFor(pair, m->model.origin, profile);
            const scenes::Reachability truth = scenes::reachableFor(pair, limitsOf(q.profile));
            auto r = planner.plan(ctx, RouteConfig{}, q);
            ASSERT_TRUE(r.ok()) << pair.name << " (" << profile << "): " << r.error().message;
            EXPECT_EQ(r->reachable, truth.reachable)
                << m->points << " points, voxel " << m->model.voxelSize << " m: " << pair.name << " (" << profile
                << "): truth says '" << truth.reason << "', route says '" << r->reason << "'";
            const bool stairs =
                std::any_of(pair.routes.begin(), pair.routes.end(), [](const auto& n) { return n.stairs; });
            stairPairs += profile == "adult" && pair.reachable && stairs;
        }
    }
    EXPECT_GE(stairPairs, 2u) << "the office's truth has lost its stair pairs";
}

INSTANTIATE_TEST_SUITE_P(Points, RouteOnOfficeSmallScan,
                         ::testing::Values(size_t(400000), size_t(600000), size_t(1500000), size_t(2000000)),
                         [](const auto& p) { return std::to_string(p.param); });
