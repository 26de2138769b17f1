// Stage "normals", step 2 (the edge repair) and step 3 (toward a scanner) eight voxels at a time: a block's plane tile
// replayed from step 1's load of the block (KeptLoads, normals_lanes_fit.cpp), and the repair's two passes over a
// lane row's live offsets, each lane running repairGathered's float operations in its order, so the normals equal
// normals.cpp's one-voxel-at-a-time path bit for bit. The tiles' scheme: normals_lanes_tile.h.
#include "model/normals_lanes_tile.h"

#if WALKSCAN_NORMALS_AVX2

#include <tbb/enumerable_thread_specific.h>

#include <immintrin.h>

#include <algorithm>
#include <cmath>

namespace host::normals_detail {

namespace {

// ── Step 2 ───────────────────────────────────────────────────────────────────────────────────────────────────────
// repairGathered lane by lane: the block's radius neighbourhood as a dense tile of the VoxelPlane records (8 float
// channels) and the voxel indices (−1 where empty). Both passes run over the row's live offsets in the list's order;
// an empty offset is never a candidate and adds +0 to the weighted sum, so each lane sees the candidates, the choices
// and the partial sums of repairGathered.
class PlaneTile : public LaneTile {
  public:
    explicit PlaneTile(int pad) : LaneTile(pad), m_index(cells(), -1) {
        for (auto& ch : m_f) ch.assign(cells(), 0.f);
        m_f[3].assign(cells(), 1.f);
    }
    // One pass over step 1's load of the block, in its order: each cell's record copied into the channels, the record
    // AHEAD cells on asked for (a prefetch). The records of the neighbour bricks are scattered over the 32-byte table
    // (57 MB for the 7M building): read where they are found, each miss stalled the copy (a tenth of the repair's
    // samples); all of a block's asked for before the copy, most had left the first-level cache when it came.
    void load(const KeptLoads& kept, size_t k, int axis, const VoxelPlane* planes) {
        for (const int i : written()) {
            m_index[size_t(i)] = -1;
            m_f[3][size_t(i)] = 1.f; // no plane
        }
        constexpr size_t AHEAD = 48;
        const size_t b = kept.begin[k], n = kept.end[k] - b;
        const int32_t* voxels = kept.voxel.data() + b;
        for (size_t i = 0; i < std::min(n, AHEAD); ++i) __builtin_prefetch(planes + voxels[i]);
        float* ch[8];
        for (int c = 0; c < 8; ++c) ch[c] = m_f[c].data(); // once: a channel's store might change m_f, for all we say
        int32_t* index = m_index.data();
        size_t at = 0;
        replay(axis, kept.cell.data() + b, voxels, n, [&](size_t cell, int32_t u) {
            if (at + AHEAD < n) __builtin_prefetch(planes + voxels[at + AHEAD]);
            ++at;
            index[cell] = u;
            const VoxelPlane& q = planes[size_t(u)];
            const float f[8] = {q.centroid.x, q.centroid.y, q.centroid.z, q.sigma,
                                q.normal.x,   q.normal.y,   q.normal.z,   q.weight};
            for (int c = 0; c < 8; ++c) ch[c][cell] = f[c];
        });
    }
    /// Channels: 0–2 centroid, 3 σ (1 where empty: no plane), 4–6 normal, 7 weight (the others stale where empty:
    /// never used there).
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

// The tile's channels and voxel indices, read through pointers taken once per lane row (read through the tile, each
// offset reloaded them: the store of its plane distance might have changed them, for all the compiler knew).
struct PlaneChannels {
    const float *cx, *cy, *cz, *sigma, *nx, *ny, *nz, *weight;
    const int32_t* index;
};

// |(cv − q.centroid) · q.normal| where the tile's record at o has a plane, else ∞ (an empty cell's σ is 1: no plane):
// as repairGathered (glm::dot sums (x + y) + z).
__attribute__((target("avx2"))) inline __m256 planeDistance(const PlaneChannels& t, int o, __m256 sigma, __m256 cx,
                                                            __m256 cy, __m256 cz) {
    const __m256 dx = _mm256_sub_ps(cx, _mm256_loadu_ps(t.cx + o)), dy = _mm256_sub_ps(cy, _mm256_loadu_ps(t.cy + o)),
                 dz = _mm256_sub_ps(cz, _mm256_loadu_ps(t.cz + o));
    const __m256 dot = _mm256_add_ps(
        _mm256_add_ps(_mm256_mul_ps(dx, _mm256_loadu_ps(t.nx + o)), _mm256_mul_ps(dy, _mm256_loadu_ps(t.ny + o))),
        _mm256_mul_ps(dz, _mm256_loadu_ps(t.nz + o)));
    return _mm256_blendv_ps(_mm256_set1_ps(INFINITY), _mm256_andnot_ps(_mm256_set1_ps(-0.f), dot),
                            _mm256_cmp_ps(sigma, _mm256_set1_ps(1.f), _CMP_LT_OQ));
}

// The repair's first pass at one offset (the tile's cell o) for eight voxels: its plane distance, kept in `dist` for
// the second pass, and its offer to the running choice. An empty cell's distance is ∞ (its σ is 1), so it is never a
// candidate and the second pass never takes it, as where repairGathered finds no neighbour: no test of its index.
__attribute__((target("avx2"))) inline void offerPlane(const PlaneChannels& t, int o, float* dist, __m256 cx, __m256 cy,
                                                       __m256 cz, __m256i self, __m256 dw, __m256 tau,
                                                       ChoiceLanes& chain) {
    const __m256i u = _mm256_loadu_si256(reinterpret_cast<const __m256i_u*>(t.index + o));
    const __m256 sigma = _mm256_loadu_ps(t.sigma + o);
    const __m256 d = planeDistance(t, o, sigma, cx, cy, cz);
    const __m256 score = _mm256_add_ps(_mm256_mul_ps(d, dw), _mm256_mul_ps(sigma, _mm256_set1_ps(REPAIR_FLATNESS)));
    const __m256i other = _mm256_cmpeq_epi32(u, self); // inverted below
    chain.offer(u, score, _mm256_andnot_ps(_mm256_castsi256_ps(other), _mm256_cmp_ps(d, tau, _CMP_LE_OQ)));
    _mm256_store_ps(dist, d);
}

// The chosen planes' normals of eight lanes (0 where best is −1), as three vectors: each record's normal and weight
// one 16-byte load, transposed.
__attribute__((target("avx2"))) inline void chosenNormals(const VoxelPlane* planes, const int32_t* best, __m256& rx,
                                                          __m256& ry, __m256& rz) {
    static const float NONE[4] = {0.f, 0.f, 0.f, 0.f};
    __m128 r[8];
    for (int w = 0; w < 8; ++w) r[w] = _mm_loadu_ps(best[w] >= 0 ? &planes[size_t(best[w])].normal.x : NONE);
    // 4×4 transposes of lanes 0–3 and 4–7: (x, y, z, weight) rows to x, y and z columns.
    const __m128 a0 = _mm_unpacklo_ps(r[0], r[1]), a1 = _mm_unpacklo_ps(r[2], r[3]), a2 = _mm_unpackhi_ps(r[0], r[1]),
                 a3 = _mm_unpackhi_ps(r[2], r[3]);
    const __m128 b0 = _mm_unpacklo_ps(r[4], r[5]), b1 = _mm_unpacklo_ps(r[6], r[7]), b2 = _mm_unpackhi_ps(r[4], r[5]),
                 b3 = _mm_unpackhi_ps(r[6], r[7]);
    rx = _mm256_set_m128(_mm_movelh_ps(b0, b1), _mm_movelh_ps(a0, a1));
    ry = _mm256_set_m128(_mm_movehl_ps(b1, b0), _mm_movehl_ps(a1, a0));
    rz = _mm256_set_m128(_mm_movelh_ps(b2, b3), _mm_movelh_ps(a2, a3));
}

// The repair of the 8 voxels of the tile row at `base` over the live offsets (cell steps) off[0, n); `dist` (n of them)
// keeps the first pass's plane distances for the second.
__attribute__((target("avx2"))) void laneRepairAvx2(const RepairParams& p, const PlaneTile& tile,
                                                    const VoxelPlane* planes, int base, const int32_t* off, size_t n,
                                                    LaneFloats* dist, LaneRepair& out) {
    const PlaneChannels t{tile.channel(0), tile.channel(1), tile.channel(2), tile.channel(3), tile.channel(4),
                          tile.channel(5), tile.channel(6), tile.channel(7), tile.index()};
    const float *NX = t.nx, *NY = t.ny, *NZ = t.nz, *WT = t.weight;
    const __m256 sign = _mm256_set1_ps(-0.f), one = _mm256_set1_ps(1.f), tau = _mm256_set1_ps(p.tau),
                 dw = _mm256_set1_ps(p.distanceWeight), flat = _mm256_set1_ps(REPAIR_FLATNESS),
                 zero = _mm256_setzero_ps();
    const __m256i none = _mm256_set1_epi32(-1);
    const __m256 cx = _mm256_loadu_ps(t.cx + base), cy = _mm256_loadu_ps(t.cy + base),
                 cz = _mm256_loadu_ps(t.cz + base);
    const __m256 selfSigma = _mm256_loadu_ps(t.sigma + base);
    const __m256i self = _mm256_loadu_si256(reinterpret_cast<const __m256i_u*>(t.index + base));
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
    __m256 rx, ry, rz;
    chosenNormals(planes, out.best, rx, ry, rz);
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
        const uint8_t* groups = kept.groups.data() + bl.laneRows[k] * kept.groupCount;
        forEachLaneRow(tile, [&](int p, int q, int w0, unsigned lanes) {
            const int base = (p * L.span + q) * L.span + R + w0;
            const size_t n = LaneTile::keptOffsets(st, groups, scratch.live.data());
            groups += kept.groupCount;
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
