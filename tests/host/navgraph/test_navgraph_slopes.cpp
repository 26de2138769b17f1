// Ramps and steps too high: a hall with a platform 0.35 m up, reached by a 1.2 m wide ramp of about 9.9°.
#include "synthetic_model.h"

#include "navgraph/navgraph.h"

#include <gtest/gtest.h>

#include <cmath>

namespace {

constexpr double VOXEL = 0.05, PLATFORM = 0.35, PI = 3.14159265358979323846;
const double RAMP_SLOPE = std::atan(PLATFORM / 2.0); // rises 0.35 m over x∈[3,5]

struct Hall {
    host::EnvironmentModel model;
    host::NavGraph graph;
};

const Hall& hall() {
    static const Hall* h = [] {
        testsupport::SyntheticModel g(VOXEL);
        g.solid(-0.1, -0.1, 8.1, 0, 0, 2.5);
        g.solid(-0.1, 4, 8.1, 4.1, 0, 2.5);
        g.solid(-0.1, -0.1, 0, 4.1, 0, 2.5);
        g.solid(8, -0.1, 8.1, 4.1, 0, 2.5);
        g.floor(0, 0, 3, 4, 0, 0);
        g.rampX(3, 0, 5, 1.2, 0, PLATFORM, 1);
        g.solid(3, 1.2, 5, 1.3, 0, 1.0); // the ramp's kerb wall
        g.floor(3, 1.3, 5, 4, 0, 0);
        g.riserAcrossY(1.3, 4, 5.0, 0, PLATFORM, false); // the platform's edge: a step of 0.35 m
        g.floor(5, 0, 8, 4, PLATFORM, 2);
        auto* out = new Hall;
        out->model = g.build();
        host::Context ctx;
        auto r = host::buildNavGraph(ctx, {}, out->model);
        if (!r)
            ADD_FAILURE() << r.error().message;
        else
            out->graph = std::move(*r);
        return out;
    }();
    return *h;
}

TEST(NavGraphSlopes, PlatformIsReachedByTheRampOnly) {
    const auto& g = hall().graph;
    host::NodeLocator loc(g);
    int32_t floorNode = loc.nearest({1.5f, 2.f, 0.f}), top = loc.nearest({6.5f, 2.f, float(PLATFORM)});
    ASSERT_GE(floorNode, 0);
    ASSERT_GE(top, 0);
    EXPECT_EQ(g.nodes[size_t(floorNode)].component, g.nodes[size_t(top)].component);
    for (const auto& e : g.edges) {
        const auto &a = g.nodes[e.a].position, &b = g.nodes[e.b].position;
        // Crossing x = 5 beside the ramp would climb the 0.35 m step.
        if ((a.x < 5.f) != (b.x < 5.f)) {
            EXPECT_LT(std::min(a.y, b.y), 1.2f) << "edge over the step";
        }
        EXPECT_LE(std::max(e.stepUp, e.stepDown), 0.01f) << "nothing in the hall is a step one can walk";
    }
}

TEST(NavGraphSlopes, StepTooHighIsReportedWithItsHeight) {
    const auto& g = hall().graph;
    int found = 0;
    for (const auto& b : g.barriers) {
        if (b.kind != host::BarrierKind::HighStep) continue;
        ++found;
        EXPECT_NEAR(b.value, PLATFORM, 0.005);
        EXPECT_NEAR(b.position.x, 5.0, 0.1);
        EXPECT_GT(b.position.y, 1.3f);
        EXPECT_TRUE(b.edges.empty()) << "no edge can cross a step higher than the step height";
        bool low = false, high = false;
        for (uint32_t i : b.nodes) (g.nodes[i].position.z > 0.2f ? high : low) = true;
        EXPECT_TRUE(low && high) << "the nodes on both sides are listed";
    }
    EXPECT_EQ(found, 1);
}

TEST(NavGraphSlopes, SteepRampIsReportedAndItsEdgesCarryTheSlope) {
    const auto& g = hall().graph;
    int found = 0;
    for (const auto& b : g.barriers) {
        if (b.kind != host::BarrierKind::SteepSlope) continue;
        ++found;
        EXPECT_NEAR(b.value, RAMP_SLOPE, 0.5 * PI / 180);
        EXPECT_GT(b.position.x, 3.f);
        EXPECT_LT(b.position.x, 5.f);
        EXPECT_LT(b.position.y, 1.2f);
        EXPECT_FALSE(b.edges.empty());
    }
    EXPECT_EQ(found, 1);
    float steepest = 0;
    for (const auto& e : g.edges) steepest = std::max(steepest, e.slope);
    // Edges on the ramp carry its slope (within 1°: an edge may run obliquely or partly off the ramp).
    EXPECT_NEAR(steepest, RAMP_SLOPE, PI / 180);
    for (const auto& b : g.barriers) EXPECT_NE(b.kind, host::BarrierKind::SmallBarrier) << "a ramp is not a step";
}

TEST(NavGraphSlopes, AGentleRampIsNoBarrier) {
    host::NavGraphConfig cfg;
    cfg.slopeLimit = 12 * PI / 180;
    host::Context ctx;
    auto r = host::buildNavGraph(ctx, cfg, hall().model);
    ASSERT_TRUE(r.ok());
    for (const auto& b : r->barriers) EXPECT_NE(b.kind, host::BarrierKind::SteepSlope);
}

} // namespace

namespace {

// A ramp with open sides: the floor runs on along both of them, so each side is a drop that grows from nothing at the
// ramp's foot to the platform's height at its head. Hall x∈[0,9], y∈[0,4]; the ramp x∈[3,6], y∈[1.4,2.6] rises
// OPEN_RISE; the platform x∈[6,9] is reached by the ramp only (its edge beside the ramp is a step of OPEN_RISE).
constexpr double OPEN_X0 = 3, OPEN_X1 = 6, OPEN_Y0 = 1.4, OPEN_Y1 = 2.6, OPEN_RISE = 0.5;

const host::NavGraph& openRamp() {
    static const host::NavGraph* g = [] {
        testsupport::SyntheticModel m(VOXEL);
        m.solid(-0.1, -0.1, 9.1, 0, 0, 2.5);
        m.solid(-0.1, 4, 9.1, 4.1, 0, 2.5);
        m.solid(-0.1, -0.1, 0, 4.1, 0, 2.5);
        m.solid(9, -0.1, 9.1, 4.1, 0, 2.5);
        m.floor(0, 0, OPEN_X0, 4, 0, 0);
        m.floor(OPEN_X0, 0, OPEN_X1, OPEN_Y0, 0, 0);
        m.floor(OPEN_X0, OPEN_Y1, OPEN_X1, 4, 0, 0);
        m.rampX(OPEN_X0, OPEN_Y0, OPEN_X1, OPEN_Y1, 0, OPEN_RISE, 1);
        m.riserAcrossY(0, OPEN_Y0, OPEN_X1, 0, OPEN_RISE, false);
        m.riserAcrossY(OPEN_Y1, 4, OPEN_X1, 0, OPEN_RISE, false);
        m.floor(OPEN_X1, 0, 9, 4, OPEN_RISE, 2);
        host::Context ctx;
        auto r = host::buildNavGraph(ctx, {}, m.build());
        if (!r) ADD_FAILURE() << r.error().message;
        return new host::NavGraph(r ? std::move(*r) : host::NavGraph{});
    }();
    return *g;
}

bool onRamp(const glm::dvec3& p) {
    return p.x > OPEN_X0 && p.x < OPEN_X1 && p.y > OPEN_Y0 && p.y < OPEN_Y1;
}

} // namespace

// The open side of a ramp is no step: where its drop is 5 cm or more (the walker's smallest riser) no edge climbs it,
// so routes go round to the foot, even where the drop is lower than the step height (the first 2.4 m here: 0.2 m at
// x = 4.2). Without the ramp-side rule the floor beside the ramp links to the ramp along those 2.4 m.
TEST(NavGraphSlopes, NoEdgeStepsOntoARampOverItsOpenSide) {
    const auto& g = openRamp();
    ASSERT_FALSE(g.nodes.empty());
    const double slope = OPEN_RISE / (OPEN_X1 - OPEN_X0);
    int sideEdges = 0;
    for (const auto& e : g.edges) {
        const glm::dvec3 a(g.nodes[e.a].position), b(g.nodes[e.b].position);
        if (onRamp(a) == onRamp(b)) continue;
        const glm::dvec3& r = onRamp(a) ? a : b;
        const glm::dvec3& o = onRamp(a) ? b : a;
        if (o.y >= OPEN_Y0 && o.y <= OPEN_Y1) continue; // through the foot or the head
        // Where the edge leaves the ramp through its side.
        const double side = o.y < OPEN_Y0 ? OPEN_Y0 : OPEN_Y1;
        const double x = r.x + (side - r.y) / (o.y - r.y) * (o.x - r.x);
        // A crossing within half a voxel of where the side reaches 5 cm is a step of under 5 cm.
        const double drop = (x - OPEN_X0) * slope;
        if (drop >= 0.05 + 0.5 * VOXEL * slope) {
            ++sideEdges;
            ADD_FAILURE() << "edge from (" << o.x << ", " << o.y << ", " << o.z << ") onto the ramp at (" << r.x << ", "
                          << r.y << ", " << r.z << ") over its side at x = " << x << " (a drop of " << drop << " m)";
        }
    }
    EXPECT_EQ(sideEdges, 0);
}

// The ramp still joins the hall and the platform, and the floor beside the ramp is still part of the hall.
TEST(NavGraphSlopes, AnOpenSidedRampStillJoinsTheHallToThePlatform) {
    const auto& g = openRamp();
    host::NodeLocator loc(g);
    const int32_t hall = loc.nearest({1.5f, 2.f, 0.f}), top = loc.nearest({7.5f, 2.f, float(OPEN_RISE)});
    const int32_t south = loc.nearest({5.f, 0.7f, 0.f}), north = loc.nearest({5.f, 3.3f, 0.f});
    ASSERT_GE(hall, 0);
    ASSERT_GE(top, 0);
    ASSERT_GE(south, 0);
    ASSERT_GE(north, 0);
    const auto comp = [&](int32_t i) { return g.nodes[size_t(i)].component; };
    EXPECT_EQ(comp(hall), comp(top));
    EXPECT_EQ(comp(hall), comp(south));
    EXPECT_EQ(comp(hall), comp(north));
}
