// Stage "lattice heights": a scan exported as an occupancy lattice (one point on the centre of each occupied cell, as
// OctoMap and many SLAM tools write it) read at a voxel equal to its pitch keeps one point per voxel, on the voxel's
// centre. A floor that lies on a cell boundary then occupies the cells on both sides of it: its walk points take two
// heights one pitch apart, interleaved, which reads as a field of 2.5 cm steps (at 5 cm) or as slopes to anything that
// fits the terrain under a foot. The floor is the boundary between the two layers; the walk points are put on it.
#include "model/model_build.h"

#include "core/context.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace host {

namespace {

enum Role : uint8_t { NONE = 0, SINGLE = 1, PAIR_BOTTOM = 2, PAIR_TOP = 3 };

Status checkLatticeConfig(const LatticeConfig& cfg) {
    if (!(cfg.centreTolerance > 0 && cfg.centreTolerance < 0.5))
        return Error::badInput("lattice heights: the centre tolerance must lie in (0, 0.5) voxels");
    if (!(cfg.minFraction > 0.5 && cfg.minFraction <= 1))
        return Error::badInput("lattice heights: the lattice fraction must lie in (0.5, 1]");
    if (!(cfg.reach >= 1 && cfg.reach <= 4))
        return Error::badInput("lattice heights: the reach must lie in [1, 4] columns");
    if (!(cfg.maxEdgeTiltDeg > 0 && cfg.maxEdgeTiltDeg < 90))
        return Error::badInput("lattice heights: the edge tilt limit must lie in (0, 90) degrees");
    return Ok{};
}

/// Whether the grid's points sit on their voxels' centres (a lattice read at its own pitch). Centroids of raw points
/// almost never sit within a hundredth of a voxel of the centre on all three axes; a lattice's sit there (to float
/// rounding) in every voxel.
bool onLattice(const LatticeConfig& cfg, const SparseGrid& grid, const std::vector<glm::vec3>& points) {
    const size_t nv = grid.voxelCount();
    const double h = grid.voxelSize;
    const glm::dvec3 corner = grid.cornerOffset();
    const double tol = cfg.centreTolerance * h;
    size_t onCentre = 0;
    for (size_t v = 0; v < nv; ++v) {
        const glm::dvec3 d = glm::dvec3(points[v]) - ((glm::dvec3(grid.voxels[v]) + 0.5) * h - corner);
        if (std::abs(d.x) <= tol && std::abs(d.y) <= tol && std::abs(d.z) <= tol) ++onCentre;
    }
    return double(onCentre) >= cfg.minFraction * double(nv);
}

/// The walk flags with each surface's edge cells added.
std::vector<uint8_t> latticeEdgeWalk(const LatticeConfig& cfg, const SparseGrid& grid,
                                     const std::vector<glm::vec3>& normals, const std::vector<uint8_t>& modelWalk) {
    // A surface's edge cell on a lattice also holds what stands below the edge (a riser under a nosing, the
    // side of a slab), so its normal tilts past the slope limit even where the cell is the top of its column: a tread
    // split by a boundary loses its front row and no longer meets the tread below. A top cell that faces up and lies
    // level with a walk cell in a column beside it is that surface's edge, and walks.
    const BrickTable& bt = grid.bricks;
    const float cosUp = float(std::cos(cfg.maxEdgeTiltDeg * M_PI / 180.0));
    const size_t nv = grid.voxelCount();
    std::vector<uint8_t> isWalk = modelWalk;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t v = r.begin(); v < r.end(); ++v) {
            if (modelWalk[v] || !(normals[v].z >= cosUp)) continue;
            const glm::ivec3 c = grid.voxels[v];
            if (bt.voxelAt(c + glm::ivec3(0, 0, 1)) != EMPTY_SLOT) continue;
            bool level = false;
            for (int dx = -1; dx <= 1 && !level; ++dx)
                for (int dy = -1; dy <= 1 && !level; ++dy) {
                    const int32_t u = (dx || dy) ? bt.voxelAt({c.x + dx, c.y + dy, c.z}) : EMPTY_SLOT;
                    level = u != EMPTY_SLOT && modelWalk[size_t(u)] != 0;
                }
            if (level) isWalk[v] = 1;
        }
    });
    return isWalk;
}

/// The height each walk voxel is put at (NaN: it keeps its centre).
std::vector<float> latticeSurfaceHeights(const LatticeConfig& cfg, const SparseGrid& grid,
                                         const std::vector<uint8_t>& role) {
    const size_t nv = grid.voxelCount();
    const double h = grid.voxelSize;
    const glm::dvec3 corner = grid.cornerOffset();
    const BrickTable& bt = grid.bricks;
    auto centre = [&](size_t v) { return (glm::dvec3(grid.voxels[v]) + 0.5) * h - corner; };
    // A pair's two points go to the face between its cells. A single walk voxel (a column where the
    // scan filled only one of the two cells) goes to the face between its level k and the level beside it where the
    // walk cells within cfg.reach columns show that floor on one side only and in number, at least half the singles
    // at its own level: single cells one level up (a floor sampled so sparsely that each column filled one cell, the
    // upper or the lower) or pairs on the face above (a floor whose columns hold both cells but for a few). A riser's
    // cell or a nosing's pair beside a tread is too few to move it. A pair one level up or down ({k+1, k+2},
    // {k-2, k-1}) is another surface: a small step, a slope; then, as with evidence on both sides, the single keeps
    // its centre (a tread inside one layer: its height is known to half a pitch).
    const int reach = cfg.reach;
    auto roleAt = [&](glm::ivec3 c) {
        const int32_t u = bt.voxelAt(c);
        return u == EMPTY_SLOT ? NONE : Role(role[size_t(u)]);
    };
    std::vector<float> z(nv, NAN);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t v = r.begin(); v < r.end(); ++v) {
            const double cz = centre(v).z;
            if (role[v] == PAIR_BOTTOM)
                z[v] = float(cz + 0.5 * h);
            else if (role[v] == PAIR_TOP)
                z[v] = float(cz - 0.5 * h);
            else if (role[v] == SINGLE) {
                const glm::ivec3 c = grid.voxels[v];
                int upSingles = 0, downSingles = 0, upPairs = 0, downPairs = 0, same = 0, other = 0;
                for (int dx = -reach; dx <= reach; ++dx)
                    for (int dy = -reach; dy <= reach; ++dy) {
                        const glm::ivec3 q{c.x + dx, c.y + dy, c.z};
                        const Role at = roleAt(q), up = roleAt(q + glm::ivec3(0, 0, 1)),
                                   down = roleAt(q + glm::ivec3(0, 0, -1));
                        same += at == SINGLE;
                        upPairs += at == PAIR_BOTTOM;
                        downPairs += at == PAIR_TOP;
                        upSingles += up == SINGLE;
                        downSingles += down == SINGLE;
                        other += up == PAIR_BOTTOM || down == PAIR_TOP;
                    }
                const bool above = upSingles + upPairs > 0 && 2 * (upSingles + upPairs) >= same;
                const bool below = downSingles + downPairs > 0 && 2 * (downSingles + downPairs) >= same;
                if (other == 0 && above && !below)
                    z[v] = float(cz + 0.5 * h);
                else if (other == 0 && below && !above)
                    z[v] = float(cz - 0.5 * h);
            }
        }
    });
    return z;
}

} // namespace

Result<LatticeHeights> levelLatticeWalkSurfaces(Context& ctx, const LatticeConfig& cfg, const SparseGrid& grid,
                                                const std::vector<glm::vec3>& points,
                                                const std::vector<glm::vec3>& normals,
                                                const std::vector<uint8_t>& modelWalk) {
    ScopedTimer timer(ctx, "lattice heights");
    const size_t nv = grid.voxelCount();
    if (points.size() != nv || normals.size() != nv || modelWalk.size() != nv)
        return Error::runtime("lattice heights: inputs do not match the grid");
    if (auto ok = checkLatticeConfig(cfg); !ok) return ok.error();
    LatticeHeights out;
    if (!cfg.enabled || nv == 0) return out;
    const double h = grid.voxelSize;

    // 1. Is it a lattice (onLattice)?
    if (!onLattice(cfg, grid, points)) return out;
    out.pitch = h;

    // 2. Edges (latticeEdgeWalk).
    const BrickTable& bt = grid.bricks;
    const std::vector<uint8_t> isWalk = latticeEdgeWalk(cfg, grid, normals, modelWalk);
    for (size_t v = 0; v < nv; ++v)
        if (isWalk[v] && !modelWalk[v]) out.edges.push_back(uint32_t(v));

    // 3. Each walk voxel's role in its column: a run of exactly two walk voxels one above the other is one level
    // surface split by the boundary between them; a run of three or more (a nosing, a steep edge) is left as it is.
    auto walkAt = [&](glm::ivec3 c) {
        const int32_t u = bt.voxelAt(c);
        return u != EMPTY_SLOT && isWalk[size_t(u)] != 0;
    };
    // A surface fills at most two cells of a column (its noise is far below a pitch); a run of three or more walk
    // cells is a face the normals or the level-treads stage took for level (a riser on a boundary, whose cells lie in
    // the columns on both sides of it): its top cell is the edge of the surface above it, the others are no walk
    // points.
    auto runBelow = [&](glm::ivec3 c) {
        int n = 0;
        while (n < 3 && walkAt(c - glm::ivec3(0, 0, n + 1))) ++n;
        return n;
    };
    std::vector<uint8_t> role(nv, NONE), stacked(nv, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t v = r.begin(); v < r.end(); ++v) {
            if (!isWalk[v]) continue;
            const glm::ivec3 c = grid.voxels[v];
            const bool up = walkAt(c + glm::ivec3(0, 0, 1)), down = walkAt(c + glm::ivec3(0, 0, -1));
            const int below = runBelow(c), above = up ? (walkAt(c + glm::ivec3(0, 0, 2)) ? 2 : 1) : 0;
            if (below + above >= 2) {
                if (up)
                    stacked[v] = 1;
                else
                    role[v] = SINGLE;
            } else if (!up && !down)
                role[v] = SINGLE;
            else if (up && !down && !walkAt(c + glm::ivec3(0, 0, 2)))
                role[v] = PAIR_BOTTOM;
            else if (down && !up && !walkAt(c + glm::ivec3(0, 0, -2)))
                role[v] = PAIR_TOP;
        }
    });

    // 4. The heights (latticeSurfaceHeights).
    const std::vector<float> z = latticeSurfaceHeights(cfg, grid, role);
    for (size_t v = 0; v < nv; ++v) {
        if (!std::isnan(z[v])) out.heights.push_back({uint32_t(v), z[v]});
        if (stacked[v]) out.stacked.push_back(uint32_t(v));
    }
    char line[300];
    std::snprintf(line, sizeof line,
                  "lattice scan (pitch %.3f m): %zu of %zu walk points put on the boundary between two occupied "
                  "layers, %zu edge cells made walk points, %zu cells of stacks no longer",
                  h, out.heights.size(),
                  size_t(std::count_if(isWalk.begin(), isWalk.end(), [](uint8_t w) { return w; })), out.edges.size(),
                  out.stacked.size());
    ctx.info(line);
    return out;
}

} // namespace host
