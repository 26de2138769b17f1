// The audit and the plan views on a real indoor scan (../shared/data/scans/pcl_room): the audit runs and finds no
// stair and no ramp, and the plan shows the floor, not the ceiling.
#include "audit/audit.h"
#include "io/scan_reader.h"
#include "model/model_build.h"
#include "navgraph/navgraph.h"
#include "report/canvas.h"
#include "report/views.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>

namespace {

/// Share of the largest walk surface's points whose pixel in a plan rendered with `cfg` shows a walk colour (a
/// walk-surface colour is never grey; the ceiling and walls are grey).
double floorShare(const host::EnvironmentModel& m, const host::TopViewConfig& cfg, const host::Image& img) {
    // The picture's mapping, as renderTopView sets it up: the model's plan box, 24 px margin.
    glm::dvec2 lo(1e30), hi(-1e30);
    for (const auto& p : m.points) lo = glm::min(lo, glm::dvec2(p.x, p.y)), hi = glm::max(hi, glm::dvec2(p.x, p.y));
    host::Canvas cv(img.width, img.height);
    cv.setView(lo, hi, 24);
    (void)cfg;
    size_t n = 0, floor = 0;
    const int32_t main = m.surfaces.front().id;
    for (size_t i = 0; i < m.size(); ++i) {
        if (m.surfaceId[i] != main) continue;
        const glm::dvec2 px = cv.toPixel({m.points[i].x, m.points[i].y});
        if (!img.contains(int(px.x), int(px.y))) continue;
        const host::Rgba c = img.at(int(px.x), int(px.y));
        ++n;
        floor += !(c.r == c.g && c.g == c.b);
    }
    return n ? double(floor) / double(n) : 0.0;
}

TEST(AuditData, PclRoomPlanShowsTheFloorAndTheAuditFindsNoStairOrRamp) {
    const auto path = testsupport::dataFile("scans/pcl_room/room_scan1.pcd");
    WS_REQUIRE_DATA(path);
    host::Context ctx;
    auto cloud = host::readScans(ctx, {}, {{path, {}, {}}});
    ASSERT_TRUE(cloud.ok()) << cloud.error().message;
    host::ModelConfig mcfg;
    mcfg.device = host::Device::Cpu;
    auto built = host::buildEnvironmentModel(ctx, mcfg, *cloud);
    ASSERT_TRUE(built.ok()) << built.error().message;
    const auto& m = built->model;
    auto g = host::buildNavGraph(ctx, {}, m);
    ASSERT_TRUE(g.ok()) << g.error().message;

    // 1. The report's top view: with each storey cut at its ceiling the floor is seen; drawn whole, the ceiling
    //    covers it (this is what the test would see without the cut).
    host::TopViewConfig cut, whole;
    cut.drawCylinders = whole.drawCylinders = false;
    cut.drawEdges = whole.drawEdges = false;
    whole.ceilingHeadroom = 0;
    const double seen = floorShare(m, cut, host::renderTopView(cut, m, nullptr, nullptr, nullptr));
    const double covered = floorShare(m, whole, host::renderTopView(whole, m, nullptr, nullptr, nullptr));
    std::cout << "pcl_room: floor visible in " << 100 * seen << " % of its pixels (" << 100 * covered
              << " % without the ceiling cut)\n";
    // Not all of it: chairs and a desk stand on the floor, and the walls' splats overlap its edge.
    EXPECT_GE(seen, 0.75);
    EXPECT_LT(covered, 0.5);

    // 2. The audit: runs, no stair and no ramp; its plan shows the floor as well.
    auto standard = host::loadStandard("ada2010");
    ASSERT_TRUE(standard);
    auto a = host::runAudit(ctx, {}, m, *g, *standard, host::builtinProfiles(), std::nullopt);
    ASSERT_TRUE(a) << a.error().message;
    for (const auto& f : a->findings) {
        std::cout << "  " << host::findingKindName(f.kind) << " " << f.element << " " << f.measured << " at "
                  << f.location.x << "," << f.location.y << "," << f.location.z << "\n";
        EXPECT_NE(f.kind, host::FindingKind::StairRiser) << f.element;
        EXPECT_NE(f.kind, host::FindingKind::StairTread) << f.element;
        EXPECT_NE(f.kind, host::FindingKind::RampSlope) << f.element;
    }
    const host::Image plan = host::renderAuditPlan(*a, m, &*g, 1400);
    EXPECT_GE(floorShare(m, cut, plan), 0.7); // the findings' marks cover a little more
}

} // namespace
