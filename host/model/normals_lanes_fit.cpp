// Stage "normals", step 1 (the PCA fits) eight voxels at a time: the moment tile of a block, the moments and fits of
// a lane row, and the wide shell one voxel at a time where a lane needs it; each block's load is kept for step 2
// (KeptLoads, normals_lanes_repair.cpp). The tiles' scheme: normals_lanes_tile.h.
#include "model/normals_lanes_tile.h"

#if WALKSCAN_NORMALS_AVX2

#include <tbb/enumerable_thread_specific.h>

#include <immintrin.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

namespace host::normals_detail {

namespace {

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
    laneRows.resize(corner.size() + 1);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, corner.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t k = r.begin(); k < r.end(); ++k) {
            int n[3] = {0, 0, 0};
            for (int32_t j = start[k]; j < start[k + 1]; ++j) addLaneRows(rows.masksOf(bricks[size_t(j)]), n);
            axis[k] = uint8_t(n[2] <= n[0] && n[2] <= n[1] ? 2 : (n[1] <= n[0] ? 1 : 0));
            laneRows[k + 1] = size_t(n[axis[k]]); // a row of the block along its lane axis is one per brick
        }
    });
    laneRows[0] = 0;
    for (size_t k = 0; k < corner.size(); ++k) laneRows[k + 1] += laneRows[k];
}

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
    kept.groupCount = steps[0].cell.size() / 8;
    kept.groups.resize(bl.laneRows.back() * kept.groupCount); // every byte written below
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
        uint8_t* groups = kept.groups.data() + bl.laneRows[k] * kept.groupCount;
        forEachLaneRow(tile, [&](int p, int q, int w0, unsigned lanes) {
            const int r0 = p * L.span + q, base = r0 * L.span + R + w0;
            size_t nInner = 0;
            const size_t nWhole = tile.liveOffsets(st, s.inner, r0, w0, lanes, live, nInner, groups);
            groups += kept.groupCount;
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
        assert(groups == kept.groups.data() + bl.laneRows[k + 1] * kept.groupCount);
    });
}

} // namespace host::normals_detail

#endif
