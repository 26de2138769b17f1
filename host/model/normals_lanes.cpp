// Stage "normals", steps 1 and 2 eight voxels at a time (AVX2, chosen at run time: normals_detail::vectorPathEnabled).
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

#include <tbb/enumerable_thread_specific.h>

#include <immintrin.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <utility>

namespace host::normals_detail {

namespace {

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

// The lane rows of one brick's row masks (BrickRows: byte x·8 + y, bit z) along each axis.
void addLaneRows(const uint8_t* bm, int rows[3]) {
    for (int i = 0; i < 64; ++i) rows[2] += bm[i] != 0;
    for (int a = 0; a < 8; ++a) {
        unsigned alongY = 0, alongX = 0;
        for (int b = 0; b < 8; ++b) {
            alongY |= bm[a * 8 + b]; // x = a: the z of rows along y
            alongX |= bm[b * 8 + a]; // y = a: the z of rows along x
        }
        rows[1] += __builtin_popcount(alongY);
        rows[0] += __builtin_popcount(alongX);
    }
}

// The offsets [0, n) of the list for one lane axis and one pad: each one's step in cells, in rows (p, q) and the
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
constexpr std::array<uint8_t, 256> BITS_BELOW = [] {
    std::array<uint8_t, 256> t{};
    for (unsigned i = 1; i < 256; ++i) t[i] = uint8_t(t[i >> 1] + (i & 1));
    return t;
}();

// For each 8-bit mask, the positions of its set bits, ascending, then zeros: the permutation that packs the live
// lanes of a vector to its front.
constexpr std::array<std::array<uint8_t, 8>, 256> PACK = [] {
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
    __attribute__((target("avx2"))) size_t liveOffsets(const SphereSteps& s, size_t inner, int r0, int w0,
                                                       unsigned lanes, int32_t* out, size_t& nInner) const {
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
            const size_t firstPart = k >= inner ? 0 : std::min<size_t>(8, inner - k);
            below += BITS_BELOW[live & ((1u << firstPart) - 1)];
            n += BITS_BELOW[live];
        }
        nInner = below;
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

// ── Step 1 ───────────────────────────────────────────────────────────────────────────────────────────────────────
// The centroids, occupancy and voxel indices of the neighbourhood: an empty cell's lane is masked to +0.
class MomentTile : public LaneTile {
  public:
    explicit MomentTile(int pad)
        : LaneTile(pad), m_x(cells(), 0.f), m_y(cells(), 0.f), m_z(cells(), 0.f), m_occ(cells(), 0),
          m_index(cells(), -1) {}

    // As PlaneTile::load: the centroids are asked for (a prefetch each) as they are found and copied after.
    void load(const BrickRows& src, const LaneBlocks& bl, size_t k, const glm::vec3* c) {
        for (const int i : written()) m_occ[size_t(i)] = 0;
        gather(src, bl, k, [&](size_t cell, int32_t u) {
            m_occ[cell] = -1;
            m_index[cell] = u;
            __builtin_prefetch(c + u);
        });
        for (const int i : written()) {
            const glm::vec3 p = c[size_t(m_index[size_t(i)])];
            m_x[size_t(i)] = p.x;
            m_y[size_t(i)] = p.y;
            m_z[size_t(i)] = p.z;
        }
    }
    const float* x() const { return m_x.data(); }
    const float* y() const { return m_y.data(); }
    const float* z() const { return m_z.data(); }
    const int32_t* occupied() const { return m_occ.data(); } ///< −1 (all bits set) where a voxel lies, else 0
    const int32_t* index() const { return m_index.data(); }  ///< the voxel, where occupied (stale elsewhere)

  private:
    std::vector<float> m_x, m_y, m_z; // stale where not occupied: always masked
    std::vector<int32_t> m_occ, m_index;
};

// Eight voxels' moments (Moments: m[0..5], sum) after the inner sphere and after the whole one, lane by lane.
struct alignas(32) LaneMoments {
    float v[9][8]; // m[0..5], sum.x, sum.y, sum.z
    int32_t count[8];

    Moments lane(int w) const {
        Moments mo;
        for (int j = 0; j < 6; ++j) mo.m[j] = v[j][w];
        mo.sum = glm::vec3(v[6][w], v[7][w], v[8][w]);
        mo.count = unsigned(count[w]);
        return mo;
    }
};

// Moments::add for the 8 voxels of the tile row at `base` over the live offsets (cell steps) off[0, whole), the sums
// stored after `inner` of them and after `whole`: per lane the same float operations in the same order
// (multiplications and additions apart: no FMA, which would round once where the scalar path rounds twice).
__attribute__((target("avx2"))) void laneMomentsAvx2(const MomentTile& t, int base, const int32_t* off, size_t inner,
                                                     size_t whole, LaneMoments out[2]) {
    const float *X = t.x(), *Y = t.y(), *Z = t.z();
    const int32_t* O = t.occupied();
    const __m256 cx = _mm256_loadu_ps(X + base), cy = _mm256_loadu_ps(Y + base), cz = _mm256_loadu_ps(Z + base);
    __m256 xx = _mm256_setzero_ps(), xy = xx, xz = xx, yy = xx, yz = xx, zz = xx, sx = xx, sy = xx, sz = xx;
    __m256i n = _mm256_setzero_si256();
    size_t k = 0;
    for (int part = 0; part < 2; ++part) {
        for (const size_t end = part == 0 ? inner : whole; k < end; ++k) {
            const int o = base + off[k];
            const __m256i occ = _mm256_loadu_si256(reinterpret_cast<const __m256i_u*>(O + o));
            const __m256 m = _mm256_castsi256_ps(occ);
            const __m256 ex = _mm256_and_ps(_mm256_sub_ps(_mm256_loadu_ps(X + o), cx), m);
            const __m256 ey = _mm256_and_ps(_mm256_sub_ps(_mm256_loadu_ps(Y + o), cy), m);
            const __m256 ez = _mm256_and_ps(_mm256_sub_ps(_mm256_loadu_ps(Z + o), cz), m);
            sx = _mm256_add_ps(sx, ex);
            sy = _mm256_add_ps(sy, ey);
            sz = _mm256_add_ps(sz, ez);
            xx = _mm256_add_ps(xx, _mm256_mul_ps(ex, ex));
            xy = _mm256_add_ps(xy, _mm256_mul_ps(ex, ey));
            xz = _mm256_add_ps(xz, _mm256_mul_ps(ex, ez));
            yy = _mm256_add_ps(yy, _mm256_mul_ps(ey, ey));
            yz = _mm256_add_ps(yz, _mm256_mul_ps(ey, ez));
            zz = _mm256_add_ps(zz, _mm256_mul_ps(ez, ez));
            n = _mm256_sub_epi32(n, occ);
        }
        LaneMoments& lm = out[part];
        _mm256_store_ps(lm.v[0], xx);
        _mm256_store_ps(lm.v[1], xy);
        _mm256_store_ps(lm.v[2], xz);
        _mm256_store_ps(lm.v[3], yy);
        _mm256_store_ps(lm.v[4], yz);
        _mm256_store_ps(lm.v[5], zz);
        _mm256_store_ps(lm.v[6], sx);
        _mm256_store_ps(lm.v[7], sy);
        _mm256_store_ps(lm.v[8], sz);
        _mm256_storeu_si256(reinterpret_cast<__m256i_u*>(lm.count), n);
    }
}

// Eight voxels' PlaneFit state (acc, bestSigma), lane by lane.
struct alignas(32) LaneFit {
    float acc[3][8] = {};
    float best[8] = {1, 1, 1, 1, 1, 1, 1, 1};

    PlaneFit lane(int w) const {
        PlaneFit pf;
        pf.acc = glm::vec3(acc[0][w], acc[1][w], acc[2][w]);
        pf.bestSigma = best[w];
        return pf;
    }
};

// m · inv − u · v: a covariance entry of PlaneFit::fit.
__attribute__((target("avx2"))) inline __m256 covOf(const float* m, __m256 inv, __m256 u, __m256 v) {
    return _mm256_sub_ps(_mm256_mul_ps(_mm256_load_ps(m), inv), _mm256_mul_ps(u, v));
}
// glm::cross(x, y) = (x.y·y.z − y.y·x.z, x.z·y.x − y.z·x.x, x.x·y.y − y.x·x.y), lane by lane.
__attribute__((target("avx2"))) inline void crossLanes(__m256 xx, __m256 xy, __m256 xz, __m256 yx, __m256 yy, __m256 yz,
                                                       __m256 out[3]) {
    out[0] = _mm256_sub_ps(_mm256_mul_ps(xy, yz), _mm256_mul_ps(yy, xz));
    out[1] = _mm256_sub_ps(_mm256_mul_ps(xz, yx), _mm256_mul_ps(yz, xx));
    out[2] = _mm256_sub_ps(_mm256_mul_ps(xx, yy), _mm256_mul_ps(yx, xy));
}
// glm::dot of vec3: (x + y) + z, lane by lane.
__attribute__((target("avx2"))) inline __m256 dotLanes(__m256 ax, __m256 ay, __m256 az, __m256 bx, __m256 by,
                                                       __m256 bz) {
    return _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(ax, bx), _mm256_mul_ps(ay, by)), _mm256_mul_ps(az, bz));
}

// pca::trigCubicRoots lane by lane: the same float operations in the same order (lanes outside [−1, 1] are the
// caller's dead lanes, whatever they hold).
__attribute__((target("avx2"))) inline void trigCubicRootsAvx2(__m256 r, __m256& cosPhi, __m256& cosPhiThird) {
    const __m256 ax = _mm256_andnot_ps(_mm256_set1_ps(-0.f), r);
    __m256 poly = _mm256_set1_ps(pca::ACOS[7]);
    for (int k = 6; k >= 0; --k) poly = _mm256_add_ps(_mm256_mul_ps(poly, ax), _mm256_set1_ps(pca::ACOS[k]));
    const __m256 half = _mm256_mul_ps(_mm256_sqrt_ps(_mm256_sub_ps(_mm256_set1_ps(1.f), ax)), poly);
    const __m256 negative = _mm256_cmp_ps(r, _mm256_setzero_ps(), _CMP_LT_OQ);
    const __m256 angle = _mm256_blendv_ps(half, _mm256_sub_ps(_mm256_set1_ps(pca::PI), half), negative);
    const __m256 phi = _mm256_div_ps(angle, _mm256_set1_ps(3.f));
    const __m256 phi2 = _mm256_mul_ps(phi, phi);
    __m256 c = _mm256_set1_ps(pca::COS[6]), sn = _mm256_set1_ps(pca::SIN[6]);
    for (int k = 5; k >= 0; --k) {
        c = _mm256_add_ps(_mm256_mul_ps(c, phi2), _mm256_set1_ps(pca::COS[k]));
        sn = _mm256_add_ps(_mm256_mul_ps(sn, phi2), _mm256_set1_ps(pca::SIN[k]));
    }
    cosPhi = c;
    cosPhiThird = _mm256_sub_ps(_mm256_mul_ps(_mm256_set1_ps(-0.5f), c),
                                _mm256_mul_ps(_mm256_set1_ps(pca::HALF_SQRT3), _mm256_mul_ps(sn, phi)));
}

// PlaneFit::fit (with pca::smallestEigenvector) for eight voxels' moments at once: per lane the scalar path's float
// operations in its order (no FMA; comparisons chosen so that NaN takes the scalar branch), a lane whose fit fails
// leaving its state as it was.
__attribute__((target("avx2"))) void laneFitAvx2(const FitParams& fp, const LaneMoments& lm, LaneFit& f) {
    const __m256 one = _mm256_set1_ps(1.f), zero = _mm256_setzero_ps(), sign = _mm256_set1_ps(-0.f);
    const __m256i count = _mm256_load_si256(reinterpret_cast<const __m256i*>(lm.count));
    __m256 ok = _mm256_castsi256_ps(_mm256_cmpgt_epi32(count, _mm256_set1_epi32(int(fp.minNeighbours) - 1)));
    if (_mm256_movemask_ps(ok) == 0) return;
    const __m256 inv = _mm256_div_ps(one, _mm256_cvtepi32_ps(count));
    const __m256 mx = _mm256_mul_ps(_mm256_load_ps(lm.v[6]), inv), my = _mm256_mul_ps(_mm256_load_ps(lm.v[7]), inv),
                 mz = _mm256_mul_ps(_mm256_load_ps(lm.v[8]), inv);
    const __m256 c0 = covOf(lm.v[0], inv, mx, mx), c1 = covOf(lm.v[1], inv, mx, my), c2 = covOf(lm.v[2], inv, mx, mz),
                 c3 = covOf(lm.v[3], inv, my, my), c4 = covOf(lm.v[4], inv, my, mz), c5 = covOf(lm.v[5], inv, mz, mz);
    const __m256 trace = _mm256_add_ps(_mm256_add_ps(c0, c3), c5);
    ok = _mm256_and_ps(ok, _mm256_cmp_ps(trace, zero, _CMP_GT_OQ));
    const __m256 a00 = _mm256_div_ps(c0, trace), a01 = _mm256_div_ps(c1, trace), a02 = _mm256_div_ps(c2, trace),
                 a11 = _mm256_div_ps(c3, trace), a12 = _mm256_div_ps(c4, trace), a22 = _mm256_div_ps(c5, trace);
    const __m256 p1 =
        _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(a01, a01), _mm256_mul_ps(a02, a02)), _mm256_mul_ps(a12, a12));
    const __m256 q = _mm256_set1_ps(1.f / 3.f);
    const __m256 d0 = _mm256_sub_ps(a00, q), d1 = _mm256_sub_ps(a11, q), d2 = _mm256_sub_ps(a22, q);
    const __m256 p2 =
        _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(d0, d0), _mm256_mul_ps(d1, d1)), _mm256_mul_ps(d2, d2)),
                      _mm256_mul_ps(_mm256_set1_ps(2.f), p1));
    ok = _mm256_and_ps(ok, _mm256_cmp_ps(p2, _mm256_set1_ps(1e-12f), _CMP_NLT_UQ));
    const __m256 pp = _mm256_sqrt_ps(_mm256_div_ps(p2, _mm256_set1_ps(6.f)));
    const __m256 b00 = _mm256_div_ps(d0, pp), b11 = _mm256_div_ps(d1, pp), b22 = _mm256_div_ps(d2, pp),
                 b01 = _mm256_div_ps(a01, pp), b02 = _mm256_div_ps(a02, pp), b12 = _mm256_div_ps(a12, pp);
    const __m256 t0 = _mm256_mul_ps(b00, _mm256_sub_ps(_mm256_mul_ps(b11, b22), _mm256_mul_ps(b12, b12)));
    const __m256 t1 = _mm256_mul_ps(b01, _mm256_sub_ps(_mm256_mul_ps(b01, b22), _mm256_mul_ps(b12, b02)));
    const __m256 t2 = _mm256_mul_ps(b02, _mm256_sub_ps(_mm256_mul_ps(b01, b12), _mm256_mul_ps(b11, b02)));
    __m256 r = _mm256_mul_ps(_mm256_set1_ps(0.5f), _mm256_add_ps(_mm256_sub_ps(t0, t1), t2));
    const __m256 below = _mm256_cmp_ps(r, _mm256_set1_ps(-1.f), _CMP_LT_OQ), above = _mm256_cmp_ps(r, one, _CMP_GT_OQ);
    r = _mm256_blendv_ps(_mm256_blendv_ps(r, one, above), _mm256_set1_ps(-1.f), below);
    __m256 cosPhi, cosPhiThird;
    trigCubicRootsAvx2(r, cosPhi, cosPhiThird);
    const __m256 twoP = _mm256_mul_ps(_mm256_set1_ps(2.f), pp);
    const __m256 lMax = _mm256_add_ps(q, _mm256_mul_ps(twoP, cosPhi));
    const __m256 lMin = _mm256_add_ps(q, _mm256_mul_ps(twoP, cosPhiThird));
    const __m256 lMid = _mm256_sub_ps(_mm256_sub_ps(one, lMax), lMin);
    ok = _mm256_and_ps(ok, _mm256_cmp_ps(_mm256_sub_ps(lMid, lMin), _mm256_set1_ps(pca::MIN_SEPARATION), _CMP_NLT_UQ));
    ok = _mm256_and_ps(ok, _mm256_cmp_ps(lMid, _mm256_set1_ps(fp.minSpread), _CMP_NLT_UQ));
    __m256 lambda = lMin, nx = zero, ny = zero, nz = zero;
    for (int step = 0; step < 3; ++step) {
        const __m256 e00 = _mm256_sub_ps(a00, lambda), e11 = _mm256_sub_ps(a11, lambda),
                     e22 = _mm256_sub_ps(a22, lambda);
        __m256 x0[3], x1[3], x2[3];
        crossLanes(e00, a01, a02, a01, e11, a12, x0); // r0 × r1
        crossLanes(e00, a01, a02, a02, a12, e22, x1); // r0 × r2
        crossLanes(a01, e11, a12, a02, a12, e22, x2); // r1 × r2
        const __m256 s0 = dotLanes(x0[0], x0[1], x0[2], x0[0], x0[1], x0[2]),
                     s1 = dotLanes(x1[0], x1[1], x1[2], x1[0], x1[1], x1[2]),
                     s2 = dotLanes(x2[0], x2[1], x2[2], x2[0], x2[1], x2[2]);
        const __m256 first = _mm256_and_ps(_mm256_cmp_ps(s0, s1, _CMP_GE_OQ), _mm256_cmp_ps(s0, s2, _CMP_GE_OQ));
        const __m256 second = _mm256_cmp_ps(s1, s2, _CMP_GE_OQ);
        __m256 best[3];
        for (int k = 0; k < 3; ++k) best[k] = _mm256_blendv_ps(_mm256_blendv_ps(x2[k], x1[k], second), x0[k], first);
        const __m256 m12 = _mm256_blendv_ps(s1, s2, _mm256_cmp_ps(s1, s2, _CMP_LT_OQ)); // glm::max(s1, s2)
        const __m256 len2 = _mm256_blendv_ps(s0, m12, _mm256_cmp_ps(s0, m12, _CMP_LT_OQ));
        ok = _mm256_and_ps(ok, _mm256_cmp_ps(len2, _mm256_set1_ps(1e-24f), _CMP_GT_OQ));
        const __m256 len = _mm256_sqrt_ps(len2);
        nx = _mm256_div_ps(best[0], len);
        ny = _mm256_div_ps(best[1], len);
        nz = _mm256_div_ps(best[2], len);
        lambda = dotLanes(nx, ny, nz, dotLanes(a00, a01, a02, nx, ny, nz), dotLanes(a01, a11, a12, nx, ny, nz),
                          dotLanes(a02, a12, a22, nx, ny, nz));
    }
    if (_mm256_movemask_ps(ok) == 0) return;
    const __m256 sigma = _mm256_blendv_ps(lambda, zero, _mm256_cmp_ps(lambda, zero, _CMP_LT_OQ));
    const __m256 se = _mm256_add_ps(sigma, _mm256_set1_ps(REPAIR_EPS));
    const __m256 w = _mm256_div_ps(one, _mm256_mul_ps(se, se));
    const __m256 ax = _mm256_load_ps(f.acc[0]), ay = _mm256_load_ps(f.acc[1]), az = _mm256_load_ps(f.acc[2]);
    const __m256 ws =
        _mm256_blendv_ps(w, _mm256_xor_ps(w, sign), _mm256_cmp_ps(dotLanes(ax, ay, az, nx, ny, nz), zero, _CMP_LT_OQ));
    _mm256_store_ps(f.acc[0], _mm256_blendv_ps(ax, _mm256_add_ps(ax, _mm256_mul_ps(ws, nx)), ok));
    _mm256_store_ps(f.acc[1], _mm256_blendv_ps(ay, _mm256_add_ps(ay, _mm256_mul_ps(ws, ny)), ok));
    _mm256_store_ps(f.acc[2], _mm256_blendv_ps(az, _mm256_add_ps(az, _mm256_mul_ps(ws, nz)), ok));
    const __m256 best = _mm256_load_ps(f.best);
    const __m256 lower = _mm256_blendv_ps(best, sigma, _mm256_cmp_ps(sigma, best, _CMP_LT_OQ)); // std::min
    _mm256_store_ps(f.best, _mm256_blendv_ps(best, lower, ok));
}

// ── Step 2 ───────────────────────────────────────────────────────────────────────────────────────────────────────
// repairGathered lane by lane: the block's radius neighbourhood as a dense tile of the VoxelPlane records (8 float
// channels) and the voxel indices (−1 where empty). Both passes run over the row's live offsets in the list's order;
// an empty offset is never a candidate and adds +0 to the weighted sum, so each lane sees the candidates, the choices
// and the partial sums of repairGathered.
class PlaneTile : public LaneTile {
  public:
    explicit PlaneTile(int pad) : LaneTile(pad), m_index(cells(), -1) {
        for (auto& ch : m_f) ch.assign(cells(), 0.f);
    }
    // Two passes: the first finds the neighbourhood's voxels and asks for their records (a prefetch each), the second
    // copies them into the channels. The records of the neighbour bricks are scattered over the 32-byte table (40 MB
    // for the 7M building); read where they are found, each miss stalled the copy (a tenth of the repair's samples).
    void load(const KeptLoads& kept, size_t k, int axis, const VoxelPlane* planes) {
        for (const int i : written()) m_index[size_t(i)] = -1;
        const size_t b = kept.begin[k];
        replay(axis, kept.cell.data() + b, kept.voxel.data() + b, kept.end[k] - b, [&](size_t cell, int32_t u) {
            m_index[cell] = u;
            __builtin_prefetch(planes + u);
        });
        for (const int i : written()) {
            const VoxelPlane& q = planes[size_t(m_index[size_t(i)])];
            const float f[8] = {q.centroid.x, q.centroid.y, q.centroid.z, q.sigma,
                                q.normal.x,   q.normal.y,   q.normal.z,   q.weight};
            for (int c = 0; c < 8; ++c) m_f[c][size_t(i)] = f[c];
        }
    }
    /// Channels: 0–2 centroid, 3 σ, 4–6 normal, 7 weight (stale where empty: never used there).
    const float* channel(int k) const { return m_f[k].data(); }
    const int32_t* index() const { return m_index.data(); }

  private:
    std::vector<float> m_f[8];
    std::vector<int32_t> m_index;
};

// Eight lanes' floats, one vector.
struct alignas(32) LaneFloats {
    float v[8];
};

// Eight voxels' repair: the chosen candidate (best, −1: none) and the weighted sum of the aligned normals.
struct alignas(32) LaneRepair {
    int32_t best[8];
    float acc[3][8];
};

// A running choice of the least (score, index) per lane: the repair's plane (repairGathered's ties to the lower index).
struct ChoiceLanes {
    __m256i best;
    __m256 score;
    __attribute__((target("avx2"))) void offer(__m256i u, __m256 s, __m256 eligible) {
        const __m256 wins = _mm256_or_ps(
            _mm256_cmp_ps(s, score, _CMP_LT_OQ),
            _mm256_and_ps(_mm256_cmp_ps(s, score, _CMP_EQ_OQ), _mm256_castsi256_ps(_mm256_cmpgt_epi32(best, u))));
        const __m256 better = _mm256_and_ps(eligible, wins);
        best = _mm256_blendv_epi8(best, u, _mm256_castps_si256(better));
        score = _mm256_blendv_ps(score, s, better);
    }
};

// |(cv − q.centroid) · q.normal| where the tile's record at o has a plane, else ∞: as repairGathered (glm::dot sums
// (x + y) + z).
__attribute__((target("avx2"))) inline __m256 planeDistance(const PlaneTile& t, int o, __m256 cx, __m256 cy,
                                                            __m256 cz) {
    const __m256 dx = _mm256_sub_ps(cx, _mm256_loadu_ps(t.channel(0) + o)),
                 dy = _mm256_sub_ps(cy, _mm256_loadu_ps(t.channel(1) + o)),
                 dz = _mm256_sub_ps(cz, _mm256_loadu_ps(t.channel(2) + o));
    const __m256 dot = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, _mm256_loadu_ps(t.channel(4) + o)),
                                                   _mm256_mul_ps(dy, _mm256_loadu_ps(t.channel(5) + o))),
                                     _mm256_mul_ps(dz, _mm256_loadu_ps(t.channel(6) + o)));
    return _mm256_blendv_ps(_mm256_set1_ps(INFINITY), _mm256_andnot_ps(_mm256_set1_ps(-0.f), dot),
                            _mm256_cmp_ps(_mm256_loadu_ps(t.channel(3) + o), _mm256_set1_ps(1.f), _CMP_LT_OQ));
}

// The repair's first pass at one offset (the tile's cell o) for eight voxels: its plane distance, kept in `dist` for
// the second pass, and its offer to the running choice.
__attribute__((target("avx2"))) inline void offerPlane(const PlaneTile& t, int o, float* dist, __m256 cx, __m256 cy,
                                                       __m256 cz, __m256i self, __m256 dw, __m256 tau,
                                                       ChoiceLanes& chain) {
    const __m256i none = _mm256_set1_epi32(-1);
    const __m256i u = _mm256_loadu_si256(reinterpret_cast<const __m256i_u*>(t.index() + o));
    const __m256 d = planeDistance(t, o, cx, cy, cz);
    const __m256i occupied = _mm256_cmpgt_epi32(u, none);
    _mm256_store_ps(dist, _mm256_blendv_ps(_mm256_set1_ps(INFINITY), d, _mm256_castsi256_ps(occupied))); // ∞: empty
    const __m256 score = _mm256_add_ps(
        _mm256_mul_ps(d, dw), _mm256_mul_ps(_mm256_loadu_ps(t.channel(3) + o), _mm256_set1_ps(REPAIR_FLATNESS)));
    const __m256i occupiedOther = _mm256_andnot_si256(_mm256_cmpeq_epi32(u, self), occupied);
    chain.offer(u, score, _mm256_and_ps(_mm256_castsi256_ps(occupiedOther), _mm256_cmp_ps(d, tau, _CMP_LE_OQ)));
}

// The repair of the 8 voxels of the tile row at `base` over the live offsets (cell steps) off[0, n); `dist` (n of them)
// keeps the first pass's plane distances for the second.
__attribute__((target("avx2"))) void laneRepairAvx2(const RepairParams& p, const PlaneTile& t, const VoxelPlane* planes,
                                                    int base, const int32_t* off, size_t n, LaneFloats* dist,
                                                    LaneRepair& out) {
    const float *CX = t.channel(0), *CY = t.channel(1), *CZ = t.channel(2), *SG = t.channel(3), *NX = t.channel(4),
                *NY = t.channel(5), *NZ = t.channel(6), *WT = t.channel(7);
    const int32_t* IX = t.index();
    const __m256 sign = _mm256_set1_ps(-0.f), one = _mm256_set1_ps(1.f), tau = _mm256_set1_ps(p.tau),
                 dw = _mm256_set1_ps(p.distanceWeight), flat = _mm256_set1_ps(REPAIR_FLATNESS),
                 zero = _mm256_setzero_ps();
    const __m256i none = _mm256_set1_epi32(-1);
    const __m256 cx = _mm256_loadu_ps(CX + base), cy = _mm256_loadu_ps(CY + base), cz = _mm256_loadu_ps(CZ + base);
    const __m256 selfSigma = _mm256_loadu_ps(SG + base);
    const __m256i self = _mm256_loadu_si256(reinterpret_cast<const __m256i_u*>(IX + base));
    const __m256 own = _mm256_cmp_ps(selfSigma, one, _CMP_LT_OQ);
    // The plane is the least (score, index) among the candidates, which no order of visiting them changes (the indices
    // differ and a candidate's score is finite), so the offsets are taken in two interleaved chains, each its own
    // running minimum, merged by the same rule at the end: one chain's choice waited on the previous offset's
    // comparisons and blends (its latency, not the arithmetic, bounded the pass).
    ChoiceLanes even{_mm256_blendv_epi8(none, self, _mm256_castps_si256(own)),
                     _mm256_blendv_ps(_mm256_set1_ps(1e30f), _mm256_mul_ps(selfSigma, flat), own)},
        odd{none, _mm256_set1_ps(1e30f)};
    size_t j = 0;
    for (; j + 1 < n; j += 2) {
        offerPlane(t, base + off[j], dist[j].v, cx, cy, cz, self, dw, tau, even);
        offerPlane(t, base + off[j + 1], dist[j + 1].v, cx, cy, cz, self, dw, tau, odd);
    }
    if (j < n) offerPlane(t, base + off[j], dist[j].v, cx, cy, cz, self, dw, tau, even);
    even.offer(odd.best, odd.score, _mm256_castsi256_ps(_mm256_cmpgt_epi32(odd.best, none)));
    const __m256i best = even.best;
    _mm256_storeu_si256(reinterpret_cast<__m256i_u*>(out.best), best);
    alignas(32) float ref[3][8];
    for (int w = 0; w < 8; ++w) {
        const glm::vec3 nw = out.best[w] >= 0 ? planes[size_t(out.best[w])].normal : glm::vec3(0.f);
        ref[0][w] = nw.x;
        ref[1][w] = nw.y;
        ref[2][w] = nw.z;
    }
    const __m256 rx = _mm256_load_ps(ref[0]), ry = _mm256_load_ps(ref[1]), rz = _mm256_load_ps(ref[2]);
    const __m256 cosLimit = _mm256_set1_ps(REPAIR_COS);
    __m256 ax = zero, ay = zero, az = zero;
    for (size_t k = 0; k < n; ++k) {
        const int o = base + off[k];
        const __m256 d = _mm256_load_ps(dist[k].v); // ∞ where the cell is empty
        const __m256 nx = _mm256_loadu_ps(NX + o), ny = _mm256_loadu_ps(NY + o), nz = _mm256_loadu_ps(NZ + o);
        const __m256 align =
            _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(nx, rx), _mm256_mul_ps(ny, ry)), _mm256_mul_ps(nz, rz));
        const __m256 take =
            _mm256_and_ps(_mm256_cmp_ps(d, tau, _CMP_LE_OQ),
                          _mm256_cmp_ps(_mm256_andnot_ps(sign, align), cosLimit, _CMP_NLT_UQ)); // !(|a| < cos)
        const __m256 wt = _mm256_loadu_ps(WT + o);
        const __m256 w = _mm256_blendv_ps(wt, _mm256_xor_ps(wt, sign), _mm256_cmp_ps(align, zero, _CMP_LT_OQ));
        ax = _mm256_add_ps(ax, _mm256_and_ps(_mm256_mul_ps(w, nx), take));
        ay = _mm256_add_ps(ay, _mm256_and_ps(_mm256_mul_ps(w, ny), take));
        az = _mm256_add_ps(az, _mm256_and_ps(_mm256_mul_ps(w, nz), take));
    }
    _mm256_store_ps(out.acc[0], ax);
    _mm256_store_ps(out.acc[1], ay);
    _mm256_store_ps(out.acc[2], az);
}

// repairGathered's ending for one lane of laneRepairAvx2.
glm::vec3 finishRepair(const RepairParams& p, const VoxelPlane* planes, int32_t v, const glm::dvec3* scanner,
                       const LaneRepair& r, int w) {
    const VoxelPlane& self = planes[size_t(v)];
    if (!(self.sigma < 1.f) && !p.refinedEdges) return glm::vec3(0.f);
    const int32_t best = r.best[w];
    if (best < 0) return glm::vec3(0.f);
    glm::vec3 acc(r.acc[0][w], r.acc[1][w], r.acc[2][w]);
    if (acc == glm::vec3(0.f)) acc = planes[size_t(best)].normal;
    glm::dvec3 nrm = glm::normalize(glm::dvec3(acc));
    if (scanner && glm::dot(nrm, *scanner - glm::dvec3(self.centroid)) < 0) nrm = -nrm;
    return glm::vec3(nrm);
}

} // namespace

LaneBlocks::LaneBlocks(const BrickRows& rows) {
    const BrickTable& bt = *rows.table;
    const size_t nb = bt.origins.size();
    std::vector<std::pair<uint64_t, int32_t>> keyed(nb);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nb, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t b = r.begin(); b < r.end(); ++b) {
            keyed[b] = {BrickTable::packBrick(bt.origins[b] >> (BRICK_LOG2 + BLOCK_LOG2)), int32_t(b)};
        }
    });
    std::sort(keyed.begin(), keyed.end());
    bricks.resize(nb);
    for (size_t j = 0; j < nb; ++j) {
        bricks[j] = keyed[j].second;
        if (j == 0 || keyed[j].first != keyed[j - 1].first) {
            start.push_back(int32_t(j));
            corner.push_back((bt.origins[size_t(keyed[j].second)] >> (BRICK_LOG2 + BLOCK_LOG2)) * BLOCK_BRICKS);
        }
    }
    start.push_back(int32_t(nb));
    axis.resize(corner.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, corner.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t k = r.begin(); k < r.end(); ++k) {
            int n[3] = {0, 0, 0};
            for (int32_t j = start[k]; j < start[k + 1]; ++j) addLaneRows(rows.masksOf(bricks[size_t(j)]), n);
            axis[k] = uint8_t(n[2] <= n[0] && n[2] <= n[1] ? 2 : (n[1] <= n[0] ? 1 : 0));
        }
    });
}

namespace {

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

} // namespace

void fitPlanesLanes(Context& ctx, const NormalsSetup& s, VoxelPlane* planes, KeptLoads& kept) {
    // Eight voxels at a time over the radius sphere (MomentTile); the wide shell, where a voxel needs it, one voxel at
    // a time over the rows of its brick, continuing its lane's moments. The rows out to the wide sphere are loaded
    // only for a brick where a voxel needs them (a ring of a far scan, a sparse corner: few on a dense scan).
    const int R = s.radius;
    tbb::enumerable_thread_specific<MomentTile> tiles([&] { return MomentTile(R); });
    tbb::enumerable_thread_specific<std::vector<int32_t>> lists([&] { return std::vector<int32_t>(s.whole + 8); });
    tbb::enumerable_thread_specific<RowNeighbours> wideRows([&] { return RowNeighbours(*s.rows, s.wideRadius); });
    const std::vector<SphereSteps> steps = {SphereSteps(s.offsets, s.whole, R, 0),
                                            SphereSteps(s.offsets, s.whole, R, 1),
                                            SphereSteps(s.offsets, s.whole, R, 2)};
    const glm::vec3* c = s.centroids;
    const FitParams& fp = s.fit;
    const LaneBlocks& bl = *s.blocks;
    kept.begin.resize(bl.size());
    kept.end.resize(bl.size());
    kept.cell.resize(8 * s.grid->voxelCount()); // the bound (KeptLoads); unwritten, untouched beyond what is used
    kept.voxel.resize(8 * s.grid->voxelCount());
    kept.used = 0;
    forEachBlock(ctx, bl, 0.0, 0.6, [&](size_t k) {
        MomentTile& tile = tiles.local();
        int32_t* live = lists.local().data();
        RowNeighbours& wide = wideRows.local();
        int32_t wideBrick = -1; // the brick whose wide rows are loaded: on first need
        tile.load(*s.rows, bl, k, c);
        const size_t found = tile.keys().size(), at = kept.used.fetch_add(found);
        std::copy(tile.keys().begin(), tile.keys().end(), kept.cell.begin() + std::ptrdiff_t(at));
        for (size_t i = 0; i < found; ++i) kept.voxel[at + i] = tile.index()[tile.written()[i]];
        kept.begin[k] = at;
        kept.end[k] = at + found;
        const TileLayout& L = tile.layout();
        const SphereSteps& st = steps[size_t(L.axis)];
        const int32_t* index = tile.index();
        LaneMoments lm[2];
        forEachLaneRow(tile, [&](int p, int q, int w0, unsigned lanes) {
            const int r0 = p * L.span + q, base = r0 * L.span + R + w0;
            size_t nInner = 0;
            const size_t nWhole = tile.liveOffsets(st, s.inner, r0, w0, lanes, live, nInner);
            laneMomentsAvx2(tile, base, live, nInner, nWhole, lm);
            LaneFit lf;
            if (fp.innerSplit) laneFitAvx2(fp, lm[0], lf);
            laneFitAvx2(fp, lm[1], lf);
            while (lanes) {
                const int w = __builtin_ctz(lanes);
                lanes &= lanes - 1;
                const int32_t v = index[base + w];
                VoxelPlane& rec = planes[size_t(v)];
                rec.centroid = c[size_t(v)];
                PlaneFit pf = lf.lane(w);
                if (!pf.fitted() && fp.hasWide) {
                    const glm::ivec3 inBlock = L.tileOf(p, q, R + w0 + w) - R;
                    const int32_t b = tile.ownBrick(inBlock >> BRICK_LOG2);
                    if (b != wideBrick) {
                        wide.load(b);
                        wideBrick = b;
                    }
                    Moments mo = lm[1].lane(w);
                    wide.forEach(s.chords[WIDE], inBlock & (BRICK_DIM - 1),
                                 [&](int32_t u) { mo.add(c[size_t(u)] - rec.centroid); });
                    pf.fit(fp, mo);
                }
                pf.finish(rec.normal, rec.sigma);
                rec.weight = 1.f / ((rec.sigma + REPAIR_EPS) * (rec.sigma + REPAIR_EPS));
            }
        });
    });
}

namespace {
// Per thread, a lane row's live offsets and the plane distances of the repair's first pass.
struct RepairLists {
    explicit RepairLists(size_t whole) : live(whole + 8), dist(whole + 1) {}
    std::vector<int32_t> live;
    std::vector<LaneFloats> dist;
};
} // namespace

void repairLanes(Context& ctx, const NormalsSetup& s, const RepairParams& rp, const VoxelPlane* planes,
                 const KeptLoads& kept, const Downsampled& pts, const std::vector<glm::dvec3>& scannersLocal,
                 glm::vec3* normals) {
    const int R = s.radius;
    tbb::enumerable_thread_specific<PlaneTile> tiles([&] { return PlaneTile(R); });
    tbb::enumerable_thread_specific<RepairLists> lists([&] { return RepairLists(s.whole); });
    const std::vector<SphereSteps> steps = {SphereSteps(s.offsets, s.whole, R, 0),
                                            SphereSteps(s.offsets, s.whole, R, 1),
                                            SphereSteps(s.offsets, s.whole, R, 2)};
    const LaneBlocks& bl = *s.blocks;
    forEachBlock(ctx, bl, 0.6, 1.0, [&](size_t k) {
        PlaneTile& tile = tiles.local();
        RepairLists& scratch = lists.local();
        tile.load(kept, k, bl.axis[k], planes);
        const TileLayout& L = tile.layout();
        const SphereSteps& st = steps[size_t(L.axis)];
        const int32_t* index = tile.index();
        LaneRepair lr;
        forEachLaneRow(tile, [&](int p, int q, int w0, unsigned lanes) {
            const int r0 = p * L.span + q, base = r0 * L.span + R + w0;
            size_t nInner = 0;
            const size_t n = tile.liveOffsets(st, s.whole, r0, w0, lanes, scratch.live.data(), nInner);
            laneRepairAvx2(rp, tile, planes, base, scratch.live.data(), n, scratch.dist.data(), lr);
            while (lanes) {
                const int w = __builtin_ctz(lanes);
                lanes &= lanes - 1;
                const int32_t v = index[base + w];
                const uint16_t st16 = pts.station[size_t(v)];
                const glm::dvec3* scanner =
                    st16 != NO_STATION && st16 < scannersLocal.size() ? &scannersLocal[st16] : nullptr;
                normals[size_t(v)] = finishRepair(rp, planes, v, scanner, lr, w);
            }
        });
    });
}

} // namespace host::normals_detail

#endif
