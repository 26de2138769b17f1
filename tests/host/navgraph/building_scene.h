#pragma once
// A two-storey building from analytic geometry, with its truth, for the navigation-graph tests.
//
// Ground floor (z = 0): a corridor x∈[0,12] y∈[0,2]; room A x∈[0,4] and room B x∈[4.1,8.8], y∈[2.1,6], each with a
// 0.9 m door into the corridor and a door threshold (A 20 mm, B 15 mm); a 0.6 m gap in the wall between A and B (the
// narrow passage). A stair of 16 risers of 0.1875 m and 0.3 m treads, 1.2 m wide (x∈[8.9,10.1]), climbs north from the
// corridor at y = 2 to the upper floor (z = 3) at y = 6.5. The upper floor covers the whole plan x∈[0,12] y∈[0,9] but
// the stair well, so it lies over the corridor and the rooms (overlapping floors); a balustrade closes the well.

#include "synthetic_model.h"

namespace testsupport {

struct Door {
    double x0, x1;    ///< opening along x, in the corridor's north wall (y ∈ [2, 2.1])
    double threshold; ///< m
    glm::dvec2 centre() const { return {0.5 * (x0 + x1), 2.05}; }
};

struct BuildingScene {
    SyntheticModel geometry;
    std::vector<Door> doors;
    glm::dvec2 narrowCentre{4.05, 4.3};
    double narrowWidth = 0.6;
    glm::dvec3 roomA{2.0, 4.0, 0.0}, roomB{6.4, 4.0, 0.0}, corridor{4.0, 1.0, 0.0}, upper{4.0, 8.0, 3.0};
    double riser = 0.1875, storey = 3.0;

    explicit BuildingScene(double voxel) : geometry(voxel) {
        SyntheticModel& g = geometry;
        const double H = 2.9, TOP = 5.9; // ground-floor walls reach the ceiling; outer walls both storeys
        // Ground floor and thresholds.
        g.floor(0, 0, 12, 2, 0, 0);
        g.floor(0, 2, 8.8, 6, 0, 0);
        doors = {{1.5, 2.4, 0.020}, {6.0, 6.9, 0.015}};
        for (const auto& d : doors) g.bump(d.x0, 1.95, d.x1, 2.15, 0.0, d.threshold);
        // Outer walls.
        g.solid(-0.1, -0.1, 12.1, 0, 0, TOP);
        g.solid(-0.1, -0.1, 0, 9.1, 0, TOP);
        g.solid(12, -0.1, 12.1, 9.1, 0, TOP);
        g.solid(-0.1, 9, 12.1, 9.1, 0, TOP);
        // Corridor north wall with two doors and the stair opening x∈[8.9,10.1]; lintels above the doors.
        g.solid(0, 2, 1.5, 2.1, 0, H);
        g.solid(2.4, 2, 6.0, 2.1, 0, H);
        g.solid(6.9, 2, 8.8, 2.1, 0, H);
        g.solid(10.2, 2, 12, 2.1, 0, H);
        for (const auto& d : doors) g.solid(d.x0, 2, d.x1, 2.1, 2.1, H);
        // Rooms: north wall, and the wall between A and B with its 0.6 m gap y∈[4.0,4.6].
        g.solid(0, 6, 8.8, 6.1, 0, H);
        g.solid(4, 2.1, 4.1, 4.0, 0, H);
        g.solid(4, 4.6, 4.1, 6, 0, H);
        g.solid(4, 4.0, 4.1, 4.6, 2.1, H);
        // Ceiling of the ground floor (underside of the upper floor).
        g.ceiling(0, 0, 12, 2, 2.95);
        g.ceiling(0, 2, 8.8, 6, 2.95);
        // Stair: side walls through both storeys, treads and risers.
        g.solid(8.8, 2, 8.9, 6.5, 0, TOP);
        g.solid(10.1, 2, 10.2, 6.5, 0, TOP);
        for (int k = 1; k <= 15; ++k) g.floor(8.9, 2 + (k - 1) * 0.3, 10.1, 2 + k * 0.3, k * riser, 10 + k);
        for (int k = 1; k <= 16; ++k) g.riserAcrossX(8.9, 10.1, 2 + (k - 1) * 0.3, (k - 1) * riser, k * riser, false);
        // Upper floor around the stair well, and the balustrade closing the well's south end.
        g.floor(0, 0, 8.9, 9, storey, 1);
        g.floor(10.1, 0, 12, 9, storey, 1);
        g.floor(8.9, 0, 10.1, 2, storey, 1);
        g.floor(8.9, 6.5, 10.1, 9, storey, 1);
        g.solid(8.9, 1.9, 10.1, 2.0, storey, storey + 1.0);
    }

    /// True distance from a point standing at height z to the nearest solid in the way of a body of the given heights.
    double trueClearance(glm::dvec3 p, double step, double body) const {
        double best = 1e9;
        for (const auto& s : geometry.solids())
            if (s.z1 > p.z + step && s.z0 < p.z + body) best = std::min(best, s.distanceXY(p.x, p.y));
        return best;
    }
};

} // namespace testsupport
