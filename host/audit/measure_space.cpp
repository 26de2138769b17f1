// Corridors and turning spaces: the clearance of each floor level's free floor,
// measured from the model's obstacle points in the body's height band
// (docs/design/audit.md).
#include "audit/measure.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numeric>

namespace host::audit_detail {

namespace {

constexpr double STEP_HEIGHT = 0.2; // an obstacle rises more than a step above the floor ...
constexpr double BODY_HEIGHT = 1.8; // ... and lies below the head (the graph's and the truth's band)
// The widest gap between a station's rings on the floor that is taken for floor
// (m): twice office-small's, 0.4-0.6 m at 4 m from its stations; beyond a few
// metres the rings of a sparse scan lie further apart than any floor a
// shadow-free ray should be trusted to bridge.
constexpr double RING_GAP_MAX = 1.0;

/// Exact Euclidean distance transform with the nearest site (Felzenszwalb &
/// Huttenlocher's lower envelope of parabolas, one pass per axis). `site[c]` is
/// the index of the nearest cell with `isSite`, or -1 when none. Each row of the
/// first pass and each column of the second is independent of the others: they
/// run in parallel, with the same arithmetic per row and column.
void distanceTransform(int nx, int ny, const std::vector<uint8_t>& isSite, std::vector<float>& d2,
                       std::vector<int32_t>& site) {
    const float INF = 1e20f;
    const size_t n = size_t(nx) * size_t(ny);
    std::vector<float> f1(n, INF);
    std::vector<int32_t> sx(n, -1);
    // 1. Rows: the nearest site in the row, by two sweeps.
    tbb::parallel_for(tbb::blocked_range<int>(0, ny, 32), [&](const tbb::blocked_range<int>& rows) {
        for (int iy = rows.begin(); iy < rows.end(); ++iy) {
            int last = -1;
            for (int ix = 0; ix < nx; ++ix) {
                const size_t c = size_t(iy) * size_t(nx) + size_t(ix);
                if (isSite[c]) last = ix;
                if (last >= 0) sx[c] = last, f1[c] = float((ix - last) * (ix - last));
            }
            last = -1;
            for (int ix = nx - 1; ix >= 0; --ix) {
                const size_t c = size_t(iy) * size_t(nx) + size_t(ix);
                if (isSite[c]) last = ix;
                if (last >= 0 && float((last - ix) * (last - ix)) < f1[c])
                    sx[c] = last, f1[c] = float((last - ix) * (last - ix));
            }
        }
    });
    // 2. Columns: the lower envelope of the parabolas f1(y') + (y - y')².
    d2.assign(n, INF);
    site.assign(n, -1);
    tbb::parallel_for(tbb::blocked_range<int>(0, nx, 32), [&](const tbb::blocked_range<int>& cols) {
        std::vector<int> v(static_cast<size_t>(ny));
        std::vector<float> z(size_t(ny) + 1);
        for (int ix = cols.begin(); ix < cols.end(); ++ix) {
            auto f = [&](int iy) { return f1[size_t(iy) * size_t(nx) + size_t(ix)]; };
            int k = -1;
            for (int q = 0; q < ny; ++q) {
                if (f(q) >= INF) continue;
                while (k >= 0) {
                    const int p = v[size_t(k)];
                    const float s = ((f(q) + float(q * q)) - (f(p) + float(p * p))) / float(2 * (q - p));
                    if (s <= z[size_t(k)]) {
                        --k;
                        continue;
                    }
                    break;
                }
                ++k;
                v[size_t(k)] = q;
                if (k == 0) {
                    z[0] = -INF;
                } else {
                    const int p = v[size_t(k - 1)];
                    z[size_t(k)] = ((f(q) + float(q * q)) - (f(p) + float(p * p))) / float(2 * (q - p));
                }
                z[size_t(k) + 1] = INF;
            }
            if (k < 0) continue;
            int j = 0;
            for (int q = 0; q < ny; ++q) {
                while (z[size_t(j) + 1] < float(q)) ++j;
                const int p = v[size_t(j)];
                const size_t c = size_t(q) * size_t(nx) + size_t(ix);
                const size_t src = size_t(p) * size_t(nx) + size_t(ix);
                d2[c] = float((q - p) * (q - p)) + f(p);
                site[c] = int32_t(size_t(p) * size_t(nx) + size_t(sx[src]));
            }
        }
    });
}

} // namespace

/// The walk surfaces that make one floor level: a surface of 4 m² or more with
/// graph nodes on it seeds a level unless one lies within 0.6 m of its height
/// (a platform half a metre up shares the hall's level: its edge is an obstacle
/// to the hall); smaller surfaces join a level within 0.3 m (the first tread)
/// or none (the other treads).
std::vector<ClearanceLevel> floorLevels(const EnvironmentModel& model, const NavGraph& graph) {
    std::vector<uint8_t> hasNode(model.surfaces.size(), 0);
    for (const auto& n : graph.nodes)
        if (n.surfaceId >= 0 && size_t(n.surfaceId) < hasNode.size()) hasNode[size_t(n.surfaceId)] = 1;
    std::vector<size_t> order(model.surfaces.size());
    std::iota(order.begin(), order.end(), size_t(0));
    std::sort(order.begin(), order.end(),
              [&](size_t a, size_t b) { return model.surfaces[a].area > model.surfaces[b].area; });
    std::vector<ClearanceLevel> levels;
    for (size_t k : order) {
        if (!hasNode[k]) continue;
        const WalkSurface& s = model.surfaces[k];
        const double z = s.centroid.z;
        const bool big = s.area >= 4.0;
        ClearanceLevel* join = nullptr;
        for (auto& l : levels)
            if (std::abs(l.z - z) < (big ? 0.6 : 0.3)) join = &l;
        if (join)
            join->surfaces.push_back(int32_t(k));
        else if (big)
            levels.push_back({z, {int32_t(k)}});
    }
    return levels;
}

namespace {

/// The distance (m) from each cell to the nearest cell of `mask`, 1e9 where
/// there is none; `near` the nearest.
std::vector<float> metresTo(int nx, int ny, double cell, const std::vector<uint8_t>& mask, std::vector<int32_t>& near) {
    std::vector<float> d2;
    distanceTransform(nx, ny, mask, d2, near);
    std::vector<float> out(d2.size());
    for (size_t c = 0; c < out.size(); ++c) out[c] = near[c] < 0 ? 1e9f : std::sqrt(d2[c]) * float(cell);
    return out;
}

/// The closing's radius in cells: 0.1 m, at least two cells (the gaps a scan
/// leaves between its rings, a table top's rows of samples).
float closingCells(double cell) {
    return float(std::max(2.0, std::ceil(0.1 / cell)));
}

/// 1. The level's floor: per cell the lowest walk point of its surfaces, or any
/// walk point within 0.1 m of its height
///    (a threshold's top is a surface of its own that no graph node stands on).
///    Returns the cells with one (seen).
std::vector<uint8_t> seenFloor(const EnvironmentModel& model, const PlanGrid& grid, const ClearanceLevel& level,
                               std::vector<float>& floorZ) {
    const size_t n = size_t(grid.nx) * size_t(grid.ny);
    std::vector<uint8_t> inLevel(model.surfaces.size(), 0);
    for (int32_t s : level.surfaces) inLevel[size_t(s)] = 1;
    floorZ.assign(n, std::numeric_limits<float>::quiet_NaN());
    std::vector<uint8_t> seen(n, 0);
    for (size_t c = 0; c < n; ++c)
        for (uint32_t i = grid.start[c]; i < grid.start[c + 1]; ++i) {
            const uint32_t p = grid.items[i];
            const int32_t s = model.surfaceId[p];
            if ((s >= 0 && size_t(s) < inLevel.size() && inLevel[size_t(s)]) ||
                (model.isWalk[p] && std::abs(double(model.points[p].z) - level.z) <= 0.1)) {
                floorZ[c] = model.points[p].z;
                seen[c] = 1;
                break;
            }
        }
    return seen;
}

/// 2. The seen floor closed over the gaps a scan leaves between its rings (0.1
/// m).
std::vector<uint8_t> closedFloor(int nx, int ny, double cell, const std::vector<uint8_t>& seen) {
    const size_t n = size_t(nx) * size_t(ny);
    const float r = closingCells(cell);
    std::vector<float> d2;
    std::vector<int32_t> near;
    distanceTransform(nx, ny, seen, d2, near);
    std::vector<uint8_t> outside(n, 0);
    for (size_t c = 0; c < n; ++c) outside[c] = !(near[c] >= 0 && d2[c] <= r * r);
    distanceTransform(nx, ny, outside, d2, near);
    std::vector<uint8_t> floor(n, 0);
    for (size_t c = 0; c < n; ++c) floor[c] = seen[c] || near[c] < 0 || d2[c] > r * r;
    return floor;
}

/// 2. The disc under each scanner station of the level that the scanner cannot
/// see: the unseen cells around the
///    station's foot, up to 1.2 m away, are floor. Other unseen cells (the
///    shadow behind a column, under a table) are not known to be clear.
void addBlindDiscs(ClearanceMap& m, const EnvironmentModel& model, const PlanGrid& grid, const ClearanceLevel& level) {
    const size_t n = size_t(m.nx) * size_t(m.ny);
    std::vector<uint8_t> done;
    for (const glm::dvec3& w : model.scannerOrigins) {
        const glm::dvec3 s = w - model.origin;
        if (s.z < level.z + 0.3 || s.z > level.z + 2.5) continue;
        const glm::ivec2 k0 = m.cellOf(glm::dvec2(s));
        if (k0.x < 0 || k0.y < 0 || k0.x >= m.nx || k0.y >= m.ny) continue;
        std::vector<size_t> stack{size_t(k0.y) * size_t(m.nx) + size_t(k0.x)};
        done.assign(n, 0);
        while (!stack.empty()) {
            const size_t c = stack.back();
            stack.pop_back();
            const int ix = int(c % size_t(m.nx)), iy = int(c / size_t(m.nx));
            if (done[c] || glm::length(m.centre(ix, iy) - glm::dvec2(s)) > 1.2) continue;
            done[c] = 1;
            // Something seen there between a step below the floor and the head (an
            // obstacle, a drop to a lower floor): not the blind disc. A stray floor
            // point with a tilted normal is.
            bool seenThere = false;
            for (uint32_t i = grid.start[c]; i < grid.start[c + 1] && !seenThere; ++i) {
                const double h = double(model.points[grid.items[i]].z) - level.z;
                seenThere = h < -STEP_HEIGHT || (h > 0.1 && h < BODY_HEIGHT);
            }
            if (!m.floor[c] && seenThere) continue;
            m.floor[c] = 1;
            const int nb[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
            for (const auto& d : nb) {
                const int x = ix + d[0], y = iy + d[1];
                if (x >= 0 && y >= 0 && x < m.nx && y < m.ny) stack.push_back(size_t(y) * size_t(m.nx) + size_t(x));
            }
        }
    }
}

/// 2b. The unseen cells between one station's rings on the floor. The gaps
/// between a station's rings grow with the
///     range (the rings lie a step's angle apart as seen from the scanner's
///     height: at office-small's 2.4° step 0.4-0.6 m apart 4 m from a
///     station 1.5 m up), wider than the closing bridges, and a corridor
///     between two stations is then cut across by unseen floor. An unseen cell
///     lies between rings where, along the plan ray from a station of this
///     level through it, seen floor lies on both sides within RING_GAP_MAX
///     together, its heights within 0.1 m of each other (the level's steps, 6.
///     below), and nothing stands between them: a shadow has its occluder (a
///     point in the body's band, or below a step) between it and the station, a
///     gap between rings has floor on both sides. Such cells count as floor for
///     passing through (`passDist`), not for the widths and circles: a face no
///     station saw (a column's face turned away from every station) would bound
///     them unseen.
std::vector<uint8_t> floorBetweenRings(const ClearanceMap& m, const EnvironmentModel& model, const PlanGrid& grid,
                                       const ClearanceLevel& level, const std::vector<uint8_t>& seen) {
    const size_t n = size_t(m.nx) * size_t(m.ny);
    const int nx = m.nx, ny = m.ny;
    const double cell = m.cell;
    std::vector<uint8_t> stop(n, 0);
    for (size_t c = 0; c < n; ++c)
        for (uint32_t i = grid.start[c]; i < grid.start[c + 1] && !stop[c]; ++i) {
            const double h = double(model.points[grid.items[i]].z) - level.z;
            stop[c] = h < -STEP_HEIGHT || (h > STEP_HEIGHT && h < BODY_HEIGHT);
        }
    // Widened by the closing's radius, as the obstacles are below: a sparse scan
    // samples a table's top in rows, and the floor under it, seen between them at
    // a low angle, is not a gap between rings.
    {
        const float r = closingCells(cell);
        std::vector<float> d2;
        std::vector<int32_t> near;
        distanceTransform(nx, ny, stop, d2, near);
        for (size_t c = 0; c < n; ++c) stop[c] = near[c] >= 0 && d2[c] <= r * r;
    }
    std::vector<glm::dvec2> stations;
    for (const glm::dvec3& w : model.scannerOrigins) {
        const glm::dvec3 st = w - model.origin;
        if (st.z >= level.z + 0.3 && st.z <= level.z + 2.5) stations.emplace_back(st);
    }
    // The first cell along the ray from p in direction u (beyond p's own cell)
    // that is seen floor (its distance and height), or nothing where an obstacle,
    // the grid's edge, the station or `maxRun` comes first.
    auto firstFloor = [&](glm::dvec2 p, glm::dvec2 u, double maxRun, double stationAt,
                          double& run) -> std::optional<float> {
        const glm::ivec2 own = m.cellOf(p);
        for (double t = 0.5 * cell; t <= std::min(maxRun, stationAt); t += 0.5 * cell) {
            const glm::ivec2 k = m.cellOf(p + t * u);
            if (k == own) continue;
            if (k.x < 0 || k.y < 0 || k.x >= nx || k.y >= ny) return std::nullopt;
            const size_t q = size_t(k.y) * size_t(nx) + size_t(k.x);
            if (seen[q]) {
                run = t;
                return m.floorZ[q];
            }
            if (stop[q]) return std::nullopt;
        }
        return std::nullopt;
    };
    std::vector<uint8_t> ringFloor(n, 0);
    for (int iy = 0; iy < ny; ++iy)
        for (int ix = 0; ix < nx; ++ix) {
            const size_t c = size_t(iy) * size_t(nx) + size_t(ix);
            if (m.floor[c] || stop[c]) continue;
            const glm::dvec2 p = m.centre(ix, iy);
            for (const glm::dvec2& st : stations) {
                const double d = glm::length(st - p);
                if (d < cell) continue;
                const glm::dvec2 u = (st - p) / d;
                double before = 0, after = 0;
                const auto zb = firstFloor(p, u, RING_GAP_MAX, d, before);
                if (!zb) continue;
                const auto za = firstFloor(p, -u, RING_GAP_MAX - before, 1e9, after);
                if (za && std::abs(double(*za) - double(*zb)) <= 0.1) {
                    ringFloor[c] = 1;
                    break;
                }
            }
        }
    return ringFloor;
}

/// 3. A floor height for every cell: that of the nearest seen floor cell
/// (breadth first), else the level's.
void spreadFloorHeights(int nx, int ny, const std::vector<uint8_t>& seen, double levelZ, std::vector<float>& floorZ) {
    const size_t n = size_t(nx) * size_t(ny);
    std::deque<size_t> q;
    for (size_t c = 0; c < n; ++c)
        if (seen[c]) q.push_back(c);
    while (!q.empty()) {
        const size_t c = q.front();
        q.pop_front();
        const int ix = int(c % size_t(nx)), iy = int(c / size_t(nx));
        const int nb[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
        for (const auto& d : nb) {
            const int x = ix + d[0], y = iy + d[1];
            if (x < 0 || y < 0 || x >= nx || y >= ny) continue;
            const size_t m = size_t(y) * size_t(nx) + size_t(x);
            if (!std::isnan(floorZ[m])) continue;
            floorZ[m] = floorZ[c];
            q.push_back(m);
        }
    }
    for (auto& f : floorZ)
        if (std::isnan(f)) f = float(levelZ);
}

/// 4. Obstacles: any point (walk or not) more than a step and less than the
/// body's height above the cell's floor.
void collectObstacles(ClearanceMap& m, const EnvironmentModel& model, const PlanGrid& grid) {
    const size_t n = size_t(m.nx) * size_t(m.ny);
    m.obstacleStart.assign(n + 1, 0);
    for (size_t c = 0; c < n; ++c) {
        const double bandLo = double(m.floorZ[c]) + STEP_HEIGHT, bandHi = double(m.floorZ[c]) + BODY_HEIGHT;
        for (uint32_t i = grid.start[c]; i < grid.start[c + 1]; ++i) {
            const glm::vec3& p = model.points[grid.items[i]];
            if (double(p.z) > bandHi) break;
            if (double(p.z) >= bandLo) m.obstaclePoints.emplace_back(p.x, p.y);
        }
        m.obstacleStart[c + 1] = uint32_t(m.obstaclePoints.size());
    }
}

/// 5. Blocked: an obstacle, or not known floor of this level (a wall's foot, a
/// drop, an unseen shadow, the outside).
///    The obstacle cells are closed over 0.1 m first: a sparse scan samples a
///    table's top in rows.
std::vector<uint8_t> blockedCells(const ClearanceMap& m, const EnvironmentModel& model, const PlanGrid& grid,
                                  const std::vector<uint8_t>& seen, std::vector<uint8_t>& closedObstacles) {
    const int nx = m.nx, ny = m.ny;
    const size_t n = size_t(nx) * size_t(ny);
    std::vector<uint8_t> blocked(n, 0);
    {
        const float r = closingCells(m.cell);
        std::vector<uint8_t> obst(n, 0), outside(n, 0);
        for (size_t c = 0; c < n; ++c) obst[c] = m.obstacleStart[c + 1] > m.obstacleStart[c];
        std::vector<float> d2;
        std::vector<int32_t> near;
        distanceTransform(nx, ny, obst, d2, near);
        for (size_t c = 0; c < n; ++c) outside[c] = !(near[c] >= 0 && d2[c] <= r * r);
        distanceTransform(nx, ny, outside, d2, near);
        closedObstacles.assign(n, 0);
        for (size_t c = 0; c < n; ++c) {
            closedObstacles[c] = obst[c] || (near[c] >= 0 && d2[c] > r * r);
            blocked[c] = !m.floor[c] || closedObstacles[c];
        }
    }
    //    A cell without seen floor holding points more than a step below its
    //    floor is a drop (a ramp's or a platform's side seen from its top).
    for (size_t c = 0; c < n; ++c)
        if (!seen[c] && grid.start[c + 1] > grid.start[c] &&
            double(model.points[grid.items[grid.start[c]]].z) < double(m.floorZ[c]) - STEP_HEIGHT)
            blocked[c] = 1;
    // 6. Steps within the level: floor cells beside one more than 0.1 m higher or
    // lower (a stair's first tread, a
    //    ramp's or a platform's side seen from its top) are blocked on both
    //    sides; a threshold or a ramp's slope is not. An unseen cell has the
    //    height of the nearest seen one, so a step hidden in a gap of the scan
    //    shows as a jump between two neighbours too.
    std::vector<uint8_t> edge(n, 0);
    for (int iy = 0; iy < ny; ++iy)
        for (int ix = 0; ix < nx; ++ix) {
            const size_t c = size_t(iy) * size_t(nx) + size_t(ix);
            if (!m.floor[c]) continue;
            if (ix + 1 < nx && m.floor[c + 1] && std::abs(double(m.floorZ[c + 1]) - double(m.floorZ[c])) > 0.1)
                edge[c] = edge[c + 1] = 1;
            const size_t up = c + size_t(nx);
            if (iy + 1 < ny && m.floor[up] && std::abs(double(m.floorZ[up]) - double(m.floorZ[c])) > 0.1)
                edge[c] = edge[up] = 1;
        }
    for (size_t c = 0; c < n; ++c) blocked[c] |= edge[c];
    return blocked;
}

} // namespace

ClearanceMap::ClearanceMap(const EnvironmentModel& model, const PlanGrid& grid, const ClearanceLevel& level)
    : cell(grid.cell), lo(grid.lo), nx(grid.nx), ny(grid.ny), z(level.z) {
    const size_t n = size_t(nx) * size_t(ny);
    const std::vector<uint8_t> seen = seenFloor(model, grid, level, floorZ);
    floor = closedFloor(nx, ny, cell, seen);
    addBlindDiscs(*this, model, grid, level);
    ringFloor = floorBetweenRings(*this, model, grid, level, seen);
    spreadFloorHeights(nx, ny, seen, level.z, floorZ);
    collectObstacles(*this, model, grid);
    std::vector<uint8_t> closedObstacles;
    blocked = blockedCells(*this, model, grid, seen, closedObstacles);
    // The floor for a run's end (clearRun): the seen floor closed together with the seen obstacles' cells, less the
    // obstacles closed over their own gaps. Where a scan's rings run up to a face, the gaps between them reach the
    // face, but the floor's closing alone leaves their last 0.1 m open (its erosion finds no floor beyond their
    // ends), and a run through such a gap ended up to the closing's radius before the face: a width bounded that
    // much short of what is there. A face no station saw holds no points, so the floor before it is not closed up
    // to it; a face sampled in lines (the rings going on up it) is an obstacle between them, not floor.
    {
        std::vector<uint8_t> seenOrObstacle(n, 0);
        for (size_t c = 0; c < n; ++c) seenOrObstacle[c] = seen[c] || obstacleStart[c + 1] > obstacleStart[c];
        runFloor = closedFloor(nx, ny, cell, seenOrObstacle);
        for (size_t c = 0; c < n; ++c) runFloor[c] = floor[c] || (runFloor[c] && !closedObstacles[c]);
    }
    // The clearance: the distance to the nearest blocked cell's centre.
    dist = metresTo(nx, ny, cell, blocked, site);
    // The clearance for passing through: the cells between a station's rings (2b)
    // free unless something else blocks them (they lie beyond the obstacles'
    // closing radius from any point in the body's band).
    std::vector<uint8_t> pass(n, 0);
    for (size_t c = 0; c < n; ++c) pass[c] = blocked[c] && !(ringFloor[c] && !floor[c]);
    std::vector<int32_t> near;
    passDist = metresTo(nx, ny, cell, pass, near);
    // The distance to the obstacles alone (what unseen floor may hide).
    std::vector<uint8_t> obst(n, 0);
    for (size_t c = 0; c < n; ++c) obst[c] = obstacleStart[c + 1] > obstacleStart[c];
    faceDist = metresTo(nx, ny, cell, obst, near);
}

namespace {

/// The nearest of the distances that another lies within `gap` of: a face is
/// two points or more, a stray point is one. `fallback` when there is none.
/// Sorts `d`.
double confirmedNearest(std::vector<double>& d, double gap, double fallback) {
    std::sort(d.begin(), d.end());
    for (size_t i = 0; i + 1 < d.size(); ++i)
        if (d[i + 1] - d[i] <= gap) return d[i];
    return fallback;
}

} // namespace

double ClearanceMap::clearRun(glm::dvec2 p, glm::dvec2 dir, double maxRun, bool* atFace) const {
    // The obstacle points within a cell of the ray; the nearest that another
    // confirms is the face (a voxel centroid on a face lies on it). Where no
    // point is seen the first blocked cell (a drop, the level's edge) ends the
    // run.
    std::vector<double> along;
    // The ray's cells so far, each once, in order: a cell around the current one was looked at before when it lies
    // within a cell of one of the last eight (a step of one cell moves each index by at most one, and a straight
    // ray's cell six steps back lies three cells or more away: no cell around it is met again).
    std::vector<glm::ivec2> rayCells;
    auto lookedAt = [&](int x, int y) {
        for (size_t j = rayCells.size() > 8 ? rayCells.size() - 8 : 0; j < rayCells.size(); ++j)
            if (std::abs(x - rayCells[j].x) <= 1 && std::abs(y - rayCells[j].y) <= 1) return true;
        return false;
    };
    double blockedAt = maxRun, face = maxRun;
    const double lateral = 1.0 * cell;
    // How far beyond the first cell not known floor a face may stand and still
    // end the run (the obstacles' closing radius, 5. in the constructor).
    const double foot = std::max(2.0, std::ceil(0.1 / cell)) * cell;
    for (double t = 0; t <= std::min(std::min(maxRun, face) + 2 * cell, blockedAt + foot); t += cell) {
        const glm::ivec2 k = cellOf(p + dir * t);
        if (k.x >= 0 && k.y >= 0 && k.x < nx && k.y < ny) {
            const size_t c = size_t(k.y) * size_t(nx) + size_t(k.x);
            if (!runFloor[c] && obstacleStart[c + 1] == obstacleStart[c]) blockedAt = std::min(blockedAt, t);
        }
        if (!rayCells.empty() && rayCells.back() == k) continue; // every cell around it looked at
        bool more = false;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const int x = k.x + dx, y = k.y + dy;
                if (x < 0 || y < 0 || x >= nx || y >= ny || lookedAt(x, y)) continue;
                const size_t c = size_t(y) * size_t(nx) + size_t(x);
                for (uint32_t i = obstacleStart[c]; i < obstacleStart[c + 1]; ++i) {
                    const glm::dvec2 d = glm::dvec2(obstaclePoints[i]) - p;
                    const double a = glm::dot(d, dir), l = std::abs(d.x * dir.y - d.y * dir.x);
                    if (a > 0 && l <= lateral) along.push_back(a), more = true;
                }
            }
        rayCells.push_back(k);
        if (more) face = confirmedNearest(along, cell, maxRun);
    }
    // Cells not known floor with a face confirmed within `foot` beyond them are
    // that face's foot, floor no station saw at so low an angle (or under a table
    // top's edge): the face ends the run. Farther beyond, a face no station saw
    // may stand anywhere from the first such cell on.
    const bool faceEnds = face < maxRun && face <= blockedAt + foot;
    if (atFace) *atFace = faceEnds;
    return faceEnds ? face : std::min(face, blockedAt);
}

double ClearanceMap::clearRadius(glm::dvec2 p, double maxRadius, bool* atFace) const {
    // The nearest obstacle point that another confirms (within a cell of it in
    // distance), or the edge of the nearest blocked cell that holds no point.
    const glm::ivec2 a = cellOf(p - glm::dvec2(maxRadius + cell)), b = cellOf(p + glm::dvec2(maxRadius + cell));
    std::vector<double> d;
    double edge = maxRadius;
    for (int iy = std::max(0, a.y); iy <= std::min(ny - 1, b.y); ++iy)
        for (int ix = std::max(0, a.x); ix <= std::min(nx - 1, b.x); ++ix) {
            const size_t c = size_t(iy) * size_t(nx) + size_t(ix);
            if (!blocked[c]) continue;
            const double toCell = glm::length(centre(ix, iy) - p) - 0.75 * cell;
            if (toCell > maxRadius) continue;
            if (obstacleStart[c + 1] == obstacleStart[c]) {
                if (floor[c])
                    continue; // a gap the closing filled between a table top's rows of
                              // samples
                edge = std::min(edge, glm::length(centre(ix, iy) - p)); // read to the cell's centre: +-half a cell
                continue;
            }
            for (uint32_t i = obstacleStart[c]; i < obstacleStart[c + 1]; ++i) {
                const double r = glm::length(glm::dvec2(obstaclePoints[i]) - p);
                if (r <= maxRadius) d.push_back(r);
            }
        }
    const double face = d.empty() ? maxRadius : *std::min_element(d.begin(), d.end());
    if (atFace) *atFace = face <= edge;
    return std::min(face, edge);
}

std::vector<ClearanceMap> clearanceMaps(const EnvironmentModel& model, const NavGraph& graph, const PlanGrid& grid) {
    // The levels' maps are independent: built in parallel, kept in the levels' order.
    const std::vector<ClearanceLevel> levels = floorLevels(model, graph);
    std::vector<std::optional<ClearanceMap>> built(levels.size());
    tbb::parallel_for(size_t(0), levels.size(), [&](size_t k) { built[k].emplace(model, grid, levels[k]); });
    std::vector<ClearanceMap> out;
    out.reserve(levels.size());
    for (auto& m : built) out.push_back(std::move(*m));
    return out;
}

namespace {

// The medial cells of a level's map: free floor whose nearest obstacle lies on the other side from a neighbour's
// (the two sites far apart, in directions more than 120 degrees apart). A corner's bisector (90 degrees) is not.
std::vector<uint8_t> medialCells(const AuditConfig& cfg, const ClearanceMap& m) {
    const size_t n = size_t(m.nx) * size_t(m.ny);
    std::vector<uint8_t> medial(n, 0);
    const double halfMin = 0.5 * cfg.corridorMinWidth, halfMax = 0.5 * cfg.corridorMaxWidth;
    for (int iy = 0; iy < m.ny; ++iy)
        for (int ix = 0; ix < m.nx; ++ix) {
            const size_t c = size_t(iy) * size_t(m.nx) + size_t(ix);
            if (m.blocked[c] || m.site[c] < 0 || double(m.dist[c]) < halfMin || double(m.dist[c]) > halfMax) continue;
            const glm::dvec2 pc = m.centre(ix, iy), sc = m.siteCentre(c);
            const int nb[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
            for (const auto& d : nb) {
                const int x = ix + d[0], y = iy + d[1];
                if (x < 0 || y < 0 || x >= m.nx || y >= m.ny) continue;
                const size_t q = size_t(y) * size_t(m.nx) + size_t(x);
                if (m.blocked[q] || m.site[q] < 0) continue;
                const glm::dvec2 sq = m.siteCentre(q);
                if (glm::length(sc - sq) < std::max(3.0 * m.cell, double(m.dist[c]))) continue;
                const glm::dvec2 u = sc - pc, v = sq - m.centre(x, y);
                if (glm::dot(u, v) < -0.5 * glm::length(u) * glm::length(v)) {
                    medial[c] = 1;
                    break;
                }
            }
        }
    return medial;
}

/// The shortest chord through p (the centre of cell c) between two faces, within 30 degrees of `across`, the direction
/// to the nearest obstacle (beside a column the narrowest chord is not perpendicular to the wall), and the shortest
/// chord from a face to a cell not known to be floor that may hide one (`hidesFace`): 1e30 where there is none. A run
/// that ends before its reach without a face ends at a cell not known to be floor. Where that cell lies beside a seen
/// obstacle (a face no station saw, such as a column's side turned away from every station), the face may stand
/// anywhere from there on, so a chord from a face to it is a lower bound on the width there, not a measure of it.
template <class HidesFace>
std::pair<double, double> shortestChords(const ClearanceMap& m, size_t c, glm::dvec2 p, glm::dvec2 across,
                                         HidesFace&& hidesFace) {
    const double reach = 1.2 * double(m.dist[c]) + 4 * m.cell; // the chord 30 degrees off, and slack
    double w = 1e30, wUnseen = 1e30;
    for (int k = -3; k <= 3; ++k) {
        const double a = double(k) * 10.0 * 3.14159265358979323846 / 180.0;
        const glm::dvec2 u(across.x * std::cos(a) - across.y * std::sin(a),
                           across.x * std::sin(a) + across.y * std::cos(a));
        bool f1 = false, f2 = false;
        const double r1 = m.clearRun(p, u, reach, &f1), r2 = m.clearRun(p, -u, reach, &f2);
        if (f1 && f2)
            w = std::min(w, r1 + r2);
        else if ((f1 && r2 < reach && hidesFace(p, -u, r2)) || (f2 && r1 < reach && hidesFace(p, u, r1)))
            wUnseen = std::min(wUnseen, r1 + r2);
    }
    return {w, wUnseen};
}

} // namespace

std::vector<Corridor> findCorridors(const AuditConfig& cfg, const std::vector<ClearanceMap>& maps, double narrowBelow) {
    std::vector<Corridor> out;
    for (size_t li = 0; li < maps.size(); ++li) {
        const ClearanceMap& m = maps[li];
        const size_t n = size_t(m.nx) * size_t(m.ny);
        // 1. The medial cells.
        const std::vector<uint8_t> medial = medialCells(cfg, m);
        // 2. Stretches: medial cells within two cells of each other whose directions across (to the nearest
        //    obstacle) agree within 25 degrees, so that an L-shaped corridor is two legs; each at least
        //    corridorMinLength long along its principal axis.
        auto acrossOf = [&](size_t c) {
            const glm::dvec2 d = m.siteCentre(c) - m.centre(int(c % size_t(m.nx)), int(c / size_t(m.nx)));
            const double l = glm::length(d);
            return l > 1e-9 ? d / l : glm::dvec2(0);
        };
        const double cosAgree = std::cos(25.0 * 3.14159265358979323846 / 180.0);
        // Whether the cell at which a run from p along u ended after r without a
        // face may hide one: it lies within the obstacles' closing radius of a seen
        // obstacle, and is not floor between a station's rings (2b in the
        // constructor), which sparse scans leave everywhere on open floor.
        const double foot = std::max(2.0, std::ceil(0.1 / m.cell)) * m.cell;
        auto hidesFace = [&](glm::dvec2 p, glm::dvec2 u, double r) {
            const glm::ivec2 k = m.cellOf(p + u * r);
            if (k.x < 0 || k.y < 0 || k.x >= m.nx || k.y >= m.ny) return false;
            const size_t q = size_t(k.y) * size_t(m.nx) + size_t(k.x);
            return !m.ringFloor[q] && double(m.faceDist[q]) <= foot;
        };
        std::vector<int32_t> comp(n, -1);
        int32_t next = 0;
        for (size_t seed = 0; seed < n; ++seed) {
            if (!medial[seed] || comp[seed] >= 0) continue;
            std::vector<size_t> cells{seed};
            comp[seed] = next;
            const glm::dvec2 seedAcross = acrossOf(seed);
            for (size_t k = 0; k < cells.size(); ++k) {
                const int ix = int(cells[k] % size_t(m.nx)), iy = int(cells[k] / size_t(m.nx));
                for (int dy = -2; dy <= 2; ++dy)
                    for (int dx = -2; dx <= 2; ++dx) {
                        const int x = ix + dx, y = iy + dy;
                        if (x < 0 || y < 0 || x >= m.nx || y >= m.ny) continue;
                        const size_t q = size_t(y) * size_t(m.nx) + size_t(x);
                        if (medial[q] && comp[q] < 0 && std::abs(glm::dot(acrossOf(q), seedAcross)) >= cosAgree)
                            comp[q] = next, cells.push_back(q);
                    }
            }
            ++next;
            glm::dvec2 mean(0);
            for (size_t c : cells) mean += m.centre(int(c % size_t(m.nx)), int(c / size_t(m.nx)));
            mean /= double(cells.size());
            double sxx = 0, sxy = 0, syy = 0;
            for (size_t c : cells) {
                const glm::dvec2 d = m.centre(int(c % size_t(m.nx)), int(c / size_t(m.nx))) - mean;
                sxx += d.x * d.x, sxy += d.x * d.y, syy += d.y * d.y;
            }
            const double theta = 0.5 * std::atan2(2 * sxy, sxx - syy);
            const glm::dvec2 axis(std::cos(theta), std::sin(theta));
            double a0 = 1e30, a1 = -1e30;
            for (size_t c : cells) {
                const double a = glm::dot(m.centre(int(c % size_t(m.nx)), int(c / size_t(m.nx))) - mean, axis);
                a0 = std::min(a0, a), a1 = std::max(a1, a);
            }
            if (a1 - a0 + m.cell < cfg.corridorMinLength) continue;
            // 3. The clear width across at the candidate cells (the narrowest by the cell map, and those under the
            //    narrow limit), from the obstacle points: across is the direction to the nearest obstacle.
            float coarseMin = 1e9f;
            for (size_t c : cells) coarseMin = std::min(coarseMin, m.dist[c]);
            Corridor cor;
            cor.level = int(li);
            cor.axis = axis;
            cor.length = a1 - a0 + m.cell;
            cor.width = 1e30;
            cor.faceWidth = 1e30;
            std::vector<std::pair<double, double>> narrow; // (along, width) of cells narrower than narrowBelow
            std::vector<size_t> candidates;
            for (size_t c : cells) {
                const double coarse = 2.0 * double(m.dist[c]);
                if (coarse > 2.0 * double(coarseMin) + 4 * m.cell && coarse > narrowBelow + 4 * m.cell) continue;
                candidates.push_back(c);
            }
            // Each candidate's chords on its own (in parallel), taken in the cells' order below. Per candidate:
            // the shortest chord between two faces and the shortest with one end at unseen floor (1e30: none).
            std::vector<std::pair<double, double>> chords(candidates.size(), {1e30, 1e30});
            tbb::parallel_for(tbb::blocked_range<size_t>(0, candidates.size(), 8),
                              [&](const tbb::blocked_range<size_t>& range) {
                                  for (size_t i = range.begin(); i < range.end(); ++i) {
                                      const size_t c = candidates[i];
                                      const glm::dvec2 p = m.centre(int(c % size_t(m.nx)), int(c / size_t(m.nx)));
                                      glm::dvec2 across = m.siteCentre(c) - p;
                                      if (glm::length(across) < 1e-9) continue;
                                      chords[i] = shortestChords(m, c, p, glm::normalize(across), hidesFace);
                                  }
                              });
            for (size_t i = 0; i < candidates.size(); ++i) {
                const size_t c = candidates[i];
                const int ix = int(c % size_t(m.nx)), iy = int(c / size_t(m.nx));
                const glm::dvec2 p = m.centre(ix, iy);
                if (glm::length(m.siteCentre(c) - p) < 1e-9) continue;
                double w = chords[i].first;
                const double wUnseen = chords[i].second;
                cor.faceWidth = std::min(cor.faceWidth, w);
                w = std::min(w, wUnseen);
                if (w > 1e29) continue; // no chord with a face at either end: no width is measured there
                const double along = glm::dot(p - mean, axis);
                if (w < narrowBelow) narrow.emplace_back(along, w);
                if (w < cor.width) {
                    cor.width = w;
                    cor.narrowest = glm::dvec3(p, double(m.floorZ[c]));
                    cor.narrowAlong = along;
                }
            }
            if (cor.faceWidth > 1e29) continue; // no chord between two seen faces: no width is known
            // 4. The narrow stretch: the run of cells narrower than the limit around the narrowest (gaps of up to
            //    three cells do not end it), or none.
            std::sort(narrow.begin(), narrow.end());
            double s0 = cor.narrowAlong, s1 = cor.narrowAlong;
            for (bool grew = true; grew;) {
                grew = false;
                for (const auto& [a, w] : narrow) {
                    if (a < s0 && a >= s0 - 3 * m.cell) s0 = a, grew = true;
                    if (a > s1 && a <= s1 + 3 * m.cell) s1 = a, grew = true;
                }
            }
            cor.narrowLength = narrow.empty() ? 0.0 : s1 - s0 + m.cell;
            for (const auto& e : {a0, a1}) {
                // The end cell nearest each end of the principal axis.
                double best = 1e30;
                glm::dvec3 at(0);
                for (size_t c : cells) {
                    const glm::dvec2 p = m.centre(int(c % size_t(m.nx)), int(c / size_t(m.nx)));
                    const double d = std::abs(glm::dot(p - mean, axis) - e);
                    if (d < best) best = d, at = glm::dvec3(p, double(m.floorZ[c]));
                }
                cor.ends.push_back(at);
            }
            out.push_back(cor);
        }
    }
    return out;
}

TurningSpace largestCircle(const ClearanceMap& m, glm::dvec2 place, double searchRadius, double maxDiameter) {
    TurningSpace t;
    t.place = glm::dvec3(place, m.z);
    // 1. The cell map's best centres within the search disc, on free floor.
    const glm::ivec2 a = m.cellOf(place - glm::dvec2(searchRadius)), b = m.cellOf(place + glm::dvec2(searchRadius));
    std::vector<std::pair<float, size_t>> cand;
    float top = 0;
    for (int iy = std::max(0, a.y); iy <= std::min(m.ny - 1, b.y); ++iy)
        for (int ix = std::max(0, a.x); ix <= std::min(m.nx - 1, b.x); ++ix) {
            const size_t c = size_t(iy) * size_t(m.nx) + size_t(ix);
            if (m.blocked[c] || glm::length(m.centre(ix, iy) - place) > searchRadius) continue;
            const float d = std::min(m.dist[c], float(0.5 * maxDiameter));
            cand.emplace_back(d, c);
            top = std::max(top, d);
        }
    if (cand.empty()) return t;
    // 2. Refined from the obstacle points at the candidates within 1.5 cells of
    // the best (the cell map reads a
    //    centre up to half a cell off its face on each side).
    for (const auto& [d, c] : cand) {
        if (double(d) < double(top) - 1.5 * m.cell) continue;
        const glm::dvec2 p = m.centre(int(c % size_t(m.nx)), int(c / size_t(m.nx)));
        // The cell map's clearance is within a cell of the points' (faces lie
        // inside their cells), or 0.1 m where the obstacles' closing bridged a gap:
        // nothing farther need be looked at.
        bool atFace = false;
        const double r = m.clearRadius(p, std::min(0.5 * maxDiameter, double(d) + 0.15 + m.cell), &atFace);
        if (2 * r > t.diameter) t.diameter = 2 * r, t.centre = glm::dvec3(p, double(m.floorZ[c]));
    }
    // Unseen floor bounds the result where some centre's circle would be larger
    // with only the obstacles counted (more than two cells, the cell map's
    // slack): the diameter is then a lower bound.
    double faceBound = 0;
    for (const auto& [d, c] : cand) faceBound = std::max(faceBound, std::min(double(m.faceDist[c]), 0.5 * maxDiameter));
    t.unseenEdge = 2 * faceBound > t.diameter + 2 * m.cell;
    t.found = true;
    return t;
}

} // namespace host::audit_detail
