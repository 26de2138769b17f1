// The audit's clearance maps on small synthetic models (no scan, no graph): how a corridor's width is read where the
// scan's rings on the floor run up to a face.
#include "audit/measure.h"

#include <gtest/gtest.h>

#include <iostream>

namespace {

using host::audit_detail::ClearanceLevel;
using host::audit_detail::ClearanceMap;
using host::audit_detail::PlanGrid;

constexpr double CELL = 0.03;  // the plan grid's cell and the voxels' pitch (m)
constexpr double RING = 0.17;  // the gap between two of a station's rings on the floor (m), under the closing's 0.2 m
constexpr double FACE_A = 0.0; // the corridor's south wall face (y, m): seen along its whole length
constexpr double FACE_B = 1.5; // its north wall face: seen only where the rings run up it (vertical lines)
constexpr double LENGTH = 3.0; // along x (m)

/// A corridor 1.5 m wide, 3 m long, its floor seen as lines along y 0.17 m apart (a station's rings far off to the
/// south), each ending at the foot of the north wall and going on up it; the south wall seen everywhere.
host::EnvironmentModel ringedCorridor() {
    host::EnvironmentModel m;
    m.voxelSize = CELL;
    auto add = [&](double x, double y, double z, bool walk) {
        m.points.emplace_back(float(x), float(y), float(z));
        m.normals.emplace_back(0.f, 0.f, walk ? 1.f : 0.f);
        m.isWalk.push_back(walk ? 1 : 0);
        m.surfaceId.push_back(walk ? 0 : -1);
    };
    for (double x = 0.5 * CELL; x < LENGTH; x += CELL)
        for (double z = 0.5 * CELL; z < 2.0; z += CELL) add(x, FACE_A, z, false);
    for (double x = 0.1; x < LENGTH; x += RING) {
        for (double y = FACE_A + 1.5 * CELL; y < FACE_B - CELL; y += CELL) add(x, y, 0.0, true);
        for (double z = 0.5 * CELL; z < 2.0; z += CELL) add(x, FACE_B, z, false);
    }
    // Two points far above the floor (a ceiling's) widen the plan grid beyond both walls, where nothing is seen.
    add(0.0, FACE_A - 1.0, 3.0, false);
    add(LENGTH, FACE_B + 1.0, 3.0, false);
    host::WalkSurface s;
    s.id = 0;
    s.area = LENGTH * (FACE_B - FACE_A);
    s.pointCount = uint32_t(m.points.size());
    m.surfaces.push_back(s);
    return m;
}

/// A run between two of the rings toward the wall they run up to ends at that wall, not the closing's radius (0.1 m)
/// before it: the floor's closing alone left the gaps' last 0.1 m open (no floor beyond their ends), and the corridor
/// read 1.40 m of its 1.5 m, bounded by unseen floor.
TEST(AuditSpace, ARunBetweenRingsEndsAtTheWallTheyRunUpTo) {
    const host::EnvironmentModel model = ringedCorridor();
    const PlanGrid grid(model, CELL);
    const ClearanceMap map(model, grid, ClearanceLevel{0.0, {0}});
    for (double x = 0.1 + 0.5 * RING; x < LENGTH - 0.5; x += RING) { // midway between two rings
        SCOPED_TRACE("x = " + std::to_string(x));
        const glm::dvec2 p(x, 0.5 * (FACE_A + FACE_B));
        bool atFace = false;
        const double north = map.clearRun(p, {0, 1}, 2.0, &atFace);
        // No point of the north wall lies within a cell of this ray: the run ends at the wall's first cell, which
        // is not floor (up to a cell past the face; the face itself may stand anywhere in it).
        EXPECT_GE(north, FACE_B - p.y - CELL);
        EXPECT_LE(north, FACE_B - p.y + CELL);
        const double south = map.clearRun(p, {0, -1}, 2.0, &atFace);
        EXPECT_TRUE(atFace);
        EXPECT_NEAR(south, p.y - FACE_A, CELL);
    }
    host::AuditConfig cfg;
    const auto corridors = host::audit_detail::findCorridors(cfg, {map}, 0.915);
    ASSERT_EQ(corridors.size(), size_t(1));
    std::cout << "  corridor width " << corridors[0].width << " m (between seen faces " << corridors[0].faceWidth
              << " m), truth " << FACE_B - FACE_A << " m\n";
    // A lower bound where no face was seen at a run's end: never wider than what is there, and not 0.1 m short.
    EXPECT_LE(corridors[0].width, FACE_B - FACE_A + CELL);
    EXPECT_GE(corridors[0].width, FACE_B - FACE_A - CELL);
}

} // namespace
