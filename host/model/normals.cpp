// Stage "normals", in three steps over the voxels:
//   1. PCA of the neighbour centroids (moments relative to the voxel's centroid) → an unoriented normal and the surface
//      variation σ = λmin / (λ1 + λ2 + λ3) (0 on a plane, larger at edges and corners). Where no fit gives a plane
//      (one scan ring far from its scanner, too few neighbours) the moments go on over a wide sphere
//      (wideRadiusFactor times the radius, at most 8 voxels) and that fit gives the normal. With refinedEdges at two
//      scales, the inner sphere (innerRadiusVoxels) and the whole one, whose normals are blended with weights
//      1 / (σ + ε)² (σ: the flatter's): the inner sphere sees one plane where the whole one straddles two — a 28 cm
//      stair tread at 7 cm voxels, a floor strip beside a wall — and the blend keeps the normal continuous in σ;
//   2. edge repair: among the neighbours (itself included) whose plane passes within τ = half a voxel of its
//      centroid, the flattest picks the plane — with refinedEdges the lowest d / τ + σ · REPAIR_FLATNESS, a flat plane
//      close to the centroid, so a voxel at a wall's foot that holds mostly wall takes the wall, one that holds mostly
//      floor the floor — and the voxel's normal becomes the mean of those neighbours' normals within 25° of it,
//      weighted by 1 / (σ + ε)². Near a floor–wall edge the mixed neighbourhood tilts the PCA normal; the flat floor
//      neighbours' planes contain the floor voxel, the wall's planes do not. A stair nosing takes the tread's or the
//      riser's normal, not a blend. With refinedEdges a voxel without a fit of its own (a line, too few neighbours)
//      takes the plane of its candidates;
//   3. orientation toward the scanner, or by the free-space rule (see model_build.h).
// All in float, in the GPU kernels' order (shaders/voxel_pca.comp, voxel_orient.comp), on the down-sampling's
// bit-identical centroids: the choices of step 2 hinge on near-ties, which a float/double difference would tip. The
// arithmetic is normals_fit.h's; this file finds the neighbours. A sphere of offsets is a set of chords along z, one
// per (dx, dy); each brick's neighbourhood is loaded once as 24-bit occupancy words of its rows (RowNeighbours), so a
// voxel's neighbours on a chord are a shift and a mask of one word and each set bit is an occupied neighbour: the
// empty offsets (two thirds of the sphere on a surface, nine tenths of the wide one) cost nothing, and no branch
// tests them. Where the CPU has AVX2, steps 1 and 2 run eight voxels at a time instead: a row of the brick is the 8
// lanes, the brick's neighbourhood a dense tile (MomentTile, PlaneTile) in which each offset of the sphere is one load
// per channel, and every lane runs the scalar path's float operations in its order (an empty offset adds +0 and is
// never a candidate). normals_reference.cpp looks every offset up one by one; all three give the same normals bit
// for bit.
#include "model/normals_fit.h"

#include "core/context.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <glm/vector_relational.hpp>
#include <memory>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define WALKSCAN_NORMALS_AVX2 1
#include <immintrin.h>
#else
#define WALKSCAN_NORMALS_AVX2 0
#endif

namespace host {

double normalRadiusVoxels(const NormalsConfig& cfg, double h) {
    return cfg.radius > 0 ? cfg.radius / h : 3.0;
}

std::vector<glm::ivec3> sphereOffsets(double r) {
    std::vector<glm::ivec3> out;
    const int R = int(std::floor(r + 1e-9));
    for (int x = -R; x <= R; ++x)
        for (int y = -R; y <= R; ++y)
            for (int z = -R; z <= R; ++z)
                if (double(x * x + y * y + z * z) <= r * r + 1e-9) out.emplace_back(x, y, z);
    return out;
}

double innerRadiusVoxels(double radiusVoxels) {
    return std::max(2.0, 0.5 * radiusVoxels);
}

size_t partitionInner(std::vector<glm::ivec3>& offsets, double innerRadius) {
    const auto mid = std::stable_partition(offsets.begin(), offsets.end(), [&](const glm::ivec3& d) {
        return double(d.x * d.x + d.y * d.y + d.z * d.z) <= innerRadius * innerRadius + 1e-9;
    });
    return size_t(mid - offsets.begin());
}

double wideRadiusVoxels(const NormalsConfig& cfg, double radiusVoxels) {
    return cfg.wideRadiusFactor > 1 ? std::max(radiusVoxels, std::min(8.0, radiusVoxels * cfg.wideRadiusFactor))
                                    : radiusVoxels;
}

std::vector<glm::ivec3> normalOffsets(const NormalsConfig& cfg, double radiusVoxels, size_t& inner, size_t& whole) {
    auto offsets = sphereOffsets(wideRadiusVoxels(cfg, radiusVoxels));
    whole = partitionInner(offsets, radiusVoxels); // stable: the prefix is sphereOffsets(radiusVoxels)
    std::vector<glm::ivec3> head(offsets.begin(), offsets.begin() + std::ptrdiff_t(whole));
    inner = cfg.refinedEdges ? partitionInner(head, innerRadiusVoxels(radiusVoxels)) : whole;
    std::copy(head.begin(), head.end(), offsets.begin());
    return offsets;
}

namespace {

// Distance (metres) from p along dir to the first occupied voxel at least two voxels out, or 0 when none within reach
// or before the ray leaves the grid's bounding box. The ray is five voxels thick (± one voxel across its main axis)
// so that a one-voxel hole in a sparsely sampled surface does not let it through. Brick lookups are cached per ray.
double freeDistance(const SparseGrid& g, glm::ivec3 lo, glm::ivec3 hi, const glm::vec3& p, glm::dvec3 dir,
                    double reach) {
    const double h = g.voxelSize;
    const glm::ivec3 self = g.voxelOf(p);
    const glm::dvec3 a = glm::abs(dir);
    const int major = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
    glm::ivec3 e1(0), e2(0);
    e1[(major + 1) % 3] = 1;
    e2[(major + 2) % 3] = 1;
    constexpr int CACHE = 8;
    glm::ivec3 cachedBrick[CACHE];
    const int32_t* cachedSlots[CACHE];
    int cached = 0, next = 0;
    auto occupied = [&](glm::ivec3 v) {
        const glm::ivec3 b = v >> BRICK_LOG2;
        const int32_t* slots = nullptr;
        int k = 0;
        for (; k < cached; ++k)
            if (cachedBrick[k] == b) {
                slots = cachedSlots[k];
                break;
            }
        if (k == cached) {
            const int32_t idx = g.bricks.findBrick(b);
            slots = idx < 0 ? nullptr : g.bricks.brickSlots(idx);
            cachedBrick[next] = b;
            cachedSlots[next] = slots;
            next = (next + 1) % CACHE;
            cached = std::min(cached + 1, CACHE);
        }
        return slots && slots[BrickTable::slotOf(v & (BRICK_DIM - 1))] != EMPTY_SLOT;
    };
    for (double t = 2 * h; t <= reach; t += 0.5 * h) {
        const glm::ivec3 v = g.voxelOf(glm::vec3(glm::dvec3(p) + dir * t));
        if (glm::any(glm::lessThan(v, lo - 1)) || glm::any(glm::greaterThan(v, hi + 1))) return 0;
        if (v == self) continue;
        for (const glm::ivec3& d : {glm::ivec3(0), e1, -e1, e2, -e2})
            if (occupied(v + d)) return t;
    }
    return 0;
}

} // namespace

namespace {

using namespace normals_detail;

// One part of the offset list as chords along z: for each (dx, dy) of the part, in the list's order, the bit set of its
// dz (bit dz + 8). The offsets of a part are x-major, so visiting each chord's bits in ascending order visits the part
// in the list's order.
struct Chord {
    int dx, dy;
    uint32_t dzBits;
};

std::vector<Chord> chordsOf(const std::vector<glm::ivec3>& offsets, size_t k0, size_t k1) {
    std::vector<Chord> out;
    for (size_t k = k0; k < k1; ++k) {
        const glm::ivec3 d = offsets[k];
        if (out.empty() || out.back().dx != d.x || out.back().dy != d.y) out.push_back({d.x, d.y, 0});
        out.back().dzBits |= 1u << (d.z + 8);
    }
    return out;
}

// Per brick, its occupancy as 64 rows of 8 bits: byte x·8 + y, bit z (the slot order's rows).
std::vector<uint8_t> brickRowMasks(const BrickTable& bt) {
    std::vector<uint8_t> masks(bt.origins.size() * 64, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, bt.origins.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t b = r.begin(); b < r.end(); ++b) {
            const int32_t* s = bt.brickSlots(int32_t(b));
            for (int row = 0; row < 64; ++row) {
                unsigned bits = 0;
                for (int z = 0; z < 8; ++z) bits |= unsigned(s[row * 8 + z] != EMPTY_SLOT) << z;
                masks[size_t(b) * 64 + size_t(row)] = uint8_t(bits);
            }
        }
    });
    return masks;
}

// The neighbourhood of one brick as rows along z: for every (x, y) within `pad` voxels of the brick (pad ≤ 8), a 24-bit
// occupancy word for z in [−8, 16) (bit z + 8) and, per 8-voxel piece of the row, where its voxel indices lie. A
// voxel's neighbours on a chord are then one shift and one mask of its row word, and each set bit one read: no lookup
// of an empty offset, no hashing. Owns its scratch (one per thread).
class RowNeighbours {
  public:
    RowNeighbours(const BrickTable& bt, const std::vector<uint8_t>& masks, int pad)
        : m_table(&bt), m_masks(&masks), m_pad(pad), m_span(BRICK_DIM + 2 * pad), m_bits(size_t(m_span * m_span)),
          m_rows(size_t(m_span * m_span) * 3) {}

    void load(int32_t brick) {
        const glm::ivec3 bc = m_table->origins[size_t(brick)] >> BRICK_LOG2;
        int32_t near[27];
        for (int x = 0; x < 3; ++x)
            for (int y = 0; y < 3; ++y)
                for (int z = 0; z < 3; ++z)
                    near[(x * 3 + y) * 3 + z] =
                        z == 1 && x == 1 && y == 1 ? brick : m_table->findBrick(bc + glm::ivec3(x - 1, y - 1, z - 1));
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
                    bits |= uint32_t((*m_masks)[size_t(k) * 64 + size_t(row)]) << (8 * z);
                    m_rows[r * 3 + size_t(z)] = m_table->brickSlots(k) + row * 8;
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
                visit(m_rows[r * 3 + size_t(zi >> 3)][zi & 7]);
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
                    visit(glm::ivec3(x, y, j - reach), m_rows[r * 3 + size_t(zi >> 3)][zi & 7]);
                }
            }
    }

  private:
    const BrickTable* m_table;
    const std::vector<uint8_t>* m_masks;
    int m_pad, m_span;
    std::vector<uint32_t> m_bits;
    std::vector<const int32_t*> m_rows;
};

// Runs fn(brick, rows) for every brick, rows loaded around it, in parallel over bricks, reporting progress.
template <class Fn>
void forEachBrickByRows(Context& ctx, const SparseGrid& grid, const std::vector<uint8_t>& masks, int pad,
                        double progressFrom, double progressTo, Fn&& fn) {
    const BrickTable& bt = grid.bricks;
    const size_t nBricks = bt.origins.size();
    std::atomic<size_t> done{0};
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nBricks, 16), [&](const tbb::blocked_range<size_t>& r) {
        if (ctx.isCancelled()) return;
        RowNeighbours rows(bt, masks, pad);
        for (size_t b = r.begin(); b < r.end(); ++b) {
            rows.load(int32_t(b));
            fn(int32_t(b), rows);
        }
        const size_t d = done.fetch_add(r.size()) + r.size();
        ctx.progress("normals", progressFrom + (progressTo - progressFrom) * double(d) / double(nBricks));
    });
}

// Runs fn(voxel, localCoord, rows) for every voxel, in parallel over bricks, reporting progress.
template <class Fn>
void forEachVoxelByRows(Context& ctx, const SparseGrid& grid, const std::vector<uint8_t>& masks, int pad,
                        double progressFrom, double progressTo, Fn&& fn) {
    forEachBrickByRows(ctx, grid, masks, pad, progressFrom, progressTo, [&](int32_t b, const RowNeighbours& rows) {
        const int32_t* own = grid.bricks.brickSlots(b);
        for (int s = 0; s < BRICK_VOXELS; ++s)
            if (own[s] != EMPTY_SLOT) fn(own[s], BrickNeighbours::localOfSlot(s), rows);
    });
}

#if WALKSCAN_NORMALS_AVX2
// ── Step 1 over eight voxels at once ─────────────────────────────────────────────────────────────────────────────
// A brick's neighbourhood within the radius as a dense tile of centroids and occupancy, laid out with one axis
// innermost (the lane axis): a row of the brick along that axis is the 8 lanes of a vector, and each offset of the
// sphere is one unaligned load of 8 neighbours per channel, an empty one masked to +0. The lane axis is the one with
// the fewest rows holding a voxel (along a floor x or y, along a wall one of the wall's), so the lanes are mostly full.
// Coordinates in the tile are permuted to (p, q, w): the two other axes, then the lane axis.
glm::ivec3 permuted(glm::ivec3 d, int axis) {
    return axis == 2 ? d : (axis == 1 ? glm::ivec3(d.x, d.z, d.y) : glm::ivec3(d.y, d.z, d.x));
}
glm::ivec3 unpermuted(int p, int q, int w, int axis) {
    return axis == 2 ? glm::ivec3(p, q, w) : (axis == 1 ? glm::ivec3(p, w, q) : glm::ivec3(w, p, q));
}

// The lane axis of a brick from its row masks (brickRowMasks: byte x·8 + y, bit z).
int laneAxis(const uint8_t* bm) {
    int rows[3] = {0, 0, 0};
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
    return rows[2] <= rows[0] && rows[2] <= rows[1] ? 2 : (rows[1] <= rows[0] ? 1 : 0);
}

// The occupied lanes (bit w) of the brick's row (p, q) along the lane axis.
unsigned laneBits(const uint8_t* bm, int axis, int p, int q) {
    if (axis == 2) return bm[p * 8 + q];
    unsigned bits = 0;
    for (int w = 0; w < 8; ++w) bits |= unsigned((axis == 1 ? bm[p * 8 + w] : bm[w * 8 + p]) >> q & 1) << w;
    return bits;
}

class MomentTile {
  public:
    explicit MomentTile(int pad)
        : m_pad(pad), m_span(BRICK_DIM + 2 * pad), m_x(cells(), 0.f), m_y(cells(), 0.f), m_z(cells(), 0.f),
          m_occ(cells(), 0) {}

    /// The tile index step of offset d for lane axis `axis`.
    int offsetOf(glm::ivec3 d, int axis) const {
        const glm::ivec3 t = permuted(d, axis);
        return (t.x * m_span + t.y) * m_span + t.z;
    }
    /// The tile index of brick-local coordinate l (each in [−pad, 8 + pad)).
    int indexOf(glm::ivec3 l) const { return offsetOf(l + m_pad, m_axis); }

    void load(const RowNeighbours& rows, const glm::vec3* c, int axis) {
        for (const int i : m_written) m_occ[size_t(i)] = 0;
        m_written.clear();
        m_axis = axis;
        rows.forEachNear(m_pad, [&](glm::ivec3 l, int32_t u) {
            const int i = indexOf(l);
            m_x[size_t(i)] = c[size_t(u)].x;
            m_y[size_t(i)] = c[size_t(u)].y;
            m_z[size_t(i)] = c[size_t(u)].z;
            m_occ[size_t(i)] = -1;
            m_written.push_back(i);
        });
    }
    const float* x() const { return m_x.data(); }
    const float* y() const { return m_y.data(); }
    const float* z() const { return m_z.data(); }
    const int32_t* occupied() const { return m_occ.data(); } ///< −1 (all bits set) where a voxel lies, else 0

  private:
    size_t cells() const { return size_t(m_span) * size_t(m_span) * size_t(m_span); }
    int m_pad, m_span, m_axis = 2;
    std::vector<float> m_x, m_y, m_z; // stale where not occupied: always masked
    std::vector<int32_t> m_occ;
    std::vector<int> m_written;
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

// Moments::add for the 8 voxels of the tile row at `base` over offsets [0, whole), the sums stored after `inner` and
// after `whole`: per lane the same float operations in the same order (multiplications and additions apart: no FMA,
// which would round once where the scalar path rounds twice).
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

// PlaneFit::fit (with pca::smallestEigenvector) for eight voxels' moments at once: per lane the scalar path's float
// operations in its order (no FMA; comparisons chosen so that NaN takes the scalar branch), a lane whose fit fails
// leaving its state as it was. Only acos and cos run lane by lane, through the same library calls.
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
    alignas(32) float rs[8], cosA[8], cosB[8];
    _mm256_store_ps(rs, r);
    for (unsigned live = unsigned(_mm256_movemask_ps(ok)), w = 0; w < 8; ++w) {
        cosA[w] = cosB[w] = 0.f;
        if (!(live >> w & 1)) continue;
        const float phi = std::acos(rs[w]) / 3.f;
        cosA[w] = std::cos(phi);
        cosB[w] = std::cos(phi + float(2.0943951023931957)); // + 2π/3
    }
    const __m256 twoP = _mm256_mul_ps(_mm256_set1_ps(2.f), pp);
    const __m256 lMax = _mm256_add_ps(q, _mm256_mul_ps(twoP, _mm256_load_ps(cosA)));
    const __m256 lMin = _mm256_add_ps(q, _mm256_mul_ps(twoP, _mm256_load_ps(cosB)));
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
#endif

// What the edge repair reads of a neighbour, in one 32-byte record: its centroid, its PCA plane (normal, σ; σ = 1 and
// n = 0 where it has none) and the repair's weight 1 / (σ + ε)², computed once per voxel instead of once per visit.
struct alignas(32) VoxelPlane {
    glm::vec3 centroid;
    float sigma;
    glm::vec3 normal;
    float weight;
};

// A voxel's radius-sphere neighbours for the edge repair, in offset order, with their plane's distance from the
// voxel's centroid (infinite where the neighbour has no plane). One per thread.
struct RepairScratch {
    explicit RepairScratch(size_t capacity) : voxel(capacity), dist(capacity) {}
    std::vector<int32_t> voxel;
    std::vector<float> dist;
};

// repairVoxel (normals_fit.h) over neighbours gathered once: the same candidates, the same float operations on them
// and the same order of the weighted sum, so the same normal bit for bit (tests/host/model/test_normals_paths.cpp).
// The first pass computes each neighbour's plane distance once for both passes and picks the plane by the least
// (score, index), which is what the reference's running minimum with its ties to the lower index gives; both passes
// select with conditional moves rather than branches on the data, and a candidate left out of the weighted sum adds
// +0, which leaves every partial sum as it was (none is −0: a sum that starts at +0 never becomes −0).
glm::vec3 repairGathered(const RepairParams& p, const VoxelPlane* planes, int32_t v, const glm::dvec3* scanner,
                         RepairScratch& s, size_t n) {
    const VoxelPlane& self = planes[size_t(v)];
    const glm::vec3 cv = self.centroid;
    const bool own = self.sigma < 1.f;
    if (!own && !p.refinedEdges) return glm::vec3(0.f);
    int32_t best = own ? v : -1;
    float bestScore = own ? self.sigma * REPAIR_FLATNESS : 1e30f;
    for (size_t i = 0; i < n; ++i) {
        const int32_t u = s.voxel[i];
        const VoxelPlane& q = planes[size_t(u)];
        const float dot = std::abs(glm::dot(cv - q.centroid, q.normal));
        const float dist = q.sigma < 1.f ? dot : INFINITY;
        s.dist[i] = dist;
        const float score = dist * p.distanceWeight + q.sigma * REPAIR_FLATNESS;
        const bool better = u != v && dist <= p.tau && (score < bestScore || (score == bestScore && u < best));
        best = better ? u : best;
        bestScore = better ? score : bestScore;
    }
    if (best < 0) return glm::vec3(0.f);
    const glm::vec3 ref = planes[size_t(best)].normal;
    glm::vec3 acc(0.f);
    for (size_t i = 0; i < n; ++i) {
        const VoxelPlane& q = planes[size_t(s.voxel[i])];
        const float align = glm::dot(q.normal, ref);
        const bool take = s.dist[i] <= p.tau && !(std::abs(align) < REPAIR_COS); // as the reference's two skips
        const float w = align < 0.f ? -q.weight : q.weight;
        acc += take ? w * q.normal : glm::vec3(0.f);
    }
    if (acc == glm::vec3(0.f)) acc = ref;
    glm::dvec3 nrm = glm::normalize(glm::dvec3(acc));
    if (scanner && glm::dot(nrm, *scanner - glm::dvec3(cv)) < 0) nrm = -nrm;
    return glm::vec3(nrm);
}

#if WALKSCAN_NORMALS_AVX2
// ── Steps 2 and 3 over eight voxels at once ──────────────────────────────────────────────────────────────────────
// repairGathered lane by lane: the brick's radius neighbourhood as a dense tile of the VoxelPlane records (8 float
// channels) and the voxel indices (−1 where empty), in MomentTile's layout. Both passes run over every offset of the
// radius sphere in the list's order; an empty offset is never a candidate and adds +0 to the weighted sum, so each
// lane sees the candidates, the choices and the partial sums of repairGathered.
class PlaneTile {
  public:
    explicit PlaneTile(int pad) : m_pad(pad), m_span(BRICK_DIM + 2 * pad), m_index(cells(), -1) {
        for (auto& ch : m_f) ch.assign(cells(), 0.f);
    }
    int offsetOf(glm::ivec3 d, int axis) const {
        const glm::ivec3 t = permuted(d, axis);
        return (t.x * m_span + t.y) * m_span + t.z;
    }
    int indexOf(glm::ivec3 l) const { return offsetOf(l + m_pad, m_axis); }
    void load(const RowNeighbours& rows, const VoxelPlane* planes, int axis) {
        for (const int i : m_written) m_index[size_t(i)] = -1;
        m_written.clear();
        m_axis = axis;
        rows.forEachNear(m_pad, [&](glm::ivec3 l, int32_t u) {
            const size_t i = size_t(indexOf(l));
            const VoxelPlane& q = planes[size_t(u)];
            const float f[8] = {q.centroid.x, q.centroid.y, q.centroid.z, q.sigma,
                                q.normal.x,   q.normal.y,   q.normal.z,   q.weight};
            for (int k = 0; k < 8; ++k) m_f[k][i] = f[k];
            m_index[i] = u;
            m_written.push_back(int(i));
        });
    }
    /// Channels: 0–2 centroid, 3 σ, 4–6 normal, 7 weight (stale where empty: never used there).
    const float* channel(int k) const { return m_f[k].data(); }
    const int32_t* index() const { return m_index.data(); }

  private:
    size_t cells() const { return size_t(m_span) * size_t(m_span) * size_t(m_span); }
    int m_pad, m_span, m_axis = 2;
    std::vector<float> m_f[8];
    std::vector<int32_t> m_index;
    std::vector<int> m_written;
};

// Eight voxels' repair: the chosen candidate (best, −1: none) and the weighted sum of the aligned normals.
struct alignas(32) LaneRepair {
    int32_t best[8];
    float acc[3][8];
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

__attribute__((target("avx2"))) void laneRepairAvx2(const RepairParams& p, const PlaneTile& t, const VoxelPlane* planes,
                                                    int base, const int32_t* off, size_t whole, LaneRepair& out) {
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
    __m256i best = _mm256_blendv_epi8(none, self, _mm256_castps_si256(own));
    __m256 bestScore = _mm256_blendv_ps(_mm256_set1_ps(1e30f), _mm256_mul_ps(selfSigma, flat), own);
    for (size_t k = 0; k < whole; ++k) {
        const int o = base + off[k];
        const __m256i u = _mm256_loadu_si256(reinterpret_cast<const __m256i_u*>(IX + o));
        const __m256 dist = planeDistance(t, o, cx, cy, cz);
        const __m256 score = _mm256_add_ps(_mm256_mul_ps(dist, dw), _mm256_mul_ps(_mm256_loadu_ps(SG + o), flat));
        const __m256i occupiedOther = _mm256_andnot_si256(_mm256_cmpeq_epi32(u, self), _mm256_cmpgt_epi32(u, none));
        const __m256 wins = _mm256_or_ps(_mm256_cmp_ps(score, bestScore, _CMP_LT_OQ),
                                         _mm256_and_ps(_mm256_cmp_ps(score, bestScore, _CMP_EQ_OQ),
                                                       _mm256_castsi256_ps(_mm256_cmpgt_epi32(best, u))));
        const __m256 better = _mm256_and_ps(_mm256_and_ps(_mm256_castsi256_ps(occupiedOther), wins),
                                            _mm256_cmp_ps(dist, tau, _CMP_LE_OQ));
        best = _mm256_blendv_epi8(best, u, _mm256_castps_si256(better));
        bestScore = _mm256_blendv_ps(bestScore, score, better);
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i_u*>(out.best), best);
    alignas(32) float ref[3][8];
    for (int w = 0; w < 8; ++w) {
        const glm::vec3 n = out.best[w] >= 0 ? planes[size_t(out.best[w])].normal : glm::vec3(0.f);
        ref[0][w] = n.x;
        ref[1][w] = n.y;
        ref[2][w] = n.z;
    }
    const __m256 rx = _mm256_load_ps(ref[0]), ry = _mm256_load_ps(ref[1]), rz = _mm256_load_ps(ref[2]);
    const __m256 cosLimit = _mm256_set1_ps(REPAIR_COS);
    __m256 ax = zero, ay = zero, az = zero;
    for (size_t k = 0; k < whole; ++k) {
        const int o = base + off[k];
        const __m256i u = _mm256_loadu_si256(reinterpret_cast<const __m256i_u*>(IX + o));
        const __m256 dist = planeDistance(t, o, cx, cy, cz);
        const __m256 nx = _mm256_loadu_ps(NX + o), ny = _mm256_loadu_ps(NY + o), nz = _mm256_loadu_ps(NZ + o);
        const __m256 align =
            _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(nx, rx), _mm256_mul_ps(ny, ry)), _mm256_mul_ps(nz, rz));
        const __m256 take = _mm256_and_ps(
            _mm256_and_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(u, none)), _mm256_cmp_ps(dist, tau, _CMP_LE_OQ)),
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
#endif

} // namespace

namespace {
std::atomic<bool> g_vectorPath{true};
} // namespace

bool normals_detail::vectorPathEnabled() {
#if WALKSCAN_NORMALS_AVX2
    static const bool avx2 = __builtin_cpu_supports("avx2");
    return avx2 && g_vectorPath.load(std::memory_order_relaxed);
#else
    return false;
#endif
}

bool normals_detail::setVectorPath(bool on) {
    return g_vectorPath.exchange(on);
}

Status normals_detail::checkNormalsConfig(const NormalsConfig& cfg, double h) {
    const double rVox = normalRadiusVoxels(cfg, h);
    if (!(rVox >= 1 && rVox <= 8))
        return Error::badInput("--normal-radius " + std::to_string(rVox * h) + " m is " + std::to_string(rVox) +
                               " voxels; it must lie in [1, 8] voxels (voxel " + std::to_string(h) + " m)");
    if (cfg.minNeighbours < 3) return Error::badInput("normals: minNeighbours must be at least 3");
    if (!(cfg.minSpread >= 0 && cfg.minSpread < 1.0 / 3))
        return Error::badInput("normals: minSpread must lie in [0, 1/3)");
    if (!(cfg.wideRadiusFactor >= 1)) return Error::badInput("normals: wideRadiusFactor must be at least 1");
    return Ok{};
}

Result<std::vector<glm::vec3>> estimateNormals(Context& ctx, const NormalsConfig& cfg, const SparseGrid& grid,
                                               const Downsampled& pts, const std::vector<glm::dvec3>& scannerOrigins) {
    ScopedTimer timer(ctx, "normals");
    const double h = grid.voxelSize;
    WS_TRY(checkNormalsConfig(cfg, h));
    const double rVox = normalRadiusVoxels(cfg, h);
    size_t inner = 0, whole = 0;
    const std::vector<glm::ivec3> wide = normalOffsets(cfg, rVox, inner, whole);
    const std::vector<Chord> chords[3] = {chordsOf(wide, 0, inner), chordsOf(wide, inner, whole),
                                          chordsOf(wide, whole, wide.size())};
    const int R = int(std::floor(rVox + 1e-9));
    const int wideR = int(std::floor(wideRadiusVoxels(cfg, rVox) + 1e-9));
    const size_t nv = grid.voxelCount();
    const glm::vec3* c = pts.centroids.data();
    const std::vector<uint8_t> masks = brickRowMasks(grid.bricks);

    // 1. PCA over the chords of each part.
    const FitParams fp{unsigned(cfg.minNeighbours), float(cfg.minSpread), inner < whole, whole < wide.size()};
    std::unique_ptr<VoxelPlane[]> planes(new VoxelPlane[nv]); // every voxel's record is written in step 1
    if (vectorPathEnabled()) {
#if WALKSCAN_NORMALS_AVX2
        // Eight voxels at a time over the radius sphere (MomentTile); the wide shell, where a voxel needs it, one
        // voxel at a time over the rows, continuing its lane's moments.
        tbb::enumerable_thread_specific<MomentTile> tiles([&] { return MomentTile(R); });
        const MomentTile layout(R);
        std::vector<int32_t> steps[3]; // per lane axis, the tile index step of each offset of the radius sphere
        for (int a = 0; a < 3; ++a)
            for (size_t k = 0; k < whole; ++k) steps[a].push_back(layout.offsetOf(wide[k], a));
        const BrickTable& bt = grid.bricks;
        forEachBrickByRows(ctx, grid, masks, wideR, 0.0, 0.6, [&](int32_t b, const RowNeighbours& rows) {
            MomentTile& tile = tiles.local();
            const uint8_t* bm = &masks[size_t(b) * 64];
            const int axis = laneAxis(bm);
            tile.load(rows, c, axis);
            const int32_t* own = bt.brickSlots(b);
            LaneMoments lm[2];
            for (int p = 0; p < BRICK_DIM; ++p)
                for (int q = 0; q < BRICK_DIM; ++q) {
                    unsigned lanes = laneBits(bm, axis, p, q);
                    if (!lanes) continue;
                    laneMomentsAvx2(tile, tile.indexOf(unpermuted(p, q, 0, axis)), steps[axis].data(), inner, whole,
                                    lm);
                    LaneFit lf;
                    if (fp.innerSplit) laneFitAvx2(fp, lm[0], lf);
                    laneFitAvx2(fp, lm[1], lf);
                    while (lanes) {
                        const int w = __builtin_ctz(lanes);
                        lanes &= lanes - 1;
                        const glm::ivec3 l = unpermuted(p, q, w, axis);
                        const int32_t v = own[BrickTable::slotOf(l)];
                        VoxelPlane& rec = planes[size_t(v)];
                        rec.centroid = c[size_t(v)];
                        PlaneFit pf = lf.lane(w);
                        if (!pf.fitted() && fp.hasWide) {
                            Moments mo = lm[1].lane(w);
                            rows.forEach(chords[WIDE], l, [&](int32_t u) { mo.add(c[size_t(u)] - rec.centroid); });
                            pf.fit(fp, mo);
                        }
                        pf.finish(rec.normal, rec.sigma);
                        rec.weight = 1.f / ((rec.sigma + REPAIR_EPS) * (rec.sigma + REPAIR_EPS));
                    }
                }
        });
#endif
    } else {
        forEachVoxelByRows(ctx, grid, masks, wideR, 0.0, 0.6, [&](int32_t v, glm::ivec3 l, const RowNeighbours& rows) {
            auto part = [&](int k, auto&& add) { rows.forEach(chords[k], l, add); };
            VoxelPlane& q = planes[size_t(v)];
            q.centroid = c[size_t(v)];
            fitVoxel(fp, c, q.centroid, part, q.normal, q.sigma);
            q.weight = 1.f / ((q.sigma + REPAIR_EPS) * (q.sigma + REPAIR_EPS));
        });
    }
    if (ctx.isCancelled()) return Error::cancelled();

    // 2. Edge repair and 3. orientation over the radius sphere: each voxel's neighbours and their plane distances
    //    gathered once (RepairScratch), for both of the repair's passes.
    std::vector<glm::dvec3> scannersLocal;
    for (const auto& s : scannerOrigins) scannersLocal.push_back(s - grid.cloudOrigin);
    const float tau = float(0.5 * h);
    const RepairParams rp{tau, cfg.refinedEdges ? 1.f / tau : 0.f, cfg.refinedEdges};
    std::vector<glm::vec3> normals(nv);
    if (vectorPathEnabled()) {
#if WALKSCAN_NORMALS_AVX2
        tbb::enumerable_thread_specific<PlaneTile> tiles([&] { return PlaneTile(R); });
        const PlaneTile layout(R);
        std::vector<int32_t> steps[3];
        for (int a = 0; a < 3; ++a)
            for (size_t k = 0; k < whole; ++k) steps[a].push_back(layout.offsetOf(wide[k], a));
        const BrickTable& bt = grid.bricks;
        forEachBrickByRows(ctx, grid, masks, R, 0.6, 1.0, [&](int32_t b, const RowNeighbours& rows) {
            PlaneTile& tile = tiles.local();
            const uint8_t* bm = &masks[size_t(b) * 64];
            const int axis = laneAxis(bm);
            tile.load(rows, planes.get(), axis);
            const int32_t* own = bt.brickSlots(b);
            LaneRepair lr;
            for (int p = 0; p < BRICK_DIM; ++p)
                for (int q = 0; q < BRICK_DIM; ++q) {
                    unsigned lanes = laneBits(bm, axis, p, q);
                    if (!lanes) continue;
                    laneRepairAvx2(rp, tile, planes.get(), tile.indexOf(unpermuted(p, q, 0, axis)), steps[axis].data(),
                                   whole, lr);
                    while (lanes) {
                        const int w = __builtin_ctz(lanes);
                        lanes &= lanes - 1;
                        const int32_t v = own[BrickTable::slotOf(unpermuted(p, q, w, axis))];
                        const uint16_t st = pts.station[size_t(v)];
                        const glm::dvec3* scanner =
                            st != NO_STATION && st < scannersLocal.size() ? &scannersLocal[st] : nullptr;
                        normals[size_t(v)] = finishRepair(rp, planes.get(), v, scanner, lr, w);
                    }
                }
        });
#endif
    } else {
        tbb::enumerable_thread_specific<RepairScratch> scratch([&] { return RepairScratch(whole); });
        forEachVoxelByRows(ctx, grid, masks, R, 0.6, 1.0, [&](int32_t v, glm::ivec3 l, const RowNeighbours& rows) {
            RepairScratch& s = scratch.local();
            size_t n = 0;
            auto collect = [&](int32_t u) { s.voxel[n++] = u; };
            rows.forEach(chords[INNER], l, collect);
            rows.forEach(chords[SHELL], l, collect);
            const uint16_t st = pts.station[size_t(v)];
            const glm::dvec3* scanner = st != NO_STATION && st < scannersLocal.size() ? &scannersLocal[st] : nullptr;
            normals[size_t(v)] = repairGathered(rp, planes.get(), v, scanner, s, n);
        });
    }
    if (ctx.isCancelled()) return Error::cancelled();
    orientByFreeSpace(cfg, grid, pts, normals);
    return normals;
}

void orientByFreeSpace(const NormalsConfig& cfg, const SparseGrid& grid, const Downsampled& pts,
                       std::vector<glm::vec3>& normals) {
    glm::ivec3 lo(INT32_MAX), hi(INT32_MIN);
    for (const auto& v : grid.voxels) {
        lo = glm::min(lo, v);
        hi = glm::max(hi, v);
    }
    tbb::parallel_for(tbb::blocked_range<size_t>(0, normals.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t v = r.begin(); v < r.end(); ++v) {
            if (pts.station[v] != NO_STATION || normals[v] == glm::vec3(0.f)) continue;
            const glm::dvec3 n(normals[v]);
            const double up = freeDistance(grid, lo, hi, pts.centroids[v], n, cfg.freeSpaceReach);
            const double down = freeDistance(grid, lo, hi, pts.centroids[v], -n, cfg.freeSpaceReach);
            if (down > up || (down == up && n.z < 0)) normals[v] = -normals[v];
        }
    });
}

} // namespace host
