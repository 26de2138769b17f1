#pragma once
// Internal to host/model: how stage "normals" (normals.cpp, and its eight-voxel form in normals_lanes_*.cpp) finds a
// voxel's neighbours. A sphere of offsets is a set of chords along z, one per (dx, dy); each brick's neighbourhood is
// loaded once as 24-bit occupancy words of its rows (RowNeighbours), so a voxel's neighbours on a chord are a shift and
// a mask of one word and each set bit is an occupied neighbour: the empty offsets (two thirds of the sphere on a
// surface, nine tenths of the wide one) cost nothing, and no branch tests them.

#include "model/normals_fit.h"

#include "core/context.h"

#include <tbb/parallel_for.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <vector>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define WALKSCAN_NORMALS_AVX2 1
#else
#define WALKSCAN_NORMALS_AVX2 0
#endif

namespace host::normals_detail {

/// One part of the offset list as chords along z: for each (dx, dy) of the part, in the list's order, the bit set of
/// its dz (bit dz + 8). The offsets of a part are x-major, so visiting each chord's bits in ascending order visits the
/// part in the list's order.
struct Chord {
    int dx, dy;
    uint32_t dzBits;
};

/// The chords of offsets[k0, k1).
std::vector<Chord> chordsOf(const std::vector<glm::ivec3>& offsets, size_t k0, size_t k1);

/// Per brick, what RowNeighbours reads, built once for both steps: its occupancy as 64 rows of 8 bits (byte x·8 + y,
/// bit z: the slot order's rows), its 27 neighbour bricks (index (x·3 + y)·3 + z for the brick offset
/// (x − 1, y − 1, z − 1); −1 where none), so that loading a brick's rows costs no hash lookup, and its voxel indices
/// packed in slot order: the voxel at bit z of row `row` is packed[rowStart[brick · 64 + row] + (the row's set bits
/// below z)]. The packed table is 4 bytes a voxel where the slots are 2 KB a brick, mostly empty on a surface: reading
/// a neighbour's index was the stall of loading a brick's neighbourhood.
struct BrickRows {
    /// Every entry of the four tables is written by the constructor, so they are left uninitialised until then
    /// (TableAllocator): zero-filling them first was a serial memset ahead of the parallel fill, 6 % of the stage's
    /// samples on the 7M office.
    template <class T> using Table = std::vector<T, TableAllocator<T>>;
    explicit BrickRows(const BrickTable& bt);
    const BrickTable* table;
    Table<uint8_t> masks;
    Table<int32_t> near;
    Table<int32_t> rowStart, packed;
    const uint8_t* masksOf(int32_t brick) const { return &masks[size_t(brick) * 64]; }
};

/// The neighbourhood of one brick as rows along z: for every (x, y) within `pad` voxels of the brick (pad ≤ 8), a
/// 24-bit occupancy word for z in [−8, 16) (bit z + 8) and, per 8-voxel piece of the row, where its packed voxel
/// indices start (BrickRows::packed).
/// A voxel's neighbours on a chord are then one shift and one mask of its row word, and each set bit one read: no
/// lookup of an empty offset, no hashing. Owns its scratch (one per thread).
class RowNeighbours {
  public:
    RowNeighbours(const BrickRows& rows, int pad)
        : m_src(&rows), m_pad(pad), m_span(BRICK_DIM + 2 * pad), m_bits(size_t(m_span * m_span)),
          m_rows(size_t(m_span * m_span) * 3) {}

    void load(int32_t brick) {
        const int32_t* near = &m_src->near[size_t(brick) * 27];
        for (int tx = 0; tx < m_span; ++tx)
            for (int ty = 0; ty < m_span; ++ty) {
                const int x = tx - m_pad + BRICK_DIM, y = ty - m_pad + BRICK_DIM; // in [0, 24)
                const int row = (x & 7) * 8 + (y & 7);
                const size_t r = size_t(tx * m_span + ty);
                uint32_t bits = 0;
                for (int z = 0; z < 3; ++z) {
                    const int32_t k = near[((x >> 3) * 3 + (y >> 3)) * 3 + z];
                    if (k < 0) {
                        m_rows[r * 3 + size_t(z)] = nullptr; // its bits are 0: never read
                        continue;
                    }
                    bits |= uint32_t(m_src->masks[size_t(k) * 64 + size_t(row)]) << (8 * z);
                    m_rows[r * 3 + size_t(z)] = m_src->packed.data() + m_src->rowStart[size_t(k) * 64 + size_t(row)];
                }
                m_bits[r] = bits;
            }
    }

    /// Calls visit(u) for the occupied voxels u at local + (dx, dy, dz) over the chords, in their order.
    template <class Visit> void forEach(const std::vector<Chord>& chords, glm::ivec3 l, Visit&& visit) const {
        for (const Chord& ch : chords) {
            const size_t r = size_t((l.x + ch.dx + m_pad) * m_span + (l.y + ch.dy + m_pad));
            uint32_t hits = (m_bits[r] >> l.z) & ch.dzBits; // bit j: dz = j − 8, z = l.z + j − 8
            while (hits) {
                const int zi = l.z + __builtin_ctz(hits); // z + 8, in [0, 24)
                hits &= hits - 1;
                visit(voxelAt(r, zi));
            }
        }
    }

    /// Calls visit(local, u) for every occupied voxel u within `reach` (≤ the pad) of the brick, local in
    /// [−reach, 8 + reach)³.
    template <class Visit> void forEachNear(int reach, Visit&& visit) const {
        const uint32_t keep = (uint32_t(1) << (BRICK_DIM + 2 * reach)) - 1;
        for (int x = -reach; x < BRICK_DIM + reach; ++x)
            for (int y = -reach; y < BRICK_DIM + reach; ++y) {
                const size_t r = size_t((x + m_pad) * m_span + (y + m_pad));
                uint32_t bits = (m_bits[r] >> (BRICK_DIM - reach)) & keep; // bit j: z = j − reach
                while (bits) {
                    const int j = __builtin_ctz(bits);
                    bits &= bits - 1;
                    const int zi = j + BRICK_DIM - reach; // z + 8
                    visit(glm::ivec3(x, y, j - reach), voxelAt(r, zi));
                }
            }
    }

  private:
    // The voxel at bit zi (z + 8, occupied) of row r: its piece's packed indices, at the rank of its bit in the piece.
    // (The count is a table's: without -mpopcnt __builtin_popcount is a library call, 2 % of the stage.)
    int32_t voxelAt(size_t r, int zi) const {
        const uint32_t below = (m_bits[r] >> (zi & ~7)) & ((1u << (zi & 7)) - 1);
        return m_rows[r * 3 + size_t(zi >> 3)][BITS_SET[below]];
    }
    static constexpr std::array<uint8_t, 256> BITS_SET = [] {
        std::array<uint8_t, 256> t{};
        for (unsigned i = 1; i < 256; ++i) t[i] = uint8_t(t[i >> 1] + (i & 1));
        return t;
    }();

    const BrickRows* m_src;
    int m_pad, m_span;
    std::vector<uint32_t> m_bits;
    std::vector<const int32_t*> m_rows;
};

/// Runs fn(brick, rows) for every brick, rows loaded around it, in parallel over bricks, reporting progress.
template <class Fn>
void forEachBrickByRows(Context& ctx, const BrickRows& src, int pad, double progressFrom, double progressTo, Fn&& fn) {
    const size_t nBricks = src.table->origins.size();
    std::atomic<size_t> done{0};
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nBricks, 16), [&](const tbb::blocked_range<size_t>& r) {
        if (ctx.isCancelled()) return;
        RowNeighbours rows(src, pad);
        for (size_t b = r.begin(); b < r.end(); ++b) {
            rows.load(int32_t(b));
            fn(int32_t(b), rows);
        }
        const size_t d = done.fetch_add(r.size()) + r.size();
        ctx.progress("normals", progressFrom + (progressTo - progressFrom) * double(d) / double(nBricks));
    });
}

/// What the edge repair reads of a neighbour, in one 32-byte record: its centroid, its PCA plane (normal, σ; σ = 1 and
/// n = 0 where it has none) and the repair's weight 1 / (σ + ε)², computed once per voxel instead of once per visit.
/// No alignas: the table comes from TableAllocator, which aligns only the large tables (to 2 MB, so a record never
/// straddles a cache line there), and an over-aligned type in malloc's 16-byte memory would be undefined behaviour.
struct VoxelPlane {
    glm::vec3 centroid;
    float sigma;
    glm::vec3 normal;
    float weight;
};
static_assert(sizeof(VoxelPlane) == 32);

struct LaneBlocks;

/// What both steps of both forms read: the offset list (normalOffsets) with its parts' ends and chords, the radius and
/// the wide sphere's reach in whole voxels, the brick rows and the fit's parameters.
struct NormalsSetup {
    const SparseGrid* grid;
    const glm::vec3* centroids;
    const BrickRows* rows;
    std::vector<glm::ivec3> offsets;
    size_t inner = 0, whole = 0;
    std::vector<Chord> chords[3];
    int radius = 0, wideRadius = 0;
    FitParams fit;
    const LaneBlocks* blocks = nullptr; ///< the eight-voxel form's blocks (normals_lanes_tile.h)
};

#if WALKSCAN_NORMALS_AVX2
/// The eight-voxel form's unit of work (normals_lanes_tile.h): the bricks in blocks of BLOCK_BRICKS³ (a brick's block
/// is its brick coordinate divided by BLOCK_BRICKS, rounded down), each block's voxels and their neighbours loaded into
/// one dense tile. A tile reaches `pad` voxels beyond its block; per brick (8³) the neighbours it loads were 4.3 times
/// the brick's own voxels on the 7M office, per block of 2³ bricks 2.6 times.
constexpr int BLOCK_LOG2 = 1;
constexpr int BLOCK_BRICKS = 1 << BLOCK_LOG2;
constexpr int BLOCK_DIM = BRICK_DIM * BLOCK_BRICKS;
struct LaneBlocks {
    explicit LaneBlocks(const BrickRows& rows);
    std::vector<int32_t> start;     ///< block k's bricks are bricks[start[k], start[k + 1])
    std::vector<int32_t> bricks;    ///< grouped by block, ascending within one
    std::vector<glm::ivec3> corner; ///< the block's first brick coordinate (a multiple of BLOCK_BRICKS)
    std::vector<uint8_t> axis;      ///< the block's lane axis: the one with the fewest rows of 8 voxels holding a voxel
    /// Block k's lane rows (its rows of 8 voxels along its lane axis holding a voxel) are [laneRows[k],
    /// laneRows[k + 1]) of all blocks' lane rows, in the order forEachLaneRow visits them.
    std::vector<size_t> laneRows;
    size_t size() const { return corner.size(); }
};

/// Step 1's load of each block's neighbourhood, kept for step 2, whose tile holds the same cells
/// (normals_lanes_fit.cpp): the cells found (row of the tile along the lane axis · 32 + lane coordinate) and their
/// voxels, in the order the load found them, each block's run [begin[k], end[k]) taken from the shared tables as it is
/// loaded. A voxel lies within the pad (≤ 8) of at most 2 blocks of 16 along each axis, so 8 per voxel bound the
/// tables; they are one allocation each, left unwritten (TableAllocator, huge pages), so only the cells found
/// (about 2.6 per voxel on the 7M office) are ever touched.
struct KeptLoads {
    template <class T> using Table = std::vector<T, TableAllocator<T>>;
    Table<uint16_t> cell;
    Table<int32_t> voxel;
    std::vector<size_t> begin, end; ///< per block
    /// Per lane row (LaneBlocks::laneRows) and group of eight offsets of the radius sphere, the 8-bit mask of the
    /// offsets at which one of the row's voxels has a neighbour (step 1's live offsets, LaneTile::liveOffsets), so
    /// step 2 packs the same list without scanning the row words again: one bit per offset and lane row, 16 bytes a
    /// lane row at the default radius (about 2.2 bytes a voxel on the 7M office).
    Table<uint8_t> groups;
    size_t groupCount = 0; ///< bytes per lane row
    std::atomic<size_t> used{0};
};
/// Step 1 eight voxels at a time (AVX2; normals_lanes_fit.cpp): every voxel's VoxelPlane, bit for bit as the scalar
/// path; each block's loaded neighbourhood kept in `kept`.
void fitPlanesLanes(Context& ctx, const NormalsSetup& s, VoxelPlane* planes, KeptLoads& kept);
/// Steps 2 and 3 (toward a scanner) eight voxels at a time (normals_lanes_repair.cpp): every voxel's normal, bit for
/// bit as repairGathered.
void repairLanes(Context& ctx, const NormalsSetup& s, const RepairParams& rp, const VoxelPlane* planes,
                 const KeptLoads& kept, const Downsampled& pts, const std::vector<glm::dvec3>& scannersLocal,
                 glm::vec3* normals);
#endif

} // namespace host::normals_detail
