// Stage "surfaces": union-find over walk voxels joined by voxel adjacency (reach in x/y, one voxel in z) and height
// continuity, read brick by brick over the bricks that hold a walk voxel (their walk masks found once from the walk
// voxels); the unions and the gap bridging run in parallel on a lock-free union-find whose result does not depend on
// their order, and the components are numbered in one pass over its parents.
#include "model/model_build.h"

#include "core/context.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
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

/// The bricks that hold a walk voxel (most bricks, walls, ceilings and furniture, hold none) and, per such brick, its
/// walk voxels' slots as a 512-bit mask (word x, bit y·8 + z: the slot order). Found from the walk voxels alone, in
/// one ascending pass: voxels are stored brick by brick, so a brick's walk voxels come one after another and a brick
/// is looked up once; the bricks' slot tables (2 KB per brick) are not read.
struct WalkBricks {
    using Mask = std::array<uint64_t, BRICK_VOXELS / 64>;
    std::vector<int32_t> bricks;  ///< ascending
    std::vector<Mask> masks;      ///< per entry of `bricks`
    std::vector<int32_t> entryOf; ///< per brick of the table: its entry in `bricks`, or -1

    WalkBricks(const SparseGrid& grid, const std::vector<uint8_t>& isWalk) : entryOf(grid.bricks.origins.size(), -1) {
        glm::ivec3 last(0);
        for (size_t v = 0; v < isWalk.size(); ++v) {
            if (!isWalk[v]) continue;
            const glm::ivec3 c = grid.voxels[v];
            const glm::ivec3 bc = c >> BRICK_LOG2;
            if (bricks.empty() || bc != last) {
                const int32_t b = grid.bricks.findBrick(bc);
                entryOf[size_t(b)] = int32_t(bricks.size());
                bricks.push_back(b);
                masks.emplace_back();
                last = bc;
            }
            const int s = BrickTable::slotOf(c & (BRICK_DIM - 1));
            masks.back()[size_t(s >> 6)] |= uint64_t(1) << (s & 63);
        }
    }
};

/// The 3³ bricks around one brick (a reach of up to 8 voxels), with their walk masks: whether a neighbour is a walk
/// voxel is a bit of a mask (27 masks, 1.7 KB), its index a read of its brick's slots.
class WalkNeighbours {
  public:
    WalkNeighbours(const BrickTable& bt, const WalkBricks& wb) : m_bt(bt), m_wb(wb) {}
    void load(int32_t brick) {
        const glm::ivec3 bc = m_bt.origins[size_t(brick)] >> BRICK_LOG2;
        for (int x = 0; x < 3; ++x)
            for (int y = 0; y < 3; ++y)
                for (int z = 0; z < 3; ++z) {
                    const size_t i = size_t((x * 3 + y) * 3 + z);
                    const int32_t k = m_bt.findBrick(bc + glm::ivec3(x - 1, y - 1, z - 1));
                    const int32_t e = k < 0 ? -1 : m_wb.entryOf[size_t(k)];
                    m_slots[i] = k < 0 ? nullptr : m_bt.brickSlots(k);
                    m_walk[i] = e < 0 ? &NO_WALK : &m_wb.masks[size_t(e)];
                }
    }
    /// Voxel index at in-brick coordinate `local` (0..7) plus offset `d` (|d| ≤ 8 per axis), or EMPTY_SLOT.
    int32_t at(glm::ivec3 local, glm::ivec3 d) const {
        const glm::ivec3 q = local + d + BRICK_DIM;
        const int32_t* s = m_slots[brickOf(q)];
        return s ? s[BrickTable::slotOf(q & (BRICK_DIM - 1))] : EMPTY_SLOT;
    }
    /// Whether that voxel exists and is a walk voxel.
    bool isWalk(glm::ivec3 local, glm::ivec3 d) const {
        const glm::ivec3 q = local + d + BRICK_DIM;
        const int s = BrickTable::slotOf(q & (BRICK_DIM - 1));
        return ((*m_walk[brickOf(q)])[size_t(s >> 6)] >> (s & 63)) & 1;
    }

  private:
    static size_t brickOf(glm::ivec3 q) {
        return size_t(((q.x >> BRICK_LOG2) * 3 + (q.y >> BRICK_LOG2)) * 3 + (q.z >> BRICK_LOG2));
    }
    static constexpr WalkBricks::Mask NO_WALK{};
    const BrickTable& m_bt;
    const WalkBricks& m_wb;
    const int32_t* m_slots[27] = {};
    const WalkBricks::Mask* m_walk[27] = {};
};

/// Calls fn(v, l, near) for every walk voxel v, in parallel over the bricks that hold one: l is v's cell in its
/// brick, near the brick's neighbourhood, loaded once per brick. stop() ends a chunk early.
template <class Stop, class Fn> void forEachWalkVoxel(const BrickTable& bt, const WalkBricks& wb, Stop stop, Fn fn) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, wb.bricks.size(), 4), [&](const tbb::blocked_range<size_t>& rb) {
        if (stop()) return;
        WalkNeighbours near(bt, wb);
        for (size_t e = rb.begin(); e < rb.end(); ++e) {
            const int32_t b = wb.bricks[e];
            const int32_t* own = bt.brickSlots(b);
            near.load(b);
            for (size_t w = 0; w < wb.masks[e].size(); ++w)
                for (uint64_t bits = wb.masks[e][w]; bits != 0; bits &= bits - 1) {
                    const int s = int(w * 64) + std::countr_zero(bits);
                    fn(own[s], BrickNeighbours::localOfSlot(s), near);
                }
        }
    });
}

/// Voxel look-ups brick by brick for the search across a gap: it steps through a brick's columns (eight along x or y)
/// and reads up to 18 voxels of each, a few z-bricks high, so the bricks last found are kept (one per z-brick, the
/// search's at most four z-bricks distinct modulo 4), a voxel is a slot read and a column's run of voxels in one brick
/// consecutive slots (slot order: z fastest), not a hash lookup each.
class ColumnProbe {
  public:
    explicit ColumnProbe(const BrickTable& bt) : m_bt(bt) {}
    /// Voxel index at voxel coordinate v, or EMPTY_SLOT (as BrickTable::voxelAt).
    int32_t at(glm::ivec3 v) {
        const int32_t* s = brick(v >> BRICK_LOG2);
        return s ? s[BrickTable::slotOf(v & (BRICK_DIM - 1))] : EMPTY_SLOT;
    }
    /// Whether column (x, y) holds a voxel at a height in [z0, z1].
    bool holds(int x, int y, int z0, int z1) {
        for (int z = z0; z <= z1;) {
            const int zEnd = std::min(z1, z | (BRICK_DIM - 1)); // the last z of this brick in the range
            if (const int32_t* s = brick(glm::ivec3(x, y, z) >> BRICK_LOG2)) {
                const int32_t* column = s + BrickTable::slotOf({x & (BRICK_DIM - 1), y & (BRICK_DIM - 1), 0});
                for (int q = z & (BRICK_DIM - 1); q <= (zEnd & (BRICK_DIM - 1)); ++q)
                    if (column[q] != EMPTY_SLOT) return true;
            }
            z = zEnd + 1;
        }
        return false;
    }

  private:
    const int32_t* brick(glm::ivec3 bc) {
        Entry& e = m_cache[size_t(bc.z & 3)];
        if (!e.valid || e.coord != bc) {
            const int32_t b = m_bt.findBrick(bc);
            e = {bc, b < 0 ? nullptr : m_bt.brickSlots(b), true};
        }
        return e.slots;
    }
    struct Entry {
        glm::ivec3 coord{0};
        const int32_t* slots = nullptr;
        bool valid = false;
    };
    const BrickTable& m_bt;
    Entry m_cache[4];
};

/// Joins the walk voxels on the two sides of gaps up to cfg.maxGap across (see SurfacesConfig::maxGap). Directions
/// +x, +y, +x+y and +x−y suffice: the union is symmetric and every gap has a side that looks across it in one of them.
/// One pass over the walk bricks for all four directions: whether the next column holds a walk voxel at this level
/// (most walk voxels: no gap starts there) is read from the brick's neighbourhood and walk masks, the search across a
/// gap through a ColumnProbe. The unions' order does not change the partition (UnionFind).
void bridgeGaps(const SurfacesConfig& cfg, const SparseGrid& grid, const WalkBricks& wb,
                const std::vector<glm::vec3>& points, const std::vector<uint8_t>& isWalk,
                const std::vector<glm::vec3>& stations, float maxDz, UnionFind& uf) {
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
        bt, wb, [] { return false; },
        [&](int32_t v, glm::ivec3 l, const WalkNeighbours& near) {
            const glm::ivec3 c = grid.voxels[size_t(v)];
            const glm::vec3& p = points[size_t(v)];
            auto isLevelWalk = [&](int32_t u) {
                return u != EMPTY_SLOT && isWalk[size_t(u)] && std::abs(points[size_t(u)].z - p.z) <= maxDz;
            };
            int underStation = -1; // not yet known
            ColumnProbe probe(bt);
            for (int d = 0; d < 4; ++d) {
                if (reachOf[d] == 0) continue;
                const glm::ivec2 dir = DIRS[d];
                // A walk voxel in the next column at this level (±1 voxel): no gap starts here.
                bool levelNext = false;
                for (int z = -1; z <= 1 && !levelNext; ++z)
                    levelNext = near.isWalk(l, {dir.x, dir.y, z}) && isLevelWalk(near.at(l, {dir.x, dir.y, z}));
                if (levelNext) continue;
                auto columnHolds = [&](int k, int lo, int hi) {
                    return probe.holds(c.x + k * dir.x, c.y + k * dir.y, c.z + lo, c.z + hi);
                };
                // A walk voxel of column k at this level (±1 voxel) and within the height continuity, or -1.
                auto walkAt = [&](int k) {
                    for (int z = -1; z <= 1; ++z) {
                        const int32_t u = probe.at({c.x + k * dir.x, c.y + k * dir.y, c.z + z});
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
    const WalkBricks walkBricks(grid, isWalk);
    forEachWalkVoxel(
        bt, walkBricks, [&] { return ctx.isCancelled(); },
        [&](int32_t v, glm::ivec3 l, const WalkNeighbours& near) {
            const float z = points[size_t(v)].z;
            for (const auto& d : offsets) {
                if (!near.isWalk(l, d)) continue;
                const int32_t u = near.at(l, d);
                if (std::abs(points[size_t(u)].z - z) > maxDz) continue;
                uf.unite(uint32_t(u), uint32_t(v));
            }
        });
    if (ctx.isCancelled()) return Error::cancelled();

    if (!(cfg.blindRadius >= 0 && cfg.blindRadius <= 10))
        return Error::badInput("surfaces: the blind radius must lie in [0, 10] m");
    bridgeGaps(cfg, grid, walkBricks, points, isWalk, cfg.blindRadius > 0 ? stations : std::vector<glm::vec3>{}, maxDz,
               uf);
    if (ctx.isCancelled()) return Error::cancelled();

    // Components: footprint columns, height range, centroid.
    struct Acc {
        std::vector<uint64_t> columns;
        float zMin = 1e30f, zMax = -1e30f;
        glm::dvec3 sum{0.0};
        uint32_t count = 0;
    };
    // Numbered in one ascending pass over the voxels, without a find: a voxel's parent is a smaller index of its
    // component (parent[x] ≤ x) and a root its component's smallest, so the pass meets the root first, numbering the
    // components in the order of their first voxels, and any other voxel after its parent, whose number it copies.
    // The parents are overwritten with the numbers (each read before its voxel's number is written).
    std::atomic<uint32_t>* compOf = uf.parent.get();
    std::vector<Acc> comps;
    for (size_t v = 0; v < nv; ++v) {
        if (!isWalk[v]) continue;
        const uint32_t p = compOf[v].load(std::memory_order_relaxed);
        if (p == v) {
            compOf[v].store(uint32_t(comps.size()), std::memory_order_relaxed);
            comps.emplace_back();
        } else {
            compOf[v].store(compOf[p].load(std::memory_order_relaxed), std::memory_order_relaxed);
        }
        Acc& a = comps[compOf[v].load(std::memory_order_relaxed)];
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
            out.surfaceId[v] = isWalk[v] ? idOfComp[compOf[v].load(std::memory_order_relaxed)] : -1;
    });
    ctx.progress("surfaces", 1.0);
    return out;
}

} // namespace host
