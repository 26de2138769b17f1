// Stage "level treads": at a voxel as coarse as a stair's tread (a voxel taken from a sparse scan's point spacing)
// the normals' spheres span several treads and risers, so a flight reads as a slope of about 30° and no tread keeps
// a walk point. The centroids themselves still lie on the treads' level planes: a voxel is a tread when the
// up-facing centroids within two voxels across and DELTA in height of its own spread over an area, not along a line.
#include "model/model_build.h"

#include "core/context.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <functional>

namespace host {

namespace {

// The config's limits (TreadConfig's field comments), each refused by name.
Status checkTreadConfig(const TreadConfig& cfg, double maxSlopeDeg) {
    if (!(cfg.band > 0 && cfg.band < 0.1))
        return Error::badInput("level treads: the height band must lie in (0, 0.1) m");
    if (!(maxSlopeDeg > 0 && maxSlopeDeg < 60))
        return Error::badInput("level treads: the slope limit must lie in (0, 60) degrees");
    if (!(cfg.minPoints >= 3)) return Error::badInput("level treads: at least 3 level neighbours are needed");
    if (!(cfg.spreadMargin >= 1)) return Error::badInput("level treads: the spread margin must be at least 1");
    if (!(cfg.maxTiltDeg > maxSlopeDeg && cfg.maxTiltDeg < 90))
        return Error::badInput("level treads: the tilt limit must lie in (the slope limit, 90) degrees");
    if (!(cfg.minTread > 0)) return Error::badInput("level treads: the shallowest tread must be > 0 m");
    if (!(cfg.maxTread > cfg.minTread && cfg.maxTread <= 1))
        return Error::badInput("level treads: the deepest tread must lie in (the shallowest tread, 1] m");
    if (!(cfg.minRiser > 0 && cfg.minRiser < cfg.maxRiser && cfg.maxRiser <= 0.3))
        return Error::badInput("level treads: the risers must satisfy 0 < lowest < highest <= 0.3 m");
    if (!(cfg.riserTolerance > 0 && cfg.riserTolerance < cfg.minRiser))
        return Error::badInput("level treads: the riser tolerance must lie in (0, the lowest riser) m");
    return Ok{};
}

// Voxels: the level neighbourhood's half-width across (pass 1), a line's lateral reach (pass 2).
constexpr int REACH = 2;

// What both passes read: the config, the grid and its voxels' centroids, normals and walk flags.
struct TreadInputs {
    const TreadConfig& cfg;
    const SparseGrid& grid;
    const std::vector<glm::vec3>& points;
    const std::vector<glm::vec3>& normals;
    const std::vector<uint8_t>& isWalk;
};

// Pass 1: per voxel 1 where its level neighbours spread over an area (a tread), 2 where they lie along a line
// (a tread with one voxel column free of riser points, or a scan line on a slope), with the line's across
// direction.
void classifyLevelVoxels(const TreadInputs& in, float band, float minSpread, float cosMax, float cosUp,
                         std::vector<uint8_t>& kind, std::vector<glm::vec2>& across) {
    const TreadConfig& cfg = in.cfg;
    const BrickTable& bt = in.grid.bricks;
    const std::vector<glm::vec3>& points = in.points;
    const std::vector<glm::vec3>& normals = in.normals;
    const std::vector<uint8_t>& isWalk = in.isWalk;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, bt.origins.size(), 16), [&](const tbb::blocked_range<size_t>& rb) {
        BrickNeighbours near(bt, REACH);
        for (size_t b = rb.begin(); b < rb.end(); ++b) {
            near.load(int32_t(b));
            const int32_t* own = bt.brickSlots(int32_t(b));
            for (int s = 0; s < BRICK_VOXELS; ++s) {
                const int32_t v = own[s];
                if (v == EMPTY_SLOT || isWalk[size_t(v)]) continue;
                const float nz = normals[size_t(v)].z;
                if (!(nz >= cosUp && nz <= cosMax)) continue; // facing up, but steeper than the slope limit
                const glm::ivec3 l = BrickNeighbours::localOfSlot(s);
                const glm::vec3 p = points[size_t(v)];
                // Moments of the level, up-facing neighbours' horizontal positions (relative to this centroid).
                double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
                bool edge = false;
                for (int dx = -REACH; dx <= REACH; ++dx)
                    for (int dy = -REACH; dy <= REACH; ++dy)
                        for (int dz = -1; dz <= 1; ++dz) {
                            const int32_t u = near.at(l, {dx, dy, dz});
                            if (u == EMPTY_SLOT || normals[size_t(u)].z < cosUp) continue;
                            const glm::vec3 q = points[size_t(u)] - p;
                            if (std::abs(q.z) > band) continue;
                            // A level surface the normals found: this voxel is its edge (a platform's, a landing's),
                            // whose centroid the side below pulls outward, not a tread they missed.
                            if (isWalk[size_t(u)]) edge = true;
                            n += 1;
                            sx += double(q.x), sy += double(q.y);
                            sxx += double(q.x) * double(q.x), syy += double(q.y) * double(q.y),
                                sxy += double(q.x) * double(q.y);
                        }
                if (n < cfg.minPoints) continue;
                const double mx = sx / n, my = sy / n;
                const double cxx = sxx / n - mx * mx, cyy = syy / n - my * my, cxy = sxy / n - mx * my;
                // The smaller eigenvalue of the 2×2 covariance: the spread across the band's widest direction.
                const double half = 0.5 * (cxx + cyy), diff = std::sqrt(0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy);
                const double minor = half - diff;
                // A voxel level with walk points is their edge (a platform's, a landing's; or a sparse tread's
                // nosing, whose other points the scan missed): only the flight's pattern makes it a tread.
                if (!edge && minor >= double(minSpread) * double(minSpread)) {
                    kind[size_t(v)] = 1;
                    continue;
                }
                // The eigenvector of the smaller eigenvalue: across the line.
                glm::dvec2 e = std::abs(cxy) > 1e-12 ? glm::dvec2(minor - cyy, cxy)
                                                     : (cxx <= cyy ? glm::dvec2(1, 0) : glm::dvec2(0, 1));
                const double len = std::sqrt(e.x * e.x + e.y * e.y);
                if (!(len > 0)) continue;
                kind[size_t(v)] = 2;
                across[size_t(v)] = glm::vec2(e / len);
            }
        }
    });
}

// Pass 2: a line is a tread where the flight's pattern repeats around it: a tread (an area of pass 1) one riser
// above on one side and one below on the other, along its across direction, at about one tread's distance each
// (equal within a voxel) and risers equal within cfg.riserTolerance. A slope steeper than the limit has lines at
// every height and no area; a ledge or a single step has no tread on the far side.
// The voxels flagged walk, ascending; `areaCount` of them areas of pass 1.
std::vector<uint32_t> flightTreads(const TreadInputs& in, const std::vector<uint8_t>& kind,
                                   const std::vector<glm::vec2>& across, size_t& areaCount) {
    const TreadConfig& cfg = in.cfg;
    const SparseGrid& grid = in.grid;
    const BrickTable& bt = grid.bricks;
    const std::vector<glm::vec3>& points = in.points;
    const std::vector<uint8_t>& isWalk = in.isWalk;
    const double h = grid.voxelSize;
    const int reachXY = std::max(REACH, int(std::ceil(cfg.maxTread / h)));
    const int reachZ = int(std::ceil(cfg.maxRiser / h)) + 1;
    const float lateral = float(REACH * h);
    const float treadLo = float(0.5 * cfg.minTread), treadHi = float(cfg.maxTread);
    tbb::enumerable_thread_specific<std::vector<uint32_t>> found;
    tbb::enumerable_thread_specific<size_t> areas(0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, bt.origins.size(), 16), [&](const tbb::blocked_range<size_t>& rb) {
        BrickNeighbours near(bt, std::max(reachXY, reachZ));
        std::vector<uint32_t>& out = found.local();
        struct Hit {
            float dz, along;
        };
        std::vector<Hit> up, down;
        for (size_t b = rb.begin(); b < rb.end(); ++b) {
            const int32_t* own = bt.brickSlots(int32_t(b));
            bool loaded = false;
            for (int s = 0; s < BRICK_VOXELS; ++s) {
                const int32_t v = own[s];
                if (v == EMPTY_SLOT || kind[size_t(v)] == 0) continue;
                if (kind[size_t(v)] == 1) {
                    out.push_back(uint32_t(v));
                    ++areas.local();
                    continue;
                }
                if (!loaded) near.load(int32_t(b)), loaded = true;
                const glm::ivec3 l = BrickNeighbours::localOfSlot(s);
                const glm::vec3 p = points[size_t(v)];
                const glm::vec2 a = across[size_t(v)], along(-a.y, a.x);
                up.clear(), down.clear();
                for (int dx = -reachXY; dx <= reachXY; ++dx)
                    for (int dy = -reachXY; dy <= reachXY; ++dy)
                        for (int dz = -reachZ; dz <= reachZ; ++dz) {
                            const int32_t u = near.at(l, {dx, dy, dz});
                            if (u == EMPTY_SLOT) continue;
                            // A tread: an area of pass 1, or walk by its normal (on a flight tilted by the
                            // normals' spheres reaching over a riser).
                            if (kind[size_t(u)] != 1 && !isWalk[size_t(u)]) continue;
                            const glm::vec3 q = points[size_t(u)] - p;
                            const float rise = std::abs(q.z), off = glm::dot(glm::vec2(q), a);
                            if (rise < float(cfg.minRiser) || rise > float(cfg.maxRiser)) continue;
                            if (std::abs(off) < treadLo || std::abs(off) > treadHi) continue;
                            if (std::abs(glm::dot(glm::vec2(q), along)) > lateral) continue;
                            (q.z > 0 ? up : down).push_back({q.z, off});
                        }
                bool flight = false;
                for (const Hit& hu : up) {
                    for (const Hit& hd : down)
                        if (hu.along * hd.along < 0 && std::abs(hu.dz + hd.dz) <= float(cfg.riserTolerance) &&
                            std::abs(std::abs(hu.along) - std::abs(hd.along)) <= float(h)) {
                            flight = true;
                            break;
                        }
                    if (flight) break;
                }
                if (flight) out.push_back(uint32_t(v));
            }
        }
    });
    std::vector<uint32_t> all;
    for (const auto& f : found) all.insert(all.end(), f.begin(), f.end());
    std::sort(all.begin(), all.end());
    areaCount = areas.combine(std::plus<size_t>());
    return all;
}

} // namespace

Result<std::vector<uint32_t>> findLevelTreads(Context& ctx, const TreadConfig& cfg, double maxSlopeDeg,
                                              double normalRadius, const SparseGrid& grid,
                                              const std::vector<glm::vec3>& points,
                                              const std::vector<glm::vec3>& normals,
                                              const std::vector<uint8_t>& isWalk) {
    ScopedTimer timer(ctx, "level treads");
    const size_t nv = grid.voxelCount();
    if (points.size() != nv || normals.size() != nv || isWalk.size() != nv)
        return Error::runtime("level treads: inputs do not match the grid");
    WS_TRY(checkTreadConfig(cfg, maxSlopeDeg));
    if (!cfg.enabled || !(normalRadius > 0.5 * cfg.minTread)) return std::vector<uint32_t>{};
    const float band = float(cfg.band);
    // The level band of a plane inclined by θ is a strip 2·band / tan θ wide, its spread across (standard deviation)
    // that over √12; a tread's level points must spread wider than a plane at the slope limit gives, with a margin.
    const double tanMax = std::tan(maxSlopeDeg * M_PI / 180.0);
    const float minSpread = float(cfg.spreadMargin * 2 * cfg.band / (tanMax * std::sqrt(12.0)));
    const float cosMax = float(std::cos(maxSlopeDeg * M_PI / 180.0));
    const float cosUp = float(std::cos(cfg.maxTiltDeg * M_PI / 180.0));

    const TreadInputs in{cfg, grid, points, normals, isWalk};
    std::vector<uint8_t> kind(nv, 0);
    std::vector<glm::vec2> across(nv, glm::vec2(0.f));
    classifyLevelVoxels(in, band, minSpread, cosMax, cosUp, kind, across);
    size_t areaCount = 0;
    std::vector<uint32_t> all = flightTreads(in, kind, across, areaCount);
    ctx.debug("level treads: " + std::to_string(all.size()) + " voxels flagged walk, " +
              std::to_string(all.size() - areaCount) + " of them lines on a flight (minimum spread " +
              std::to_string(minSpread) + " m)");
    ctx.progress("level treads", 1.0);
    return all;
}

} // namespace host
