// Why a profile cannot reach a goal: the limits that bind, each with its obstacle's measured value and place, on a
// building from analytic geometry whose doors each block a wheelchair in a known way.
#include "nav_graph.h"
#include "synthetic_model.h"

#include "navgraph/navgraph.h"
#include "route/route.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

using namespace host;

namespace {

constexpr double VOXEL = 0.05;

// Floor 20 × 9 m at z = 0: a corridor (y < 2), a wall y ∈ [2, 2.2] with the doors, four rooms behind it.
//   room T (x < 5):        one 1.0 m door x ∈ [2, 3] with a 3 cm threshold
//   room W (5.2 < x < 10): one 0.70 m door x ∈ [7, 7.7], flush
//   room E (10.2 < x < 15): a 0.70 m flush door x ∈ [11, 11.7] and a 1.0 m door x ∈ [13, 14] with a 3 cm threshold
//   room B (x > 15.2):     one 0.70 m door x ∈ [17, 17.7] with a 3 cm threshold
// The wheelchair profile needs 0.80 m and takes at most 2 cm; an adult passes everywhere.
struct Building {
    testsupport::SyntheticModel geo{VOXEL};
    EnvironmentModel model;
    NavGraph graph;
    Building() {
        const double H = 2.5;
        geo.floor(0, 0, 20, 9, 0, 0);
        geo.solid(-0.2, -0.2, 20.2, 0, 0, H);
        geo.solid(-0.2, 9, 20.2, 9.2, 0, H);
        geo.solid(-0.2, 0, 0, 9, 0, H);
        geo.solid(20, 0, 20.2, 9, 0, H);
        const double doors[][2] = {{2, 3}, {7, 7.7}, {11, 11.7}, {13, 14}, {17, 17.7}};
        double x = 0;
        for (const auto& d : doors) {
            geo.solid(x, 2, d[0], 2.2, 0, H);
            x = d[1];
        }
        geo.solid(x, 2, 20, 2.2, 0, H);
        for (double wx : {5.0, 10.0, 15.0}) geo.solid(wx, 2.2, wx + 0.2, 9, 0, H);
        for (const auto& d : {doors[0], doors[3], doors[4]}) geo.bump(d[0], 2.0, d[1], 2.2, 0, 0.03);
        model = geo.build();
        graph = testsupport::buildGraphOrFail(model);
    }
};

const Building& building() {
    static const Building b;
    return b;
}

RouteResult plan(const glm::dvec3& goal, const std::string& profile) {
    const Building& b = building();
    RouteQuery q;
    q.start = {1, 1, 0};
    q.goal = goal;
    q.profile = *loadProfile(profile);
    q.preference = *parsePreference("shortest");
    Context ctx;
    auto r = planRoute(ctx, RouteConfig{}, b.model, b.graph, q);
    if (!r) {
        ADD_FAILURE() << r.error().message;
        return {};
    }
    return std::move(*r);
}

/// One obstacle named in a reason: "<what> <value> m is <...> than <limit> m at (x,y,z)".
struct Named {
    std::string what;
    double value = 0, limit = 0, x = 0, y = 0;
};

/// The obstacles a reason names, in order, and the ways they belong to (ways are separated by "; ").
std::vector<std::vector<Named>> parseReason(const std::string& reason) {
    std::vector<std::vector<Named>> ways(1);
    size_t pos = 0;
    while (pos < reason.size()) {
        size_t end = reason.find("; ", pos);
        if (end == std::string::npos) end = reason.size();
        const std::string way = reason.substr(pos, end - pos);
        size_t p = 0;
        while (p < way.size()) {
            size_t e = way.find(" and ", p);
            if (e == std::string::npos) e = way.size();
            const std::string item = way.substr(p, e - p);
            Named n;
            char what[32] = {0}, cmp[32] = {0};
            double z = 0;
            if (std::sscanf(item.c_str(), "%31s %lf m is %31s than %lf m at (%lf,%lf,%lf)", what, &n.value, cmp,
                            &n.limit, &n.x, &n.y, &z) == 7) {
                n.what = what;
                ways.back().push_back(n);
            } else {
                ADD_FAILURE() << "cannot read '" << item << "' in '" << reason << "'";
            }
            p = e + 5;
        }
        pos = end + 2;
        if (pos < reason.size()) ways.emplace_back();
    }
    return ways;
}

// Every value is the graph's measurement: door widths come within two voxels of the truth (node radii carry up to one
// voxel of error on each side), thresholds within a few millimetres (they are sampled from exact floor points).
constexpr double WIDTH_TOLERANCE = 2 * VOXEL;
constexpr double HEIGHT_TOLERANCE = 0.005;

} // namespace

TEST(RouteReason, AdultReachesEveryRoom) {
    for (glm::dvec3 goal : {glm::dvec3{2.5, 6, 0}, {7.5, 6, 0}, {12.5, 6, 0}, {17.5, 6, 0}}) {
        const RouteResult r = plan(goal, "adult");
        EXPECT_TRUE(r.reachable) << goal.x << ": " << r.reason;
    }
}

TEST(RouteReason, AWideDoorWithAHighThresholdIsNamedByItsThreshold) {
    const RouteResult r = plan({2.5, 6, 0}, "wheelchair");
    ASSERT_FALSE(r.reachable);
    EXPECT_EQ(r.reason.find("narrower"), std::string::npos) << "the 1.0 m door is wide enough: " << r.reason;
    const auto ways = parseReason(r.reason);
    ASSERT_EQ(ways.size(), 1u) << r.reason;
    ASSERT_EQ(ways[0].size(), 1u) << r.reason;
    const Named& n = ways[0][0];
    EXPECT_EQ(n.what, "threshold") << r.reason;
    EXPECT_NEAR(n.value, 0.03, HEIGHT_TOLERANCE) << r.reason;
    EXPECT_NEAR(n.limit, 0.02, 1e-9) << r.reason;
    EXPECT_NEAR(n.x, 2.5, 0.6) << "at door T: " << r.reason;
    EXPECT_NEAR(n.y, 2.1, 0.6) << "at door T: " << r.reason;
}

TEST(RouteReason, ANarrowFlushDoorIsNamedByItsWidth) {
    const RouteResult r = plan({7.5, 6, 0}, "wheelchair");
    ASSERT_FALSE(r.reachable);
    EXPECT_EQ(r.reason.find("threshold"), std::string::npos) << "door W is flush: " << r.reason;
    const auto ways = parseReason(r.reason);
    ASSERT_EQ(ways.size(), 1u) << r.reason;
    ASSERT_EQ(ways[0].size(), 1u) << r.reason;
    const Named& n = ways[0][0];
    EXPECT_EQ(n.what, "passage") << r.reason;
    EXPECT_NEAR(n.value, 0.70, WIDTH_TOLERANCE) << r.reason;
    EXPECT_NEAR(n.limit, 0.80, 1e-9) << r.reason;
    EXPECT_NEAR(n.x, 7.35, 0.6) << "at door W: " << r.reason;
}

TEST(RouteReason, TwoDoorsBlockedDifferentlyAreBothNamedAsSeparateWays) {
    const RouteResult r = plan({12.5, 6, 0}, "wheelchair");
    ASSERT_FALSE(r.reachable);
    const auto ways = parseReason(r.reason);
    ASSERT_EQ(ways.size(), 2u) << "relaxing either limit alone opens a door: " << r.reason;
    std::vector<std::string> kinds;
    for (const auto& w : ways) {
        ASSERT_EQ(w.size(), 1u) << r.reason;
        kinds.push_back(w[0].what);
        if (w[0].what == "passage") {
            EXPECT_NEAR(w[0].x, 11.35, 0.6) << r.reason;
        }
        if (w[0].what == "threshold") {
            EXPECT_NEAR(w[0].x, 13.5, 0.6) << r.reason;
        }
    }
    std::sort(kinds.begin(), kinds.end());
    EXPECT_EQ(kinds, (std::vector<std::string>{"passage", "threshold"})) << r.reason;
}

TEST(RouteReason, ANarrowDoorWithAHighThresholdNamesBothLimitsTogether) {
    const RouteResult r = plan({17.5, 6, 0}, "wheelchair");
    ASSERT_FALSE(r.reachable);
    const auto ways = parseReason(r.reason);
    ASSERT_EQ(ways.size(), 1u) << "neither limit alone opens the door: " << r.reason;
    ASSERT_EQ(ways[0].size(), 2u) << r.reason;
    std::vector<std::string> kinds{ways[0][0].what, ways[0][1].what};
    std::sort(kinds.begin(), kinds.end());
    EXPECT_EQ(kinds, (std::vector<std::string>{"passage", "threshold"})) << r.reason;
    for (const auto& n : ways[0]) {
        EXPECT_NEAR(n.x, 17.35, 0.6) << r.reason;
        EXPECT_NEAR(n.value, n.what == "passage" ? 0.70 : 0.03,
                    n.what == "passage" ? WIDTH_TOLERANCE : HEIGHT_TOLERANCE)
            << r.reason;
    }
}
