#pragma once
// The sparse voxel grid of a point cloud: which voxels hold points, which points each voxel holds, and a brick table
// (the 8³ leaf nodes of the OpenVDB tree, flattened) for cheap neighbour lookups on the CPU and, later, the GPU.
//
// Voxel phase (fixed and documented because it changes voxel counts by 10–38 % on axis-aligned floors): voxel
// (i, j, k) covers the local box [(i, j, k)·h, (i+1, j+1, k+1)·h), i.e. the grid's corner is the cloud's local origin.
// The readers put that origin on whole metres (the bounding-box centre rounded to 1 m), so the phase does not follow
// small changes of the data, every voxel size that divides 1 m (0.05, 0.04, 0.025 …) has its boundaries on world
// multiples of h, and a cloud moved by whole metres (10^6 m included) gets exactly the same voxels.

#include "core/result.h"
#include "io/point_cloud.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <new>
#include <unordered_map>
#include <utility>
#include <vector>

namespace host {

class Context;

/// Voxel size: an explicit size wins, else the size that gives `density` voxels per m² of surface.
struct GridConfig {
    double voxelSize = 0;  ///< metres; 0 = derive from density. Limits: [0.001, 10] m.
    double density = 1000; ///< target points per m² of surface (> 0); voxel = 1/sqrt(density) m (1000 → 3.16 cm)
};

/// The voxel size the config asks for, or a bad-input error naming --voxel or --density.
Result<double> voxelSizeFor(const GridConfig& cfg);

/// The scan's own point spacing (metres), two ways:
/// - nearest: the median, over `samples` points spread evenly through the cloud, of the distance to the nearest other
///   point (exact duplicates, closer than 1 µm, do not count). A lattice export (one point per 5 cm cell) gives its
///   pitch, 0.05 m; a terrestrial scan the spacing along its scan lines where they lie densest. Exact: every point
///   within the search radius is looked at (a hash of cells, the radius doubled from 2 cm; at most 1 m).
/// - coverage: the median, over the occupied cells of 25 cm (phase 0.37 cell, so floors at round heights are not
///   split by the noise), of 0.25 m / √(points in the cell): the spacing at which half the scanned surface is
///   sampled, where a terrestrial scan's far floors, between rings 10–40 cm apart, show.
/// The spacing the model compares with 1/√density is the larger of the two.
struct PointSpacing {
    double nearest = 0;
    double coverage = 0;
    double spacing() const { return nearest > coverage ? nearest : coverage; }
};

/// Stage "point spacing" (see PointSpacing). Errors: an empty cloud, cancellation.
Result<PointSpacing> estimatePointSpacing(Context& ctx, const PointCloud& cloud, size_t samples = 4096);

constexpr int BRICK_LOG2 = 3; ///< bricks are OpenVDB's 8³ leaf nodes
constexpr int BRICK_DIM = 1 << BRICK_LOG2;
constexpr int BRICK_VOXELS = BRICK_DIM * BRICK_DIM * BRICK_DIM;
constexpr int32_t EMPTY_SLOT = -1;

/// Memory for large tables: `bytes` from malloc, or, from 16 MB up, 2 MB-aligned and advised into transparent huge
/// pages (a 100 MB table is 25,000 page faults in 4 KB pages, costly in a virtual machine). Freed with std::free.
void* allocateTable(size_t bytes);

/// A std::vector allocator whose resize leaves trivial elements uninitialised (the brick table writes every slot as it
/// is built; value-initialising it first was a serial memset of the whole table), in allocateTable's memory.
template <class T> struct TableAllocator {
    using value_type = T;
    TableAllocator() = default;
    template <class U> TableAllocator(const TableAllocator<U>&) noexcept {}
    T* allocate(size_t n) { return static_cast<T*>(allocateTable(n * sizeof(T))); }
    void deallocate(T* p, size_t) noexcept { std::free(p); }
    template <class U> void construct(U* p) noexcept { ::new (static_cast<void*>(p)) U; }
    template <class U, class... A> void construct(U* p, A&&... a) {
        ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
    }
    template <class U> bool operator==(const TableAllocator<U>&) const noexcept { return true; }
};

/// Packed brick coordinate → brick: an open-addressing hash table (linear probing, a power-of-two capacity at most
/// half full, Fibonacci hashing), so a lookup is a multiply and mostly one read of a 16-byte entry. The normals, the
/// surfaces and the treads look bricks up millions of times; std::unordered_map's bucket and node chasing was a tenth
/// of their time.
class BrickIndex {
  public:
    /// Empties the table and sizes it for n keys.
    void reset(size_t n);
    /// Adds a key not yet in the table (keys are below 2^63).
    void insert(uint64_t key, int32_t value);
    /// The value of `key`, or -1.
    int32_t find(uint64_t key) const {
        if (m_entries.empty()) return -1;
        for (size_t s = slotOf(key);; s = (s + 1) & m_mask) {
            const Entry& e = m_entries[s];
            if (e.key == key) return e.value;
            if (e.key == EMPTY) return -1;
        }
    }
    size_t size() const { return m_size; }

  private:
    static constexpr uint64_t EMPTY = ~uint64_t(0);
    struct Entry {
        uint64_t key = EMPTY;
        int32_t value = -1;
    };
    size_t slotOf(uint64_t key) const { return size_t((key * 0x9E3779B97F4A7C15ull) >> m_shift); }
    std::vector<Entry> m_entries;
    size_t m_mask = 0, m_size = 0;
    int m_shift = 63;
};

/// The occupied 8³ bricks: for each, its origin (voxel coordinates, multiples of 8) and 512 slots holding the index of
/// the voxel stored there or EMPTY_SLOT. Slot order is x-major like OpenVDB's leaf: slot = (x·8 + y)·8 + z.
struct BrickTable {
    std::vector<glm::ivec3> origins;
    std::vector<int32_t, TableAllocator<int32_t>> slots; ///< origins.size() × 512
    BrickIndex index;                                    ///< packed brick coordinate → brick

    static int slotOf(glm::ivec3 inBrick) { return (inBrick.x * BRICK_DIM + inBrick.y) * BRICK_DIM + inBrick.z; }
    /// 21 bits per axis (two's complement, masked): below 2^63.
    static uint64_t packBrick(glm::ivec3 b) {
        const uint64_t mask = (uint64_t(1) << 21) - 1;
        return (uint64_t(uint32_t(b.x)) & mask) << 42 | (uint64_t(uint32_t(b.y)) & mask) << 21 |
               (uint64_t(uint32_t(b.z)) & mask);
    }
    /// Brick holding voxel coordinate v (floor division by 8), or -1.
    int32_t findBrick(glm::ivec3 brickCoord) const { return index.find(packBrick(brickCoord)); }
    /// Voxel index at voxel coordinate v, or EMPTY_SLOT. One hash lookup; prefer brick-level loops in hot code.
    int32_t voxelAt(glm::ivec3 v) const;
    const int32_t* brickSlots(int32_t brick) const { return slots.data() + size_t(brick) * BRICK_VOXELS; }
};

/// Leaf-level neighbour lookup: for one brick, the bricks within `reach` voxels are found once (one hash lookup per
/// brick, not per neighbour voxel); then any voxel offset from a voxel of that brick is a table read. Owns its scratch.
class BrickNeighbours {
  public:
    BrickNeighbours(const BrickTable& table, int reachVoxels);
    /// Prepares lookups around brick `brick`.
    void load(int32_t brick);
    /// Voxel index at in-brick coordinate `local` (0..7) plus offset `d` (|d| ≤ reach per axis), or EMPTY_SLOT.
    int32_t at(glm::ivec3 local, glm::ivec3 d) const {
        const glm::ivec3 q = local + d + m_pad;
        const int32_t* s =
            m_near[size_t(((q.x >> BRICK_LOG2) * m_span + (q.y >> BRICK_LOG2)) * m_span + (q.z >> BRICK_LOG2))];
        return s ? s[BrickTable::slotOf(q & (BRICK_DIM - 1))] : EMPTY_SLOT;
    }
    static glm::ivec3 localOfSlot(int s) { return {s >> 6, (s >> 3) & 7, s & 7}; }

  private:
    const BrickTable* m_table;
    int m_nb, m_span, m_pad;
    std::vector<const int32_t*> m_near;
};

/// The grid as the GPU kernels read it ("leaf bricks", see docs/design/grid-layout.md): each brick stored the way an
/// OpenVDB leaf is, as its 512-bit occupancy mask, plus per 32-bit mask word the index of the first voxel in that word
/// (voxels are brick-major and slot-ascending, so a voxel's index is wordBase + the rank of its bit in the word), plus
/// the 27 bricks around it (−1 where absent), looked up once on the host. A neighbour lookup is then two reads of
/// the brick's rows and a popcount: no hashing and no tree descent on the device.
struct BrickLayout {
    std::vector<uint32_t> masks;          ///< 16 words per brick; bit (slot & 31) of word (slot >> 5)
    std::vector<uint32_t> wordBase;       ///< 16 per brick
    std::vector<int32_t> neighbours;      ///< 27 per brick: brick offset (x−1, y−1, z−1) at (x·3 + y)·3 + z
    std::vector<uint32_t> voxelBrickSlot; ///< per voxel: brick << 9 | slot
};
struct SparseGrid;
BrickLayout makeBrickLayout(const SparseGrid& grid);

/// Immutable once built. Voxels are stored brick by brick, slot order inside a brick, so each brick's voxels are a
/// contiguous index range (GPU-friendly and deterministic).
struct SparseGrid {
    double voxelSize = 0;             ///< h, metres
    glm::dvec3 gridOrigin{0.0};       ///< world corner of voxel (0, 0, 0) (= cloudOrigin, see above)
    glm::dvec3 cloudOrigin{0.0};      ///< the cloud's local origin (world); local = world − cloudOrigin
    std::vector<glm::ivec3> voxels;   ///< occupied voxel coordinates
    std::vector<uint32_t> voxelStart; ///< voxels.size() + 1 offsets into pointOrder
    std::vector<uint32_t> pointOrder; ///< cloud point indices grouped by voxel (ascending inside a voxel)
    BrickTable bricks;

    size_t voxelCount() const { return voxels.size(); }
    /// Local offset of the grid corner: voxel of local point p = floor((p + cornerOffset()) / h).
    glm::dvec3 cornerOffset() const { return cloudOrigin - gridOrigin; }
    glm::ivec3 voxelOf(const glm::vec3& local) const;
};

/// Stage "grid": the occupied voxels of the cloud and their brick table (OpenVDB's leaf layout; writeGridVdb builds the
/// OpenVDB tree from it). Errors: an empty cloud, a
/// bad voxel size, a cloud wider than ±2^20 voxels around its origin.
Result<SparseGrid> buildSparseGrid(Context& ctx, const GridConfig& cfg, const PointCloud& cloud);

/// Builds the grid of already known voxel coordinates (voxel i at coords[i]); used when loading a model. The voxel
/// order is the brick order described above; `order` receives, for each stored voxel, its index in `coords`.
Result<SparseGrid> gridFromVoxels(double voxelSize, glm::dvec3 gridOrigin, glm::dvec3 cloudOrigin,
                                  const std::vector<glm::ivec3>& coords, std::vector<uint32_t>* order = nullptr);

/// Writes the grid as a .vdb file (OpenVDB 10, opens in Houdini and Blender): a float grid "density" (1 in occupied
/// voxels) for viewers and an int32 grid "voxel_index" for walkscan, both in the cloud's local frame (metres) with the
/// world origin in the file metadata "walkscan_origin". `pointOfVoxel[i]` is the value stored for voxel i.
Status writeGridVdb(const SparseGrid& grid, const std::vector<int32_t>& pointOfVoxel,
                    const std::filesystem::path& path);

/// Reads the "voxel_index" grid of a .vdb file: pairs of voxel coordinate and stored value, plus the voxel size and
/// grid origin (world) recorded with it.
struct VdbVoxels {
    double voxelSize = 0;
    glm::dvec3 gridOrigin{0.0};
    std::vector<glm::ivec3> coords;
    std::vector<int32_t> values;
};
Result<VdbVoxels> readGridVdb(const std::filesystem::path& path);

} // namespace host
