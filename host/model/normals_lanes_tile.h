#pragma once
// Internal to host/model: stage "normals", steps 1 and 2 eight voxels at a time (AVX2, chosen at run time:
// normals_detail::vectorPathEnabled): what both steps share (step 1 in normals_lanes_fit.cpp, step 2 in
// normals_lanes_repair.cpp).
// The bricks are taken in blocks of 2³ (LaneBlocks); a block's voxels and their neighbours within the radius are one
// dense tile (MomentTile for step 1, PlaneTile for step 2) with the lane axis innermost, loaded straight from the brick
// rows (BrickRows) in step 1 and replayed from step 1's load of the block in step 2 (KeptLoads), and 8 voxels of a row
// along the lane axis are the 8 lanes of a vector, so each offset of the sphere is one unaligned load of 8 neighbours
// per channel. A tile per brick loaded 4.3 neighbours per voxel of the brick on the 7M office, a tile per block 2.6
// (the halo is shared by 8 bricks). Every lane runs the scalar path's float operations in its order, so the normals
// equal normals.cpp's one-voxel-at-a-time path and normals_reference.cpp's bit for bit: which tile a voxel's lane lies
// in changes no operation.
//
// Only the offsets where one of the row's occupied voxels has a neighbour are visited: the tile keeps, per row along
// the lane axis, a word of its occupied cells, so an offset's 8 neighbours are one shift and mask of one word, and the
// row's list of such offsets (in the list's order) is built once before the sums. On a surface two thirds of the
// radius sphere's offsets hold no neighbour of any lane (the office: 42 of 123 hold one); an offset left out would
// only have added +0 to every moment (a sum that starts at +0 stays as it was) and would not have been a candidate of
// the repair, so leaving it out changes no bit.
#include "model/normals_rows.h"

#if WALKSCAN_NORMALS_AVX2

#include <tbb/parallel_for.h>

#include <immintrin.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <vector>

namespace host::normals_detail {

// ── The tiles' layout ────────────────────────────────────────────────────────────────────────────────────────────
// A block's neighbourhood within `pad` voxels (tile coordinates t in [0, span)³, span = BLOCK_DIM + 2 pad, the block
// at [pad, pad + BLOCK_DIM)), its cells ordered (p, q, w): the two other axes, then the lane axis. The lane axis is the
// one with the fewest rows of 8 voxels holding a voxel (along a floor x or y, along a wall one of the wall's), so the
// lanes are mostly full (the office: 7.2 of 8). A row along the lane axis is BLOCK_BRICKS lane rows of 8.
struct TileLayout {
    TileLayout(int pad, int laneAxis) : span(BLOCK_DIM + 2 * pad), axis(laneAxis) {
        const int s2 = span * span;
        cell = axis == 2 ? glm::ivec3(s2, span, 1) : (axis == 1 ? glm::ivec3(s2, 1, span) : glm::ivec3(1, s2, span));
        row = axis == 2 ? glm::ivec3(span, 1, 0) : (axis == 1 ? glm::ivec3(span, 0, 1) : glm::ivec3(0, span, 1));
    }
    int cellOf(glm::ivec3 t) const { return t.x * cell.x + t.y * cell.y + t.z * cell.z; }
    int rowOf(glm::ivec3 t) const { return t.x * row.x + t.y * row.y + t.z * row.z; }
    /// The tile coordinate of (p, q, w).
    glm::ivec3 tileOf(int p, int q, int w) const {
        return axis == 2 ? glm::ivec3(p, q, w) : (axis == 1 ? glm::ivec3(p, w, q) : glm::ivec3(w, p, q));
    }
    int span, axis;
    glm::ivec3 cell, row; // the strides of t in cells and in rows
};

// shift that brings its 8 neighbours of the lane row at w = 0 to bits 0–7 of their row's word (pad + its w). The
// arrays run on to a multiple of 8 (LaneTile::liveOffsets takes 8 offsets at a time) with offsets that never hold a
// neighbour: row step 0 and a shift of 64, which leaves no bit of the word.
struct SphereSteps {
    SphereSteps(const std::vector<glm::ivec3>& offsets, size_t n, int pad, int axis) : size(n) {
        const TileLayout t(pad, axis);
        for (size_t k = 0; k < n; ++k) {
            cell.push_back(t.cellOf(offsets[k]));
            row.push_back(t.rowOf(offsets[k]));
            shift.push_back(pad + offsets[k][axis]);
        }
        for (size_t k = n; k % 8 != 0; ++k) {
            cell.push_back(0);
            row.push_back(0);
            shift.push_back(64);
        }
    }
    size_t size;
    std::vector<int32_t> cell, row;
    std::vector<int64_t> shift;
};

// The bits set below each 8-bit value (without -mpopcnt __builtin_popcount is a library call).
inline constexpr std::array<uint8_t, 256> BITS_BELOW = [] {
    std::array<uint8_t, 256> t{};
    for (unsigned i = 1; i < 256; ++i) t[i] = uint8_t(t[i >> 1] + (i & 1));
    return t;
}();

// For each 8-bit mask, the positions of its set bits, ascending, then zeros: the permutation that packs the live
// lanes of a vector to its front.
inline constexpr std::array<std::array<uint8_t, 8>, 256> PACK = [] {
    std::array<std::array<uint8_t, 8>, 256> t{};
    for (unsigned m = 0; m < 256; ++m) {
        int n = 0;
        for (uint8_t b = 0; b < 8; ++b)
            if (m >> b & 1) t[m][size_t(n++)] = b;
    }
    return t;
}();

// What both tiles share: the layout, the occupied cells of each row along the lane axis (bit: the lane coordinate),
// and the cells written by the last load, to clear before the next.
class LaneTile {
  public:
    explicit LaneTile(int pad)
        : m_pad(pad), m_span(BLOCK_DIM + 2 * pad), m_rowBits(size_t(m_span * m_span), 0), m_layout(pad, 2) {}

    int pad() const { return m_pad; }
    const TileLayout& layout() const { return m_layout; }
    uint64_t rowBits(int row) const { return m_rowBits[size_t(row)]; }
    /// The block's brick at brick offset rel (each in [0, BLOCK_BRICKS)), or −1.
    int32_t ownBrick(glm::ivec3 rel) const { return m_near[size_t(nearIndex(rel + 1))]; }

    /// The cell steps of the offsets [0, s.size) at which one of `lanes` of the lane row on row r0 starting at lane
    /// coordinate w0 + pad has a neighbour, in the list's order, written to out (room for s.size + 8); returns their
    /// count, and in nInner how many of them lie among the first `inner` offsets (the list's first part: they come
    /// first). Eight offsets at a time: the eight row words gathered, shifted and masked, and the cell steps of the
    /// live ones packed to the front of a vector by the 8-bit mask (PACK) and stored, so no branch depends on the data.
    /// Each group of eight's mask is also stored to groups[k / 8] (s.size / 8 bytes), for keptOffsets.
    __attribute__((target("avx2"))) size_t liveOffsets(const SphereSteps& s, size_t inner, int r0, int w0,
                                                       unsigned lanes, int32_t* out, size_t& nInner,
                                                       uint8_t* groups) const {
        const long long* bits = reinterpret_cast<const long long*>(m_rowBits.data() + r0);
        const __m256i keep = _mm256_set1_epi64x(int64_t(lanes)), at = _mm256_set1_epi64x(w0);
        const __m256i zero = _mm256_setzero_si256();
        size_t n = 0, below = 0;
        for (size_t k = 0; k < s.size; k += 8) {
            const __m256i rows = _mm256_loadu_si256(reinterpret_cast<const __m256i_u*>(s.row.data() + k));
            const __m256i lo = _mm256_i32gather_epi64(bits, _mm256_castsi256_si128(rows), 8);
            const __m256i hi = _mm256_i32gather_epi64(bits, _mm256_extracti128_si256(rows, 1), 8);
            const __m256i shLo =
                _mm256_add_epi64(_mm256_loadu_si256(reinterpret_cast<const __m256i_u*>(s.shift.data() + k)), at);
            const __m256i shHi =
                _mm256_add_epi64(_mm256_loadu_si256(reinterpret_cast<const __m256i_u*>(s.shift.data() + k + 4)), at);
            const __m256i emptyLo = _mm256_cmpeq_epi64(_mm256_and_si256(_mm256_srlv_epi64(lo, shLo), keep), zero);
            const __m256i emptyHi = _mm256_cmpeq_epi64(_mm256_and_si256(_mm256_srlv_epi64(hi, shHi), keep), zero);
            const unsigned live = ~unsigned(_mm256_movemask_pd(_mm256_castsi256_pd(emptyLo)) |
                                            _mm256_movemask_pd(_mm256_castsi256_pd(emptyHi)) << 4) &
                                  0xffu;
            const __m256i cells = _mm256_loadu_si256(reinterpret_cast<const __m256i_u*>(s.cell.data() + k));
            const __m256i order =
                _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(PACK[live].data())));
            _mm256_storeu_si256(reinterpret_cast<__m256i_u*>(out + n), _mm256_permutevar8x32_epi32(cells, order));
            groups[k / 8] = uint8_t(live);
            const size_t firstPart = k >= inner ? 0 : std::min<size_t>(8, inner - k);
            below += BITS_BELOW[live & ((1u << firstPart) - 1)];
            n += BITS_BELOW[live];
        }
        nInner = below;
        return n;
    }
    /// liveOffsets' list again from the group masks it stored (the same tile rows and lanes): the cell steps packed by
    /// the masks alone, without the gathers of the row words.
    __attribute__((target("avx2"))) static size_t keptOffsets(const SphereSteps& s, const uint8_t* groups,
                                                              int32_t* out) {
        size_t n = 0;
        for (size_t k = 0; k < s.size; k += 8) {
            const unsigned live = groups[k / 8];
            const __m256i cells = _mm256_loadu_si256(reinterpret_cast<const __m256i_u*>(s.cell.data() + k));
            const __m256i order =
                _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(PACK[live].data())));
            _mm256_storeu_si256(reinterpret_cast<__m256i_u*>(out + n), _mm256_permutevar8x32_epi32(cells, order));
            n += BITS_BELOW[live];
        }
        return n;
    }

  protected:
    // Loads block k: marks the cells of its voxels and of their neighbours within the pad, calling found(cell, voxel)
    // for each. The neighbour bricks are those next to one of the block's bricks (BrickRows::near): a voxel within
    // pad ≤ 8 of a block's voxel lies in one of them. The previous load's cells are cleared by the caller through
    // written().
    template <class Found> void gather(const BrickRows& src, const LaneBlocks& bl, size_t k, Found&& found) {
        std::fill(m_rowBits.begin(), m_rowBits.end(), uint64_t(0));
        m_written.clear();
        m_keys.clear();
        m_layout = TileLayout(m_pad, bl.axis[k]);
        m_near.fill(-1);
        const glm::ivec3 corner = bl.corner[k];
        for (int32_t j = bl.start[k]; j < bl.start[k + 1]; ++j) {
            const int32_t b = bl.bricks[size_t(j)];
            const glm::ivec3 rel = (src.table->origins[size_t(b)] >> BRICK_LOG2) - corner + 1; // in [1, B]
            for (int i = 0; i < 27; ++i) {
                const int32_t n = src.near[size_t(b) * 27 + size_t(i)];
                if (n >= 0) m_near[size_t(nearIndex(rel + glm::ivec3(i / 9 - 1, i / 3 % 3 - 1, i % 3 - 1)))] = n;
            }
        }
        const TileLayout& L = m_layout;
        for (int i = 0; i < NEAR_SPAN * NEAR_SPAN * NEAR_SPAN; ++i) {
            const int32_t n = m_near[size_t(i)];
            if (n < 0) continue;
            // The brick's local coordinates inside the tile: base + l in [0, span).
            const glm::ivec3 base =
                glm::ivec3(i / (NEAR_SPAN * NEAR_SPAN), i / NEAR_SPAN % NEAR_SPAN, i % NEAR_SPAN) * BRICK_DIM -
                BRICK_DIM + m_pad;
            const glm::ivec3 lo = glm::max(glm::ivec3(0), -base), hi = glm::min(glm::ivec3(BRICK_DIM), m_span - base);
            if (lo.x >= hi.x || lo.y >= hi.y || lo.z >= hi.z) continue;
            const unsigned zKeep = ((1u << hi.z) - 1) & ~((1u << lo.z) - 1);
            const uint8_t* masks = src.masksOf(n);
            const int32_t* rowStart = &src.rowStart[size_t(n) * 64];
            for (int x = lo.x; x < hi.x; ++x)
                for (int y = lo.y; y < hi.y; ++y) {
                    const unsigned m = masks[x * 8 + y];
                    unsigned bits = m & zKeep;
                    if (!bits) continue;
                    const int32_t* voxels = src.packed.data() + rowStart[x * 8 + y];
                    const glm::ivec3 t0 = base + glm::ivec3(x, y, 0);
                    const int row = L.rowOf(t0), cell0 = L.cellOf(t0);
                    while (bits) {
                        const int z = __builtin_ctz(bits);
                        bits &= bits - 1;
                        const int t = base.z + z;
                        const int r = row + z * L.row.z, w = L.axis == 2 ? t : t0[L.axis];
                        m_rowBits[size_t(r)] |= uint64_t(1) << w;
                        const int cell = cell0 + z * L.cell.z;
                        m_written.push_back(cell);
                        m_keys.push_back(uint16_t(r * 32 + w));
                        found(size_t(cell), voxels[BITS_BELOW[m & ((1u << z) - 1)]]);
                    }
                }
        }
    }
    // Loads a block whose cells an earlier gather found (its keys(), lane axis `axis`) with their voxels, in the same
    // order: the same cells, row words and found(cell, voxel) calls as that gather, without its walk over the brick
    // rows (the second tile of a block: step 2's PlaneTile after step 1's MomentTile).
    template <class Found> void replay(int axis, const uint16_t* keys, const int32_t* voxels, size_t n, Found&& found) {
        std::fill(m_rowBits.begin(), m_rowBits.end(), uint64_t(0));
        m_written.clear();
        m_layout = TileLayout(m_pad, axis);
        const int span = m_span;
        for (size_t i = 0; i < n; ++i) {
            const int r = keys[i] >> 5, w = keys[i] & 31;
            m_rowBits[size_t(r)] |= uint64_t(1) << w;
            const int cell = r * span + w;
            m_written.push_back(cell);
            found(size_t(cell), voxels[i]);
        }
    }
    size_t cells() const { return size_t(m_span) * size_t(m_span) * size_t(m_span); }

  public:
    /// The last load's cells, in the order it found them.
    const std::vector<int>& written() const { return m_written; }
    /// The last gather's cells as row · 32 + lane coordinate (a row along the lane axis is at most 32 cells), in the
    /// order it found them.
    const std::vector<uint16_t>& keys() const { return m_keys; }

  private:
    static constexpr int NEAR_SPAN = BLOCK_BRICKS + 2;
    static int nearIndex(glm::ivec3 r) { return (r.x * NEAR_SPAN + r.y) * NEAR_SPAN + r.z; }

    int m_pad, m_span;
    std::vector<uint64_t> m_rowBits;
    std::vector<int> m_written;
    std::vector<uint16_t> m_keys;
    TileLayout m_layout;
    std::array<int32_t, NEAR_SPAN * NEAR_SPAN * NEAR_SPAN> m_near{};
};

// Runs fn(block, laneRow) over the blocks in parallel, reporting progress; fn visits the block's lane rows through
// forEachLaneRow.
template <class Fn>
void forEachBlock(Context& ctx, const LaneBlocks& bl, double progressFrom, double progressTo, Fn&& fn) {
    const size_t n = bl.size();
    std::atomic<size_t> done{0};
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4), [&](const tbb::blocked_range<size_t>& r) {
        if (ctx.isCancelled()) return;
        for (size_t k = r.begin(); k < r.end(); ++k) fn(k);
        const size_t d = done.fetch_add(r.size()) + r.size();
        ctx.progress("normals", progressFrom + (progressTo - progressFrom) * double(d) / double(n));
    });
}

// Calls fn(p, q, w0, lanes) for every lane row of the tile's block holding a voxel: the row (p, q) of the tile, its
// lanes at lane coordinates pad + w0 + [0, 8), `lanes` the occupied ones (bit w).
template <class Fn> void forEachLaneRow(const LaneTile& tile, Fn&& fn) {
    const int pad = tile.pad(), span = tile.layout().span;
    for (int p = pad; p < pad + BLOCK_DIM; ++p)
        for (int q = pad; q < pad + BLOCK_DIM; ++q) {
            const uint64_t bits = tile.rowBits(p * span + q) >> pad;
            if (!(bits & ((uint64_t(1) << BLOCK_DIM) - 1))) continue;
            for (int w0 = 0; w0 < BLOCK_DIM; w0 += BRICK_DIM) {
                const unsigned lanes = unsigned(bits >> w0) & 0xffu;
                if (lanes) fn(p, q, w0, lanes);
            }
        }
}

} // namespace host::normals_detail

#endif
