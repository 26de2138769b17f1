// Stage "surfaces": union-find over walk voxels joined by voxel adjacency (reach in x/y, one voxel in z) and height
// continuity, with the same brick-level neighbour lookup as the normals; the unions and the gap bridging run in
// parallel on a lock-free union-find whose result does not depend on their order.
#include "model/model_build.h"

#include "core/context.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>

namespace host {

namespace {

// Union-find safe to unite from many threads at once: a root is linked under a smaller root by compare-and-swap, so
// parent[x] ≤ x always holds, no cycle can form, and each component's root is its smallest index whatever the order
// of the unions — the partition and the roots are those of a serial run. find halves the path with relaxed stores
// (each only moves a pointer to an ancestor).
struct UnionFind {
    std::unique_ptr<std::atomic<uint32_t>[]> parent;
    explicit UnionFind(size_t n) : parent(new std::atomic<uint32_t>[n]) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 16), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i < r.end(); ++i) parent[i].store(uint32_t(i), std::memory_order_relaxed);
        });
    }
    uint32_t find(uint32_t x) {
        for (;;) {
            const uint32_t p = parent[x].load(std::memory_order_relaxed);
            if (p == x) return x;
            const uint32_t g = parent[p].load(std::memory_order_relaxed);
            if (g != p) parent[x].store(g, std::memory_order_relaxed);
            x = g;
        }
    }
    void unite(uint32_t a, uint32_t b) {
        for (;;) {
            a = find(a);
            b = find(b);
            if (a == b) return;
            if (a < b) std::swap(a, b); // link the larger root under the smaller: deterministic roots
            uint32_t expected = a;
            if (parent[a].compare_exchange_weak(expected, b, std::memory_order_relaxed)) return;
        }
    }
};

// Whether a brick holds a walk voxel: most bricks (walls, ceilings, furniture) hold none, and then the brick's
// neighbourhood (a hash lookup per brick around it) is not loaded.
bool holdsWalk(const int32_t* own, const std::vector<uint8_t>& isWalk) {
    for (int s = 0; s < BRICK_VOXELS; ++s)
        if (own[s] != EMPTY_SLOT && isWalk[size_t(own[s])]) return true;
    return false;
}

/// Calls fn(v, l, near) for every walk voxel v, in parallel over the bricks that hold one: l is v's cell in its
/// brick, near the brick's neighbourhood within `reach` bricks, loaded once per brick. stop() ends a chunk early.
template <class Stop, class Fn>
void forEachWalkVoxel(const BrickTable& bt, int reach, const std::vector<uint8_t>& isWalk, Stop stop, Fn fn) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, bt.origins.size(), 16), [&](const tbb::blocked_range<size_t>& rb) {
        if (stop()) return;
        BrickNeighbours near(bt, reach);
        for (size_t b = rb.begin(); b < rb.end(); ++b) {
            const int32_t* own = bt.brickSlots(int32_t(b));
            if (!holdsWalk(own, isWalk)) continue;
            near.load(int32_t(b));
            for (int s = 0; s < BRICK_VOXELS; ++s) {
                const int32_t v = own[s];
                if (v == EMPTY_SLOT || !isWalk[size_t(v)]) continue;
                fn(v, BrickNeighbours::localOfSlot(s), near);
            }
        }
    });
}

/// Joins the walk voxels on the two sides of gaps up to cfg.maxGap across (see SurfacesConfig::maxGap). Directions
/// +x, +y, +x+y and +x−y suffice: the union is symmetric and every gap has a side that looks across it in one of them.
/// One pass over the bricks for all four directions: whether the next column holds a walk voxel at this level (most
/// walk voxels: no gap starts there) is read from the brick's neighbourhood, the rare search across a gap by hash
/// lookups. The unions' order does not change the partition (UnionFind).
void bridgeGaps(const SurfacesConfig& cfg, const SparseGrid& grid, const std::vector<glm::vec3>& points,
                const std::vector<uint8_t>& isWalk, const std::vector<glm::vec3>& stations, float maxDz,
                UnionFind& uf) {
    const double h = grid.voxelSize;
    const BrickTable& bt = grid.bricks;
    const int clearUp = std::max(1, int(std::ceil(cfg.bridgeClearHeight / h)));
    static constexpr glm::ivec2 DIRS[4] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
    int reachOf[4], kMaxOf[4];
    bool any = false;
    for (int d = 0; d < 4; ++d) {
        const double stepLength = d < 2 ? h : h * M_SQRT2;
        // A gap of k − 1 empty columns between the sides is (k − 1) steps wide.
        reachOf[d] = int(std::floor(cfg.maxGap / stepLength + 1e-9)) + 1;
        const int blindReach = int(std::floor(2 * cfg.blindRadius / stepLength + 1e-9)) + 1;
        kMaxOf[d] = std::max(reachOf[d], blindReach);
        // The adjacency joins what this direction would.
        if (std::max(reachOf[d], stations.empty() ? 0 : blindReach) <= cfg.reach) reachOf[d] = kMaxOf[d] = 0;
        any = any || reachOf[d] > 0;
    }
    if (!any) return;
    const float blind2 = float(cfg.blindRadius * cfg.blindRadius);
    forEachWalkVoxel(
        bt, 1, isWalk, [] { return false; },
        [&](int32_t v, glm::ivec3 l, const BrickNeighbours& near) {
            const glm::ivec3 c = grid.voxels[size_t(v)];
            const glm::vec3& p = points[size_t(v)];
            auto isLevelWalk = [&](int32_t u) {
                return u != EMPTY_SLOT && isWalk[size_t(u)] && std::abs(points[size_t(u)].z - p.z) <= maxDz;
            };
            int underStation = -1; // not yet known
            for (int d = 0; d < 4; ++d) {
                if (reachOf[d] == 0) continue;
                const glm::ivec2 dir = DIRS[d];
                // A walk voxel in the next column at this level (±1 voxel): no gap starts here.
                if (isLevelWalk(near.at(l, {dir.x, dir.y, -1})) || isLevelWalk(near.at(l, {dir.x, dir.y, 0})) ||
                    isLevelWalk(near.at(l, {dir.x, dir.y, 1})))
                    continue;
                auto columnHolds = [&](int k, int lo, int hi) {
                    for (int z = lo; z <= hi; ++z)
                        if (bt.voxelAt({c.x + k * dir.x, c.y + k * dir.y, c.z + z}) != EMPTY_SLOT) return true;
                    return false;
                };
                // A walk voxel of column k at this level (±1 voxel) and within the height continuity, or -1.
                auto walkAt = [&](int k) {
                    for (int z = -1; z <= 1; ++z) {
                        const int32_t u = bt.voxelAt({c.x + k * dir.x, c.y + k * dir.y, c.z + z});
                        if (isLevelWalk(u)) return u;
                    }
                    return int32_t(-1);
                };
                if (underStation < 0)
                    underStation = std::any_of(stations.begin(), stations.end(), [&](const glm::vec3& st) {
                        const float dx = st.x - p.x, dy = st.y - p.y;
                        return dx * dx + dy * dy < blind2 && st.z - p.z >= 0.3f;
                    });
                const int kMax = underStation ? kMaxOf[d] : reachOf[d];
                // Across columns that are empty at this level or hold only floor the model did not flag walkable
                // (a lattice's sparse cells, a blind spot's few returns); a column with anything above (a wall, a
                // riser, furniture) ends the search.
                for (int k = 1; k <= kMax; ++k) {
                    if (columnHolds(k, 2, clearUp)) break;
                    if (k < 2) continue;
                    if (const int32_t u = walkAt(k); u >= 0) {
                        uf.unite(uint32_t(u), uint32_t(v));
                        break;
                    }
                }
            }
        });
}

} // namespace

Result<SurfaceResult> growWalkSurfaces(Context& ctx, const SurfacesConfig& cfg, const SparseGrid& grid,
                                       const std::vector<glm::vec3>& points, const std::vector<uint8_t>& isWalk,
                                       const std::vector<glm::vec3>& stations) {
    ScopedTimer timer(ctx, "surfaces");
    if (cfg.reach < 1 || cfg.reach > 4) return Error::badInput("surfaces: reach must lie in [1, 4] voxels");
    if (!(cfg.minArea >= 0)) return Error::badInput("surfaces: the minimum area must be ≥ 0 m²");
    if (!(cfg.maxHeightStep >= 0)) return Error::badInput("surfaces: the height step must be ≥ 0 m");
    const double h = grid.voxelSize;
    if (!(cfg.maxGap >= 0 && cfg.maxGap <= 1)) return Error::badInput("surfaces: the bridged gap must lie in [0, 1] m");
    if (!(cfg.bridgeClearHeight > 0)) return Error::badInput("surfaces: the bridge's clear height must be > 0 m");
    // 0.1 mm over the step: a lattice export's centroids lie exactly one voxel apart, which float rounding can push
    // either way.
    const float maxDz = float(cfg.maxHeightStep > 0 ? cfg.maxHeightStep : h) + 1e-4f;
    const size_t nv = grid.voxelCount();
    if (points.size() != nv || isWalk.size() != nv) return Error::runtime("surfaces: inputs do not match the grid");

    // Half of the neighbourhood (offsets after 0 in x, y, z order) suffices for union-find.
    std::vector<glm::ivec3> offsets;
    for (int x = -cfg.reach; x <= cfg.reach; ++x)
        for (int y = -cfg.reach; y <= cfg.reach; ++y)
            for (int z = -1; z <= 1; ++z)
                if (x > 0 || (x == 0 && (y > 0 || (y == 0 && z > 0)))) offsets.emplace_back(x, y, z);

    // The unions in parallel over bricks (UnionFind gives the serial partition and roots).
    UnionFind uf(nv);
    const BrickTable& bt = grid.bricks;
    forEachWalkVoxel(
        bt, cfg.reach, isWalk, [&] { return ctx.isCancelled(); },
        [&](int32_t v, glm::ivec3 l, const BrickNeighbours& near) {
            for (const auto& d : offsets) {
                const int32_t u = near.at(l, d);
                if (u == EMPTY_SLOT || !isWalk[size_t(u)]) continue;
                if (std::abs(points[size_t(u)].z - points[size_t(v)].z) > maxDz) continue;
                uf.unite(uint32_t(u), uint32_t(v));
            }
        });
    if (ctx.isCancelled()) return Error::cancelled();

    if (!(cfg.blindRadius >= 0 && cfg.blindRadius <= 10))
        return Error::badInput("surfaces: the blind radius must lie in [0, 10] m");
    bridgeGaps(cfg, grid, points, isWalk, cfg.blindRadius > 0 ? stations : std::vector<glm::vec3>{}, maxDz, uf);
    if (ctx.isCancelled()) return Error::cancelled();

    // Components: footprint columns, height range, centroid.
    struct Acc {
        std::vector<uint64_t> columns;
        float zMin = 1e30f, zMax = -1e30f;
        glm::dvec3 sum{0.0};
        uint32_t count = 0;
    };
    // The roots first, in parallel: no union runs any more, so find only shortens paths. A root is its component's
    // smallest index, so the serial pass meets it before the component's other voxels and numbers the components in
    // the order of their first voxels, as a serial find in that pass did.
    std::vector<uint32_t> rootOf(nv);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t v = r.begin(); v < r.end(); ++v) rootOf[v] = isWalk[v] ? uf.find(uint32_t(v)) : UINT32_MAX;
    });
    std::vector<int32_t> compOf(nv, -1);
    std::vector<Acc> comps;
    for (size_t v = 0; v < nv; ++v) {
        const uint32_t root = rootOf[v];
        if (root == UINT32_MAX) continue;
        if (root == v) {
            compOf[v] = int32_t(comps.size());
            comps.emplace_back();
        } else {
            compOf[v] = compOf[root];
        }
        Acc& a = comps[size_t(compOf[v])];
        const glm::ivec3 c = grid.voxels[v];
        // A column's voxels of one brick come one after another (slot order: z fastest); its repeats count once.
        const uint64_t column = uint64_t(uint32_t(c.x)) << 32 | uint32_t(c.y);
        if (a.columns.empty() || a.columns.back() != column) a.columns.push_back(column);
        a.zMin = std::min(a.zMin, points[v].z);
        a.zMax = std::max(a.zMax, points[v].z);
        a.sum += glm::dvec3(points[v]);
        ++a.count;
    }
    // The footprints' distinct columns, the components sorted in parallel.
    std::vector<size_t> uniqueColumns(comps.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, comps.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t k = r.begin(); k < r.end(); ++k) {
            auto& cols = comps[k].columns;
            std::sort(cols.begin(), cols.end());
            uniqueColumns[k] = size_t(std::unique(cols.begin(), cols.end()) - cols.begin());
        }
    });
    SurfaceResult out;
    std::vector<std::pair<double, uint32_t>> kept; // (area, component)
    for (uint32_t k = 0; k < comps.size(); ++k) {
        const double area = double(uniqueColumns[k]) * h * h;
        if (area < cfg.minArea) {
            ++out.droppedFragments;
            out.droppedPoints += comps[k].count;
            continue;
        }
        kept.emplace_back(area, k);
    }
    std::sort(kept.begin(), kept.end(),
              [](auto& a, auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
    std::vector<int32_t> idOfComp(comps.size(), -1);
    for (size_t i = 0; i < kept.size(); ++i) {
        const Acc& a = comps[kept[i].second];
        WalkSurface s;
        s.id = int32_t(i);
        s.area = kept[i].first;
        s.zMin = a.zMin;
        s.zMax = a.zMax;
        s.pointCount = a.count;
        s.centroid = glm::vec3(a.sum / double(a.count));
        out.surfaces.push_back(s);
        idOfComp[kept[i].second] = int32_t(i);
    }
    out.surfaceId.resize(nv);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t v = r.begin(); v < r.end(); ++v)
            out.surfaceId[v] = compOf[v] >= 0 ? idOfComp[size_t(compOf[v])] : -1;
    });
    ctx.progress("surfaces", 1.0);
    return out;
}

} // namespace host
