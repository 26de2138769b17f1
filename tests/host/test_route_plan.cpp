// The macro level on a building from analytic geometry: corridor, two rooms, a closed room; doors of known widths.
#include "nav_graph.h"
#include "synthetic_model.h"

#include "navgraph/navgraph.h"
#include "route/route.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace host;

namespace {

constexpr double VOXEL = 0.05;

// Floor 14 × 9 m at z = 0. The corridor (y < 2) is separated from the rooms by a wall at y ∈ [2, 2.2] with three
// doors: A1 x ∈ [1.5, 2.4] (0.90 m, with a 2 cm threshold), A2 x ∈ [4.0, 5.2] (1.20 m) into room A, B x ∈ [9.0, 9.7]
// (0.70 m) into room B. Room C (x > 12) has no door.
struct Building {
    testsupport::SyntheticModel geo{VOXEL};
    EnvironmentModel model;
    NavGraph graph;
    Building() {
        geo.floor(0, 0, 14, 9, 0, 0);
        const double H = 2.5;
        geo.solid(-0.2, -0.2, 14.2, 0, 0, H);
        geo.solid(-0.2, 9, 14.2, 9.2, 0, H);
        geo.solid(-0.2, 0, 0, 9, 0, H);
        geo.solid(14, 0, 14.2, 9, 0, H);
        geo.solid(0, 2, 1.5, 2.2, 0, H);
        geo.solid(2.4, 2, 4.0, 2.2, 0, H);
        geo.solid(5.2, 2, 9.0, 2.2, 0, H);
        geo.solid(9.7, 2, 14, 2.2, 0, H);
        geo.solid(7, 2.2, 7.2, 9, 0, H);
        geo.solid(12, 2.2, 12.2, 9, 0, H);
        geo.bump(1.5, 2.0, 2.4, 2.2, 0, 0.02);
        model = geo.build();
        graph = testsupport::buildGraphOrFail(model);
    }
};

const Building& building() {
    static const Building b;
    return b;
}

RouteQuery query(glm::dvec3 s, glm::dvec3 g, const std::string& profile = "adult",
                 const std::string& pref = "shortest") {
    RouteQuery q;
    q.start = s;
    q.goal = g;
    q.profile = *loadProfile(profile);
    q.preference = *parsePreference(pref);
    return q;
}

double distanceToWalls(const Building& b, const glm::dvec3& p) {
    double d = 1e9;
    for (const auto& s : b.geo.solids()) d = std::min(d, s.distanceXY(p.x, p.y));
    return d;
}

} // namespace

TEST(Route, FindsTheRoomThroughADoorWithDistinctAlternatives) {
    const auto& b = building();
    Context ctx;
    auto r = planRoute(ctx, RouteConfig{}, b.model, b.graph, query({11, 1, 0}, {3, 6, 0}));
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_TRUE(r->reachable) << r->reason;
    ASSERT_GE(r->paths.size(), 2u) << "two doors lead into room A";
    EXPECT_EQ(r->chosen, 0);
    for (size_t i = 1; i < r->paths.size(); ++i) {
        EXPECT_NE(r->paths[i].nodes, r->paths[0].nodes);
        EXPECT_GE(r->paths[i].cost, r->paths[0].cost);
    }
    // The straight-line distance is ≈ 9.4 m; the route through a door cannot be shorter.
    EXPECT_GT(r->paths[0].terms.length, 9.0);
    EXPECT_LT(r->paths[0].terms.length, 13.0);
    ASSERT_GT(r->trajectory.points.size(), 50u);
    const auto& end = r->trajectory.floor.back();
    EXPECT_LT(std::hypot(end.x - 3, end.y - 6), 0.1) << "the trajectory ends at the goal";
}

TEST(Route, TrajectoryNeverComesCloserToATrueWallThanItPromises) {
    const auto& b = building();
    Context ctx;
    for (auto [s, g] : {std::pair<glm::dvec3, glm::dvec3>{{11, 1, 0}, {3, 6, 0}}, {{0.5, 1, 0}, {10.5, 6, 0}}}) {
        auto r = planRoute(ctx, RouteConfig{}, b.model, b.graph, query(s, g));
        ASSERT_TRUE(r.ok() && r->reachable);
        const auto& t = r->trajectory;
        for (size_t i = 0; i < t.floor.size(); ++i) {
            // Node radii are within one voxel of the truth; the promise is built on them.
            EXPECT_GE(distanceToWalls(b, t.floor[i]) + VOXEL, t.promised[i]) << "point " << i;
        }
        // Where the passage allows (everywhere but the 0.70 m door and the ends), the full half-width + margin.
        size_t full = 0;
        for (double p : t.promised) full += p >= 0.349;
        EXPECT_GT(full, t.promised.size() * 7 / 10);
    }
}

TEST(Route, WheelchairIsStoppedByTheNarrowDoorWithTheReason) {
    const auto& b = building();
    Context ctx;
    auto adult = planRoute(ctx, RouteConfig{}, b.model, b.graph, query({1, 1, 0}, {10.5, 6, 0}));
    ASSERT_TRUE(adult.ok());
    EXPECT_TRUE(adult->reachable) << "0.70 m is wide enough for an adult (0.60 m)";
    auto chair = planRoute(ctx, RouteConfig{}, b.model, b.graph, query({1, 1, 0}, {10.5, 6, 0}, "wheelchair"));
    ASSERT_TRUE(chair.ok());
    EXPECT_FALSE(chair->reachable);
    EXPECT_NE(chair->reason.find("narrower than 0.80 m"), std::string::npos) << chair->reason;
    auto chairA = planRoute(ctx, RouteConfig{}, b.model, b.graph, query({1, 1, 0}, {3, 6, 0}, "wheelchair"));
    ASSERT_TRUE(chairA.ok());
    EXPECT_TRUE(chairA->reachable) << "room A has doors of 0.90 and 1.20 m: " << chairA->reason;
}

TEST(Route, ClosedRoomIsNotConnected) {
    const auto& b = building();
    Context ctx;
    auto r = planRoute(ctx, RouteConfig{}, b.model, b.graph, query({1, 1, 0}, {13, 6, 0}));
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_FALSE(r->reachable);
    EXPECT_NE(r->reason.find("not connected"), std::string::npos) << r->reason;
}

TEST(Route, WidestPreferenceTakesTheWiderDoor) {
    const auto& b = building();
    Context ctx;
    auto shortest = planRoute(ctx, RouteConfig{}, b.model, b.graph, query({0.5, 1, 0}, {1.5, 6, 0}));
    auto widest = planRoute(ctx, RouteConfig{}, b.model, b.graph, query({0.5, 1, 0}, {1.5, 6, 0}, "adult", "widest"));
    ASSERT_TRUE(shortest.ok() && widest.ok() && shortest->reachable && widest->reachable);
    auto doorX = [&](const RouteResult& r) {
        // Where the chosen trajectory crosses the door wall (y = 2.1).
        const auto& f = r.trajectory.floor;
        for (size_t i = 1; i < f.size(); ++i)
            if (f[i - 1].y < 2.1 && f[i].y >= 2.1) return f[i].x;
        return -1.0;
    };
    EXPECT_LT(doorX(*shortest), 2.5) << "the shortest way uses door A1";
    EXPECT_GT(doorX(*widest), 3.9) << "the widest way uses the 1.20 m door A2";
    EXPECT_GT(widest->paths[0].minWidth, shortest->paths[0].minWidth);
}

TEST(Route, BadQueriesAreClearErrors) {
    const auto& b = building();
    Context ctx;
    auto off = planRoute(ctx, RouteConfig{}, b.model, b.graph, query({1, 1, 3}, {3, 6, 0}));
    ASSERT_FALSE(off.ok());
    EXPECT_EQ(off.error().code, ErrorCode::BadInput);
    EXPECT_NE(off.error().message.find("start"), std::string::npos) << off.error().message;
    auto offGoal = planRoute(ctx, RouteConfig{}, b.model, b.graph, query({1, 1, 0}, {30, 6, 0}));
    ASSERT_FALSE(offGoal.ok());
    EXPECT_NE(offGoal.error().message.find("goal"), std::string::npos);
    EXPECT_FALSE(planRoute(ctx, RouteConfig{}, b.model, b.graph, query({NAN, 1, 0}, {3, 6, 0})).ok());
    auto same = planRoute(ctx, RouteConfig{}, b.model, b.graph, query({3, 6, 0}, {3, 6, 0}));
    ASSERT_FALSE(same.ok());
    EXPECT_NE(same.error().message.find("same"), std::string::npos);
    NavGraph empty;
    EXPECT_FALSE(planRoute(ctx, RouteConfig{}, b.model, empty, query({1, 1, 0}, {3, 6, 0})).ok());
}

TEST(Route, TrajectoryNeverTurnsOnTheSpotWhereverTheStartIs) {
    // Starts all along the corridor, each 1 m from the wall: wherever the start lies in its node's cylinder, the
    // walker heads off without first stepping back to a node centre behind it and turning round, which shows as a
    // curvature spike near the start.
    const auto& b = building();
    RoutePlanner planner(b.model, b.graph);
    Context ctx;
    for (const glm::dvec3 goal : {glm::dvec3{3, 6, 0}, {10.5, 6, 0}}) {
        double worst = 0, worstX = 0;
        for (double x = 0.4; x < 13.6; x += 0.07) {
            auto r = planner.plan(ctx, RouteConfig{}, query({x, 1.0, 0}, goal));
            ASSERT_TRUE(r.ok() && r->reachable) << x;
            const Trajectory& t = r->trajectory;
            for (size_t i = 0; i < t.curvature.size() && t.floor[i].y < 1.5; ++i) {
                if (std::hypot(t.floor[i].x - x, t.floor[i].y - 1.0) > 0.5) break; // the first half metre
                if (std::abs(t.curvature[i]) > worst) worst = std::abs(t.curvature[i]), worstX = x;
            }
        }
        // Heading off towards a door 1 m away needs no turn tighter than about a 0.1 m radius.
        EXPECT_LT(worst, 10.0) << "start at x = " << worstX << " for the goal at x = " << goal.x;
    }
}
