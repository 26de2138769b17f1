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

/// The walk cells of a face. A column's run of three or more occupied cells one above the other is a face (a riser,
/// the side of a slab, a wall's foot), not a surface: a level surface fills at most two cells of a column. Its cells
/// between the top and the bottom are no walk points, whatever their normal says; its top (the edge of the surface
/// above: a tread's nosing) and its bottom (the last row of the surface below the face) stay walk points only where
/// they lie level with a surface cell in a column beside them (a walk cell in a run of at most two). On a flight whose
/// riser lies on a cell boundary, the columns on both sides hold the riser; the normals or the level-treads stage took
/// some of its cells for level, and they made the tread beside it read as three heights 25 mm apart. 1: no longer a
/// walk point.
std::vector<uint8_t> latticeFaceCells(const SparseGrid& grid, const std::vector<uint8_t>& isWalk) {
    const size_t nv = grid.voxelCount();
    const BrickTable& bt = grid.bricks;
    auto occupied = [&](glm::ivec3 c) { return bt.voxelAt(c) != EMPTY_SLOT; };
    auto runOf = [&](glm::ivec3 c, int dz) {
        int n = 0;
        while (n < 2 && occupied(c + glm::ivec3(0, 0, dz * (n + 1)))) ++n;
        return n;
    };
    std::vector<uint8_t> surface(nv, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t v = r.begin(); v < r.end(); ++v)
            if (isWalk[v]) surface[v] = runOf(grid.voxels[v], 1) + runOf(grid.voxels[v], -1) <= 1;
    });
    std::vector<uint8_t> face(nv, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t v = r.begin(); v < r.end(); ++v) {
            if (!isWalk[v] || surface[v]) continue;
            const glm::ivec3 c = grid.voxels[v];
            const int up = runOf(c, 1), down = runOf(c, -1);
            bool level = false;
            if (up == 0 || down == 0)
                for (int dx = -1; dx <= 1 && !level; ++dx)
                    for (int dy = -1; dy <= 1 && !level; ++dy) {
                        const int32_t u = (dx || dy) ? bt.voxelAt({c.x + dx, c.y + dy, c.z}) : EMPTY_SLOT;
                        level = u != EMPTY_SLOT && surface[size_t(u)] != 0;
                    }
            face[v] = !level;
        }
    });
    return face;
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

/// Level patches: the walk voxels joined through columns side by side (and the cells above and below) whose heights
/// differ by at most half a pitch. A patch whose heights all lie within one pitch is one level surface the lattice
/// cannot resolve further (a tread inside one layer, a floor on a boundary): all its points go to the height most of
/// them have. The per-column rules above see a few columns each, and on a flight the cells a riser on a boundary
/// leaves in the columns on both sides of it (taken for level by the normals or the level-treads stage) put a tread's
/// front columns on its lower face and the columns next to the riser above on its upper face: the tread read as three
/// heights 25 mm apart, under the sole of one foot. A patch spreading over more than a pitch (a ramp, a floor joined
/// to a step of more than a pitch) is left as the rules put it. Returns the voxels moved and their new heights.
std::vector<std::pair<uint32_t, float>> latticeLevelPatches(const SparseGrid& grid, const std::vector<uint8_t>& walk,
                                                            std::vector<float>& height) {
    const size_t nv = grid.voxelCount();
    const double h = grid.voxelSize;
    const BrickTable& bt = grid.bricks;
    std::vector<uint32_t> parent(nv);
    for (size_t v = 0; v < nv; ++v) parent[v] = uint32_t(v);
    auto find = [&](uint32_t v) {
        while (parent[v] != v) v = parent[v] = parent[parent[v]];
        return v;
    };
    const float join = float(0.5 * h + 1e-4);
    for (size_t v = 0; v < nv; ++v) {
        if (!walk[v]) continue;
        const glm::ivec3 c = grid.voxels[v];
        // The 13 neighbours after it in (z, y, x) order: each pair of neighbours is looked at once.
        for (int dz = 0; dz <= 1; ++dz)
            for (int dy = dz ? -1 : 0; dy <= 1; ++dy)
                for (int dx = (dz || dy) ? -1 : 1; dx <= 1; ++dx) {
                    const int32_t u = bt.voxelAt(c + glm::ivec3(dx, dy, dz));
                    if (u == EMPTY_SLOT || !walk[size_t(u)]) continue;
                    if (std::abs(height[size_t(u)] - height[v]) > join) continue;
                    const uint32_t a = find(uint32_t(v)), b = find(uint32_t(u));
                    if (a != b) parent[std::max(a, b)] = std::min(a, b);
                }
    }
    // Per patch: its lowest and highest height and how many points sit at each half pitch.
    struct Patch {
        float lo = INFINITY, hi = -INFINITY;
        std::vector<std::pair<long, uint32_t>> counts; // (height in half pitches, points)
    };
    std::vector<int32_t> patchOf(nv, -1);
    std::vector<Patch> patches;
    const double half = 0.5 * h;
    for (size_t v = 0; v < nv; ++v) {
        if (!walk[v]) continue;
        const uint32_t r = find(uint32_t(v));
        if (patchOf[r] < 0) {
            patchOf[r] = int32_t(patches.size());
            patches.emplace_back();
        }
        patchOf[v] = patchOf[r];
        Patch& p = patches[size_t(patchOf[v])];
        p.lo = std::min(p.lo, height[v]);
        p.hi = std::max(p.hi, height[v]);
        const long key = std::lround(double(height[v]) / half);
        auto it = std::find_if(p.counts.begin(), p.counts.end(), [&](const auto& kc) { return kc.first == key; });
        if (it == p.counts.end())
            p.counts.push_back({key, 1});
        else
            ++it->second;
    }
    std::vector<float> target(patches.size(), NAN);
    for (size_t i = 0; i < patches.size(); ++i) {
        const Patch& p = patches[i];
        if (p.counts.size() < 2 || double(p.hi - p.lo) > h + 1e-4) continue;
        const auto best = std::max_element(p.counts.begin(), p.counts.end(), [](const auto& a, const auto& b) {
            return a.second < b.second || (a.second == b.second && a.first > b.first);
        });
        target[i] = float(double(best->first) * half);
    }
    std::vector<std::pair<uint32_t, float>> moved;
    for (size_t v = 0; v < nv; ++v) {
        if (!walk[v] || std::isnan(target[size_t(patchOf[v])])) continue;
        const float t = target[size_t(patchOf[v])];
        if (std::abs(t - height[v]) > 1e-5f) {
            height[v] = t;
            moved.push_back({uint32_t(v), t});
        }
    }
    return moved;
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
    std::vector<uint8_t> isWalk = latticeEdgeWalk(cfg, grid, normals, modelWalk);

    // 2b. Faces (latticeFaceCells): the walk cells inside a column's run of three or more occupied cells.
    const std::vector<uint8_t> face = latticeFaceCells(grid, isWalk);
    std::vector<uint8_t> faceCell(nv, 0);
    for (size_t v = 0; v < nv; ++v)
        if (face[v]) {
            isWalk[v] = 0;
            faceCell[v] = modelWalk[v];
        }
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
    std::vector<float> z = latticeSurfaceHeights(cfg, grid, role);
    const size_t onFace = size_t(std::count_if(z.begin(), z.end(), [](float f) { return !std::isnan(f); }));

    // 5. Each level patch at one height (latticeLevelPatches).
    std::vector<uint8_t> walkLeft(nv, 0);
    std::vector<float> height(nv, 0.f);
    for (size_t v = 0; v < nv; ++v) {
        walkLeft[v] = isWalk[v] && !stacked[v];
        height[v] = std::isnan(z[v]) ? points[v].z : z[v];
    }
    const auto levelled = latticeLevelPatches(grid, walkLeft, height);
    for (const auto& [v, hz] : levelled) z[v] = hz;
    for (size_t v = 0; v < nv; ++v) {
        if (!std::isnan(z[v])) out.heights.push_back({uint32_t(v), z[v]});
        if (stacked[v] || faceCell[v]) out.stacked.push_back(uint32_t(v));
    }
    out.levelled = levelled.size();
    char line[400];
    std::snprintf(line, sizeof line,
                  "lattice scan (pitch %.3f m): %zu of %zu walk points put on the boundary between two occupied "
                  "layers, %zu edge cells made walk points, %zu cells of stacks no longer, %zu points put at their "
                  "level patch's height",
                  h, onFace, size_t(std::count_if(isWalk.begin(), isWalk.end(), [](uint8_t w) { return w; })),
                  out.edges.size(), out.stacked.size(), out.levelled);
    ctx.info(line);
    return out;
}

} // namespace host
