// The whole chain on the navigation tests' analytic building (label `data`: the reference gait is a real clip): the
// route from room A through its door (a 20 mm threshold) into the corridor and along it, then the DHM's walk over the
// model's walk points. Corners must turn without the legs crossing; feet must not slide, sink or float; the threshold
// must be stepped over.
#include "building_scene.h"
#include "test_data.h"

#include "navgraph/navgraph.h"
#include "route/route.h"
#include "walk/validate.h"
#include "walk/walk.h"

#include <gtest/gtest.h>

using namespace host;

TEST(WalkBuilding, RoomToCorridorThroughTheThresholdDoor) {
    const auto clip = testsupport::dataFile("mocap/bandai/dataset-2_walk_normal_001.bvh");
    WS_REQUIRE_DATA(clip);
    Context ctx;
    auto ref = gaitFromClipFile(ctx, clip);
    ASSERT_TRUE(ref) << ref.error().message;

    testsupport::BuildingScene scene(0.05);
    const EnvironmentModel model = scene.geometry.build();
    auto graph = buildNavGraph(ctx, {}, model);
    ASSERT_TRUE(graph) << graph.error().message;
    RouteQuery q;
    q.start = {2.0, 4.5, 0.0}; // room A
    q.goal = {7.5, 1.0, 0.0};  // the corridor, east of the door
    auto route = planRoute(ctx, {}, model, *graph, q);
    ASSERT_TRUE(route) << route.error().message;
    ASSERT_TRUE(route->reachable) << route->reason;

    auto w = synthesiseWalk(ctx, WalkConfig{}, model, route->trajectory, *ref, ref->motion.body);
    ASSERT_TRUE(w) << w.error().message;
    const auto& m = w->metrics;
    EXPECT_TRUE(w->reachedGoal);
    EXPECT_GE(m.steps, 8);
    // Feet (tolerances as on flat ground: a 1 mm contact band, the scan's 5 cm voxels under the sole).
    EXPECT_LE(m.footSlipMm, 1.0);
    EXPECT_LE(m.penetrationMm, 5.0);
    EXPECT_LE(m.floatMm, 5.0);
    EXPECT_GE(m.minSwingClearanceMm, 9.5);
    // Corners: no leg crossing, the heading never turning faster than the per-step limit.
    EXPECT_GT(m.minFootSeparation, 0.0);
    EXPECT_LE(m.maxYawRateDegPerFrame, WalkConfig{}.maxTurnPerStep * 180 / 3.14159265358979 / 100 + 1e-6);
    // The door's threshold (20 mm, y ∈ [1.95, 2.15] under x ∈ [1.5, 2.4]) is crossed: the pelvis passes it, and
    // the sole neither sinks into it nor floats above the walk points (above).
    const auto& door = scene.doors[0];
    bool crossed = false;
    for (size_t f = 1; f < w->motion.frames.size(); ++f) {
        const auto& a = w->motion.frames[f - 1];
        const auto& b = w->motion.frames[f];
        if (a[1] > 2.05 && b[1] <= 2.05 && b[0] > door.x0 && b[0] < door.x1) crossed = true;
    }
    EXPECT_TRUE(crossed);
}
