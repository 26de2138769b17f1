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
