#pragma once
// Internal to host/audit: the plan grid of the model's points and the measuring steps (one per element family).
// Everything here is in the model's local metres; runAudit adds the origin.

#include "audit/audit.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

namespace host::audit_detail {

/// The model's points by plan column: cell (ix, iy) holds the indices of the points above it, sorted by height.
struct PlanGrid {
    double cell = 0;
    glm::dvec2 lo{0};
    int nx = 0, ny = 0;
    std::vector<uint32_t> start; ///< per cell (row-major, ix fastest), into items; size nx*ny+1
    std::vector<uint32_t> items;

    PlanGrid(const EnvironmentModel& model, double cellSize);
    bool inside(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < nx && iy < ny; }
    size_t index(int ix, int iy) const { return size_t(iy) * size_t(nx) + size_t(ix); }
    glm::ivec2 cellOf(glm::dvec2 p) const {
        return {int(std::floor((p.x - lo.x) / cell)), int(std::floor((p.y - lo.y) / cell))};
    }
    glm::dvec2 centre(int ix, int iy) const { return lo + glm::dvec2(ix + 0.5, iy + 0.5) * cell; }
    /// Calls f(pointIndex) for every point in cells within `radius` (m) of p, in plan.
    template <class F> void forNear(glm::dvec2 p, double radius, F&& f) const {
        const glm::ivec2 a = cellOf(p - glm::dvec2(radius)), b = cellOf(p + glm::dvec2(radius));
        for (int iy = std::max(0, a.y); iy <= std::min(ny - 1, b.y); ++iy)
            for (int ix = std::max(0, a.x); ix <= std::min(nx - 1, b.x); ++ix) {
                const size_t k = index(ix, iy);
                for (uint32_t i = start[k]; i < start[k + 1]; ++i) f(items[i]);
            }
    }
    /// Groups of the cells `in(k)` accepts, each cell joined to those within `link` cells of it (in x and y) for
    /// which `joins(k, q)` holds; `take(member)` receives each group's cell indices.
    template <class In, class Joins, class Take> void cellGroups(int link, In&& in, Joins&& joins, Take&& take) const {
        const size_t n = size_t(nx) * size_t(ny);
        std::vector<uint8_t> seen(n, 0);
        std::vector<size_t> stack, member;
        for (size_t s = 0; s < n; ++s) {
            if (seen[s] || !in(s)) continue;
            stack.assign(1, s), member.clear();
            seen[s] = 1;
            while (!stack.empty()) {
                const size_t k = stack.back();
                stack.pop_back();
                member.push_back(k);
                const int x0 = int(k % size_t(nx)), y0 = int(k / size_t(nx));
                for (int dy = -link; dy <= link; ++dy)
                    for (int dx = -link; dx <= link; ++dx) {
                        if (!inside(x0 + dx, y0 + dy)) continue;
                        const size_t q = index(x0 + dx, y0 + dy);
                        if (seen[q] || !in(q) || !joins(k, q)) continue;
                        seen[q] = 1;
                        stack.push_back(q);
                    }
            }
            take(member);
        }
    }
};

/// One sigma of a position read from voxel centroids: the quantisation of a centroid inside its voxel and the
/// scanner's range noise. A length between two such positions is sqrt(2) times this.
double positionSigma(double voxel, double noise);

/// A finding against `key` of the standard, or nothing when the standard does not set it. `isMinimum`: the limit
/// is a minimum. Passes when the measured value is on the right side of the limit.
std::optional<Finding> judge(const Standard& s, FindingKind kind, const std::string& key, bool isMinimum,
                             double measured, double uncertainty, glm::dvec3 localPosition, std::string element,
                             std::string unit = "m");

/// A door opening found from the model: its centre on the floor, the axis across the opening (unit, plan), the
/// clear width between the jambs and the depth of the lintel (the wall's thickness).
struct Opening {
    glm::dvec3 centre{0};
    glm::dvec2 axis{1, 0};
    double width = 0;
    double depth = 0;
    double floorZ = 0;
    double headroom = 0; ///< clear height under the lintel (m): its underside above the floor
};

/// Walkable floor under a lintel with walls at both ends: doors, passages, openings (docs/design/audit.md).
std::vector<Opening> findOpenings(const AuditConfig& cfg, const EnvironmentModel& model, const PlanGrid& grid);

/// A change in level on a level floor: a strip of floor raised above the floor on both sides of it (a threshold, a
/// cable or its cover, a rail). Its height is the strip's median rise over the mean of the floor either side.
struct LevelChange {
    glm::dvec3 centre{0};   ///< local, on the floor beside it
    double height = 0;      ///< the median of its cells' rises (m)
    double riseSpread = 0;  ///< the spread of its cells' rises (1.4826 x their median absolute deviation, m)
    int cells = 0;          ///< how many raised cells the strip holds
    double length = 0;      ///< along the strip (m)
    glm::dvec2 along{1, 0}; ///< the strip's direction in plan (its longer side), unit
};

/// The bevel of a change in level's edges: from the model's points across the strip (all of them: a bevel steeper
/// than the walk slope has no walk points), per side the positions where the edge passes 25 % and 75 % of its height
/// (the across position that best splits the points above that height from those below it); the run is their
/// distance over 0.5 and the slope the height over the run. The steeper side is reported. `ok` false when a side has
/// fewer than 20 points.
struct Bevel {
    bool ok = false;
    double slope = 0; ///< rise over run of the steeper side
    double run = 0;   ///< its run (m)
};
Bevel measureBevel(const EnvironmentModel& model, const PlanGrid& grid, const LevelChange& change);
/// Strips at least `minHeight` (m) and at most 0.2 m high, 0.2 m long or more.
std::vector<LevelChange> findLevelChanges(const EnvironmentModel& model, const PlanGrid& grid, double minHeight);

/// A ramp run: a plane fitted to a region of tilted walk points.
struct Ramp {
    glm::dvec3 centre{0};  ///< local, on the plane
    glm::dvec2 axis{1, 0}; ///< running direction, uphill, unit
    double slope = 0;      ///< running slope, rise/run
    double crossSlope = 0; ///< slope across the running direction, rise/run, >= 0
    double rise = 0, length = 0, width = 0;
    glm::dvec3 bottom{0}, top{0};             ///< centres of the low and high ends, local
    double landingBottom = 0, landingTop = 0; ///< level floor beyond each end along the axis (m, capped at 3)
    size_t points = 0;
};
std::vector<Ramp> findRamps(const AuditConfig& cfg, const EnvironmentModel& model, const PlanGrid& grid);

/// A flight of stairs: the heights of its treads (bottom floor first, top floor last) and the positions of its
/// risers along the flight. Positions along the flight are read at right angles to the risers' faces (along the
/// climbing axis where no faces are seen), from a point of the flight's own.
struct Stair {
    glm::dvec2 axis{1, 0};           ///< climbing direction in plan, unit
    std::vector<double> levels;      ///< walk heights from the bottom floor to the top, ascending (m)
    std::vector<glm::dvec3> levelAt; ///< a point on each level (local)
    std::vector<double> levelDepth;  ///< each level's extent along the flight (m); landings and floors are long
    std::vector<double> riserPos;    ///< riser i (between level i and i+1): its position along the flight, or NaN
    /// Where level i begins along the flight, beyond the middle of the level below (its nosing); NaN for the bottom.
    std::vector<double> levelFront;
    /// Riser i's largest vertical gap without points in its plane (within a voxel of it, over the flight's inner
    /// half across), from level i to level i+1 (m; NaN where the riser's place is not known), and how many points
    /// lie behind it below the upper tread (seen through an open riser; a closed one hides them).
    std::vector<double> riserGap;
    std::vector<int> riserSeeThrough;
};
std::vector<Stair> findStairs(const AuditConfig& cfg, const EnvironmentModel& model, const NavGraph& graph,
                              const PlanGrid& grid);

/// The walk surfaces that make one floor level (a storey's floor with what lies within a step or a platform's height
/// of it), and its height.
struct ClearanceLevel {
    double z = 0;
    std::vector<int32_t> surfaces;
};
/// The floor levels: a surface of 4 m² or more with graph nodes on it seeds a level unless one lies within 0.6 m of
/// its height; smaller surfaces join a level within 0.3 m or none.
std::vector<ClearanceLevel> floorLevels(const EnvironmentModel& model, const NavGraph& graph);

/// One floor level's clearance on the plan grid: its floor cells (closed over gaps of a few centimetres), per cell
/// the floor height, the obstacle points (any point more than a step, 0.2 m, and less than the body's height, 1.8 m,
/// above the cell's floor), the blocked cells (an obstacle, or no floor of this level) and each free cell's distance
/// to the nearest blocked cell's centre and which cell that is.
struct ClearanceMap {
    double cell = 0;
    glm::dvec2 lo{0};
    int nx = 0, ny = 0;
    double z = 0; ///< the level's height
    std::vector<float> floorZ;
    std::vector<uint8_t> floor, blocked;
    std::vector<uint32_t> obstacleStart; ///< per cell into obstaclePoints; size nx*ny+1
    std::vector<glm::vec2> obstaclePoints;
    std::vector<float> dist;     ///< m
    std::vector<float> faceDist; ///< m, to the nearest obstacle cell alone (ignoring cells not known to be floor)
    /// Unseen cells between one station's rings on the floor (seen floor on both sides along the ray from the
    /// station, nothing standing between), and the clearance with them counted as floor (m): for passing through.
    std::vector<uint8_t> ringFloor;
    std::vector<float> passDist;
    /// The floor where a run ends (clearRun): the floor, and the gaps between scan rings that reach a seen face (the
    /// seen floor closed together with the obstacles' cells, less the obstacles closed over their own gaps).
    std::vector<uint8_t> runFloor;
    std::vector<int32_t> site; ///< the nearest blocked cell, or -1

    ClearanceMap(const EnvironmentModel& model, const PlanGrid& grid, const ClearanceLevel& level);
    glm::ivec2 cellOf(glm::dvec2 p) const {
        return {int(std::floor((p.x - lo.x) / cell)), int(std::floor((p.y - lo.y) / cell))};
    }
    glm::dvec2 centre(int ix, int iy) const { return lo + glm::dvec2(ix + 0.5, iy + 0.5) * cell; }
    glm::dvec2 siteCentre(size_t c) const {
        return centre(int(size_t(site[c]) % size_t(nx)), int(size_t(site[c]) / size_t(nx)));
    }
    /// How far one goes from p along the unit direction `dir` before the face of an obstacle (its points within a
    /// cell of the ray) or a cell that is not known floor; at most maxRun (m). `atFace`: the run ended at a face.
    double clearRun(glm::dvec2 p, glm::dvec2 dir, double maxRun, bool* atFace = nullptr) const;
    /// The radius of the largest clear circle centred at p, at most maxRadius (m). `atFace`: an obstacle's face
    /// bounds it (not a cell that is not known floor).
    double clearRadius(glm::dvec2 p, double maxRadius, bool* atFace = nullptr) const;
};
/// One map per floor level: the walk surfaces with graph nodes on them, grouped by height (docs/design/audit.md).
std::vector<ClearanceMap> clearanceMaps(const EnvironmentModel& model, const NavGraph& graph, const PlanGrid& grid);

/// A corridor or passage: a stretch of the free floor's medial axis, corridorMinLength or longer, whose clear width
/// lies in [corridorMinWidth, corridorMaxWidth].
struct Corridor {
    int level = 0;
    glm::dvec2 axis{1, 0};        ///< along the corridor, unit
    double length = 0;            ///< along its axis (m)
    double width = 0;             ///< the narrowest clear width, from the obstacle points (m)
    glm::dvec3 narrowest{0};      ///< where, local, on the floor
    double narrowAlong = 0;       ///< its position along the axis (m)
    double narrowLength = 0;      ///< the stretch around the narrowest that is narrower than narrowBelow (m), or 0
    std::vector<glm::dvec3> ends; ///< both ends of the medial stretch, local
    /// The narrowest chord between two seen faces (m); above `width` where unseen space (a face no station saw)
    /// bounds a shorter chord: `width` is then a lower bound and the truth lies in [width, faceWidth].
    double faceWidth = 0;
};
/// `narrowBelow`: the width below which a stretch counts as narrow (the standard's corridor minimum).
std::vector<Corridor> findCorridors(const AuditConfig& cfg, const std::vector<ClearanceMap>& maps, double narrowBelow);

/// The largest clear circle whose centre lies within searchRadius of `place` on the map's free floor.
struct TurningSpace {
    glm::dvec3 place{0};     ///< where a wheelchair must turn, local
    glm::dvec3 centre{0};    ///< the best circle's centre, local, on the floor
    double diameter = 0;     ///< m, at most maxDiameter
    bool found = false;      ///< some free floor lies within the search disc
    bool unseenEdge = false; ///< floor not seen (not an obstacle) bounds the circle: the diameter is a lower bound
};
TurningSpace largestCircle(const ClearanceMap& map, glm::dvec2 place, double searchRadius, double maxDiameter);

/// A place with low headroom: walkable floor (the floor levels' surfaces, the stairs' treads and landings) whose
/// clear height, from the walk point to the lowest point above it in the same plan cell, is at least 1 m (lower is
/// an obstacle, not headroom: a table, a wall) and below `reportBelow`. Cells within 2 cells and 0.1 m in height of
/// each other form one place; door openings are left out (their lintel is judged with the door).
struct HeadroomPlace {
    glm::dvec3 at{0};    ///< the cell of the reported headroom, on the floor (local)
    double headroom = 0; ///< the 5th percentile of the cells' clear heights (m)
    double lowest = 0;   ///< the lowest cell's (m)
    double area = 0;     ///< plan area of its cells (m²)
    double extent = 0;   ///< its longer plan side (m)
};
std::vector<HeadroomPlace> findHeadroom(const EnvironmentModel& model, const NavGraph& graph, const PlanGrid& grid,
                                        const std::vector<Opening>& openings, double reportBelow);

} // namespace host::audit_detail
