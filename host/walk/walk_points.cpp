// The walk-point grid, the footprint search (A6) and surface heights.
#include "walk/walk_points.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>

namespace host {

namespace {

/// The walk points' heights, each lowered to the floor level beside it where its voxel holds the foot of a surface
/// rising from it (a wall, a door jamb, a riser: the voxel above is occupied and not walk surface). Such a voxel's
/// centroid mixes the floor with the bottom of that surface and lies above the floor, its normal still the floor's
/// (6.6 cm at a door jamb's foot on office-small's 14.3 cm voxels, up to 11 cm along its corridor's walls); the floor
/// under it is the level of the walk points beside it whose voxels have nothing above them. It takes the highest of
/// those in the eight columns around it, in its own voxel layer or the one below and no higher than itself nor more
/// than a voxel lower (a floor or tread within the voxel under its centroid, not the next tread up). A walk voxel with
/// another walk voxel on it is no such neighbour: at a flight's foot the floor voxel under the first tread's nosing
/// (the riser's foot, 3 cm up) lay within a voxel of the tread's back voxel at 14.3 cm voxels, and took that tread's
/// back 13 cm down. With none there, or without voxel coordinates (a synthetic plane), the centroid's height stays.
std::vector<float> walkHeights(const EnvironmentModel& model) {
    const size_t n = model.points.size();
    std::vector<float> z(n);
    for (size_t i = 0; i < n; ++i) z[i] = model.points[i].z;
    if (model.voxels.size() != n || !(model.voxelSize > 0)) return z;
    auto key = [](const glm::ivec3& v) {
        return (uint64_t(uint32_t(v.x) & 0x1fffff) << 42) | (uint64_t(uint32_t(v.y) & 0x1fffff) << 21) |
               uint64_t(uint32_t(v.z) & 0x1fffff);
    };
    std::unordered_map<uint64_t, uint32_t> walkAt; // walk voxel -> point
    walkAt.reserve(size_t(std::count(model.isWalk.begin(), model.isWalk.end(), uint8_t(1))));
    for (size_t i = 0; i < n; ++i)
        if (model.isWalk[i]) walkAt.emplace(key(model.voxels[i]), uint32_t(i));
    std::vector<uint8_t> covered(n, 0); // a walk voxel with a non-walk voxel above it
    for (size_t i = 0; i < n; ++i) {
        if (model.isWalk[i]) continue;
        const auto it = walkAt.find(key(model.voxels[i] - glm::ivec3(0, 0, 1)));
        if (it != walkAt.end()) covered[it->second] = 1;
    }
    const float voxel = float(model.voxelSize);
    for (size_t i = 0; i < n; ++i) {
        if (!covered[i]) continue;
        const glm::ivec3 v = model.voxels[i];
        const float zi = model.points[i].z;
        float level = -std::numeric_limits<float>::infinity();
        for (int dz = -1; dz <= 0; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    if (dx == 0 && dy == 0) continue;
                    const glm::ivec3 nv = v + glm::ivec3(dx, dy, dz);
                    const auto it = walkAt.find(key(nv));
                    if (it == walkAt.end() || covered[it->second] || walkAt.count(key(nv + glm::ivec3(0, 0, 1))))
                        continue;
                    const float zn = model.points[it->second].z;
                    if (zn <= zi && zn >= zi - voxel) level = std::max(level, zn);
                }
        if (std::isfinite(level)) z[i] = level;
    }
    return z;
}

} // namespace

Result<WalkPointGrid> WalkPointGrid::build(const EnvironmentModel& model, double cellSize) {
    const size_t n = model.points.size();
    if (model.isWalk.size() != n || (!model.normals.empty() && model.normals.size() != n))
        return Error::badInput("walk points: the model's points, normals and walk "
                               "flags differ in length (" +
                               std::to_string(n) + ", " + std::to_string(model.normals.size()) + ", " +
                               std::to_string(model.isWalk.size()) + ")");
    if (cellSize == 0) cellSize = std::max(0.05, 2 * model.voxelSize);
    if (!(cellSize >= 0.01 && cellSize <= 1))
        return Error::badInput("walk points: grid cell size " + std::to_string(cellSize) + " m is outside [0.01, 1] m");
    WalkPointGrid g;
    g.m_cell = cellSize;
    g.m_voxel = model.voxelSize;
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    size_t walk = 0;
    for (size_t i = 0; i < n; ++i) {
        if (!model.isWalk[i]) continue;
        const glm::vec3& p = model.points[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
        x0 = std::min(x0, double(p.x)), y0 = std::min(y0, double(p.y));
        x1 = std::max(x1, double(p.x)), y1 = std::max(y1, double(p.y));
        ++walk;
    }
    if (walk == 0) return Error::badInput("walk points: the model has no walk-surface points");
    const double extent = std::max(x1 - x0, y1 - y0) / cellSize;
    if (extent > 2e5)
        return Error::badInput("walk points: the walk surfaces span too far for a " + std::to_string(cellSize) +
                               " m grid");
    g.m_x0 = x0, g.m_y0 = y0;
    g.m_nx = int(std::floor((x1 - x0) / cellSize)) + 1;
    g.m_ny = int(std::floor((y1 - y0) / cellSize)) + 1;
    const size_t cells = size_t(g.m_nx) * size_t(g.m_ny);
    std::vector<uint32_t> cellOf;
    cellOf.reserve(walk);
    g.m_start.assign(cells + 1, 0);
    std::vector<uint32_t> index;
    index.reserve(walk);
    for (size_t i = 0; i < n; ++i) {
        if (!model.isWalk[i]) continue;
        const glm::vec3& p = model.points[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
        const int ci = std::min(g.m_nx - 1, int((double(p.x) - x0) / cellSize));
        const int cj = std::min(g.m_ny - 1, int((double(p.y) - y0) / cellSize));
        const uint32_t c = uint32_t(size_t(cj) * size_t(g.m_nx) + size_t(ci));
        cellOf.push_back(c);
        index.push_back(uint32_t(i));
        ++g.m_start[c + 1];
    }
    for (size_t c = 0; c < cells; ++c) g.m_start[c + 1] += g.m_start[c];
    g.m_points.resize(walk);
    std::vector<uint32_t> fill(g.m_start.begin(), g.m_start.end() - 1);
    const std::vector<float> z = walkHeights(model);
    g.m_cellTop.assign(cells, -std::numeric_limits<float>::infinity());
    for (size_t k = 0; k < index.size(); ++k) {
        glm::vec3 p = model.points[index[k]];
        p.z = z[index[k]];
        g.m_points[fill[cellOf[k]]++] = p;
        g.m_cellTop[cellOf[k]] = std::max(g.m_cellTop[cellOf[k]], p.z);
    }
    return g;
}

double WalkPointGrid::highestInCylinder(double x, double y, double radius, double zMin, double zMax) const {
    double best = -std::numeric_limits<double>::infinity();
    const double r2 = radius * radius;
    forEachCellInDisc(x, y, radius, [&](size_t c) {
        if (!(double(m_cellTop[c]) > best)) return; // nothing in it raises the best
        for (uint32_t k = m_start[c]; k < m_start[c + 1]; ++k) {
            const glm::vec3& p = m_points[k];
            const double dx = double(p.x) - x, dy = double(p.y) - y;
            if (dx * dx + dy * dy < r2 && double(p.z) >= zMin && double(p.z) <= zMax)
                best = std::max(best, double(p.z));
        }
    });
    return best;
}

std::optional<double> WalkPointQuery::surfaceHeight(const glm::dvec3& p, double radius, double below,
                                                    double above) const {
    const double best = m_grid->highestInCylinder(p.x, p.y, radius, p.z - below, p.z + above);
    if (!std::isfinite(best)) return std::nullopt;
    return best;
}

namespace {

/// z = base + b (x - p.x) + c (y - p.y), fitted by least squares; residual: the RMS distance of the points from it.
struct LocalPlane {
    double base = 0, b = 0, c = 0, residual = 0;
    double tilt() const { return std::hypot(b, c); }
};

constexpr double MAX_TILT = 0.36397; // tan 20°: the walk-surface slope limit

/// The plane through the top layer of the walk points within r of p (those a surface tilted up to 20° through the
/// highest point `top` can hold, with a centimetre for noise: a floor a riser below stays out), z in
/// [p.z - below, p.z + above]. nullopt with fewer than three points or points on a line (a spread under r/10).
std::optional<LocalPlane> fitLocalPlane(const WalkPointGrid& grid, const glm::dvec3& p, double r, double top,
                                        double below, double above) {
    const double band = 2 * r * MAX_TILT + 0.01;
    const double zMin = std::max(p.z - below, top - band), zMax = std::min(p.z + above, top + band);
    // In coordinates centred on the points' mean.
    double n = 0, sx = 0, sy = 0, sz = 0, sxx = 0, syy = 0, sxy = 0, sxz = 0, syz = 0, szz = 0;
    grid.forEachInCylinder(p.x, p.y, r, zMin, zMax, [&](uint32_t k) {
        const glm::vec3& q = grid.point(k);
        const double dx = double(q.x) - p.x, dy = double(q.y) - p.y, z = double(q.z);
        n += 1, sx += dx, sy += dy, sz += z;
        sxx += dx * dx, syy += dy * dy, sxy += dx * dy, sxz += dx * z, syz += dy * z, szz += z * z;
    });
    if (n < 3) return std::nullopt;
    const double mx = sx / n, my = sy / n, mz = sz / n;
    const double cxx = sxx / n - mx * mx, cyy = syy / n - my * my, cxy = sxy / n - mx * my;
    const double cxz = sxz / n - mx * mz, cyz = syz / n - my * mz, czz = szz / n - mz * mz;
    const double det = cxx * cyy - cxy * cxy;
    if (!(det > 1e-4 * r * r * r * r)) return std::nullopt;
    LocalPlane pl;
    pl.b = (cxz * cyy - cyz * cxy) / det, pl.c = (cyz * cxx - cxz * cxy) / det;
    pl.base = mz - pl.b * mx - pl.c * my;
    // The mean squared residual: var(z) less the variance the plane explains.
    pl.residual = std::sqrt(std::max(0.0, czz - (pl.b * cxz + pl.c * cyz)));
    return pl;
}

} // namespace

std::optional<double> WalkPointQuery::localSurfaceHeight(const glm::dvec3& p, double radius, double below,
                                                         double above) const {
    const auto top = surfaceHeight(p, radius, below, above);
    if (!top) return std::nullopt;
    return localSurfaceHeight(p, radius, below, above, *top);
}

double WalkPointQuery::localSurfaceHeight(const glm::dvec3& p, double radius, double below, double above,
                                          double top) const {
    constexpr double MIN_TILT = 0.04366; // tan 2.5°: a level floor keeps its highest point (the plane through its
                                         // noise would read a centimetre's scatter of points as a tilt)
    constexpr double MAX_RESIDUAL = 0.004;
    constexpr double MIN_FIT_RADIUS =
        0.1; // m: over a smaller disc a few millimetres of noise tilt the plane by degrees
    const double r = std::max({radius, 1.5 * m_grid->voxelSize(), MIN_FIT_RADIUS});
    const auto pl = fitLocalPlane(*m_grid, p, r, top, below, above);
    if (!pl) return top;
    const double tilt = pl->tilt();
    if (tilt > MAX_TILT || tilt < MIN_TILT || pl->residual > MAX_RESIDUAL) return top;
    // The highest point near p lies no higher above the plane than the slope raises it within `radius` (and
    // 2 mm of noise): otherwise the points near p are not on that plane (a lip, the foot of a wall).
    if (top - pl->base > radius * tilt + 0.002) return top;
    // A slope, not a tilted patch of a level floor's noise: the plane over twice the disc is sloped the same way
    // (its gradient within a third of this one's; a level floor's wider plane is level, a ramp's keeps its slope).
    const auto wide = fitLocalPlane(*m_grid, p, 2 * r, top, below, above);
    if (!wide || std::hypot(wide->b - pl->b, wide->c - pl->c) > tilt / 3) return top;
    return std::min(top, pl->base);
}

std::optional<double> WalkPointQuery::nearestHeight(const glm::dvec3& p, double radius, double below,
                                                    double above) const {
    double best = radius * radius, z = 0;
    bool found = false;
    m_grid->forEachInCylinder(p.x, p.y, radius, p.z - below, p.z + above, [&](uint32_t k) {
        const glm::vec3& q = m_grid->point(k);
        const double dx = double(q.x) - p.x, dy = double(q.y) - p.y, d2 = dx * dx + dy * dy;
        if (d2 <= best) best = d2, z = double(q.z), found = true;
    });
    if (!found) return std::nullopt;
    return z;
}

std::optional<double> WalkPointQuery::stripHeight(const glm::dvec3& p, const glm::dvec3& forward, double halfAlong,
                                                  double halfAcross, double below, double above, int* count) const {
    m_strip.clear();
    const double fx = forward.x, fy = forward.y;
    m_grid->forEachInStrip(p.x, p.y, fx, fy, halfAlong, halfAcross, p.z - below, p.z + above,
                           [&](uint32_t k) { m_strip.push_back(m_grid->point(k).z); });
    if (count) *count = int(m_strip.size());
    if (m_strip.empty()) return std::nullopt;
    auto mid = m_strip.begin() + long(m_strip.size() / 2);
    std::nth_element(m_strip.begin(), mid, m_strip.end());
    return double(*mid);
}

std::optional<FootprintCandidate> WalkPointQuery::searchAt(const glm::dvec3& centre, const FootprintSearchConfig& cfg) {
    m_found.clear();
    m_grid->forEachInCylinder(centre.x, centre.y, cfg.radius, centre.z - cfg.stepDown, centre.z + cfg.stepUp,
                              [&](uint32_t k) { m_found.push_back(m_grid->point(k)); });
    if (m_found.empty()) return std::nullopt;
    // Height subsets: sorted heights split at gaps wider than clusterGap (a
    // threshold top and the floor beside it, a stair tread and the next one). The
    // subset with the most points wins; ties go to the one nearest centre.z.
    std::sort(m_found.begin(), m_found.end(), [](const glm::vec3& a, const glm::vec3& b) { return a.z < b.z; });
    FootprintCandidate c;
    c.pointsInCylinder = uint32_t(m_found.size());
    size_t bestBegin = 0, bestEnd = 0;
    double bestDz = 1e300;
    for (size_t b = 0; b < m_found.size();) {
        size_t e = b + 1;
        while (e < m_found.size() && double(m_found[e].z - m_found[e - 1].z) <= cfg.clusterGap) ++e;
        ++c.subsets;
        const double dz = std::abs(0.5 * double(m_found[b].z + m_found[e - 1].z) - centre.z);
        if (e - b > bestEnd - bestBegin || (e - b == bestEnd - bestBegin && dz < bestDz))
            bestBegin = b, bestEnd = e, bestDz = dz;
        b = e;
    }
    glm::dvec3 sum(0.0);
    for (size_t k = bestBegin; k < bestEnd; ++k) sum += glm::dvec3(m_found[k]);
    c.pointsInSubset = uint32_t(bestEnd - bestBegin);
    c.centroid = sum / double(c.pointsInSubset);
    return c;
}

std::optional<FootprintCandidate> WalkPointQuery::searchFootprint(const glm::dvec3& centre, const glm::dvec3& forward,
                                                                  double footLength, const FootprintSearchConfig& cfg) {
    glm::dvec3 fwd(forward.x, forward.y, 0.0);
    const double len = std::hypot(fwd.x, fwd.y);
    fwd = len > 1e-9 ? fwd / len : glm::dvec3(1, 0, 0);
    // Where no centre lets the sole rest flat (FootprintSearchConfig::levelFallback): the first centre tried was
    // taken whatever its sole stood on, on office-small at 2 M points a chain across door D's 1 cm threshold (its
    // edge voxels between the floor's height and the top's): the heel 3 mm up, the sole 8 mm under the threshold's
    // points, where a centre two shifts on stood level on the floor, its toe over the rim of the blind disc under
    // scanner S7 (which counts against every sole that reaches it). The least span instead of the nearest level one
    // moved steps by up to 24 cm for a millimetre of noise where every centre failed over holes in a sparse scan.
    std::optional<FootprintCandidate> first, level;
    const double r = std::max(0.01, 0.5 * m_grid->cellSize());
    for (int k = 0; k <= 2 * cfg.maxShifts; ++k) {
        // 0, -1, +1, -2, +2, ...: shorter steps first, so a threshold is stepped
        // over rather than onto.
        const int s = (k + 1) / 2 * (k % 2 == 1 ? -1 : 1);
        const double shift = double(s) * cfg.shiftStep;
        auto cand = searchAt(centre + fwd * shift, cfg);
        if (!cand) continue;
        cand->shift = shift;
        if (!first) first = cand;
        // The sole: heel at x_f, samples every few centimetres to the toe tip.
        bool flat = true;
        const int samples = 5;
        double lo = cand->centroid.z, hi = cand->centroid.z;
        for (int i = 0; i < samples && flat; ++i) {
            const glm::dvec3 p = cand->centroid + fwd * (footLength * double(i) / double(samples - 1));
            // A sample over no walk points at any height within half a metre (a gap in the scan: the blind disc
            // under a scanner, a shadow) does not count against the place; walk points at another height do, and so
            // do those beyond the search's band (a stairwell's first tread below a landing's edge). Counted, the gap
            // moved the step back until the whole sole stood on scanned floor, up to 24 cm short at its edge, and the
            // next stance's pelvis moved back over the trailing foot, which slid (office-small, 2 and 7 M points).
            const auto h = surfaceHeight(p, r, cfg.stepDown, cfg.stepUp);
            if (!h && surfaceHeight(p, std::max(r, GAP_RADIUS), 0.5, 0.5)) flat = false;
            if (h && std::abs(*h - cand->centroid.z) > cfg.flatTolerance) flat = false;
            // The heights under the sole span no more than the tolerance either: a subset chained across a
            // threshold's edge (its edge voxels' heights between the floor's and the top's) has its centroid between
            // the two, within the tolerance of both; the heel stood on the 7 M office's door B threshold 5.7 mm
            // below its top, the toe on the floor beyond.
            if (h) lo = std::min(lo, *h), hi = std::max(hi, *h);
            if (hi - lo > cfg.flatTolerance) flat = false;
        }
        if (flat) return cand;
        if (!cfg.levelFallback || level) continue;
        // The whole sole's span (the loop above stops at the first sample that fails).
        for (int i = 0; i < samples; ++i) {
            const glm::dvec3 p = cand->centroid + fwd * (footLength * double(i) / double(samples - 1));
            if (const auto h = surfaceHeight(p, r, cfg.stepDown, cfg.stepUp))
                lo = std::min(lo, *h), hi = std::max(hi, *h);
        }
        if (hi - lo <= cfg.flatTolerance) level = cand;
    }
    if (level) first = level;
    if (first) first->flat = false;
    return first;
}

EnvironmentModel flatWalkPlane(double xMin, double xMax, double yMin, double yMax, double z, double spacing) {
    EnvironmentModel m;
    m.voxelSize = spacing;
    const int nx = std::max(1, int(std::floor((xMax - xMin) / spacing)) + 1);
    const int ny = std::max(1, int(std::floor((yMax - yMin) / spacing)) + 1);
    m.points.reserve(size_t(nx) * size_t(ny));
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
            m.points.emplace_back(float(xMin + i * spacing), float(yMin + j * spacing), float(z));
    m.normals.assign(m.points.size(), glm::vec3(0, 0, 1));
    m.isWalk.assign(m.points.size(), 1);
    m.surfaceId.assign(m.points.size(), 0);
    WalkSurface s;
    s.id = 0;
    s.area = (xMax - xMin) * (yMax - yMin);
    s.zMin = s.zMax = float(z);
    s.pointCount = uint32_t(m.points.size());
    s.centroid = glm::vec3(float(0.5 * (xMin + xMax)), float(0.5 * (yMin + yMax)), float(z));
    m.surfaces.push_back(s);
    return m;
}

} // namespace host
