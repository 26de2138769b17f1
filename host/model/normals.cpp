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
//   3. orientation toward the scanner, or by the free-space rule (model_build.h; free_space.cpp).
// All in float, in the GPU kernels' order (shaders/voxel_pca.comp, voxel_orient.comp), on the down-sampling's
// bit-identical centroids: the choices of step 2 hinge on near-ties, which a float/double difference would tip. The
// arithmetic is normals_fit.h's; normals_rows.h finds the neighbours (RowNeighbours: the sphere as chords along z over
// 24-bit occupancy words of each brick's rows). Where the CPU has AVX2, steps 1 and 2 run eight voxels at a time
// instead (normals_lanes_*.cpp): 8 voxels of a row are the 8 lanes, a block of 2³ bricks and its neighbourhood a dense
// tile in which each offset of the sphere is one load per channel, and every lane runs the scalar path's float
// operations in its order. normals_reference.cpp looks every offset up one by one; all three give the same normals bit
// for bit.
#include "model/normals_rows.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <glm/vector_relational.hpp>
#include <optional>

#include <sys/mman.h>

namespace host {

namespace {

// Advises the whole 2 MB pages inside [p, p + bytes) into transparent huge pages, before anything touches them. The
// stage's tables of a few MB (the brick rows', allocateTable's 4 KB pages below its 16 MB) and the returned normals
// (std::vector's memory) were 11,500 page faults on the 7M office, 0.13 of its 0.58 CPU s in the kernel; in 2 MB pages
// they are a few dozen. Advice only: where refused, 4 KB pages as before. Smaller spans are left alone (the partial
// pages at the ends stay in 4 KB pages, so nothing beyond the table is backed).
void adviseHugePages([[maybe_unused]] const void* p, [[maybe_unused]] size_t bytes) {
#ifdef MADV_HUGEPAGE
    constexpr uintptr_t HUGE_PAGE = uintptr_t(2) << 20;
    const auto begin = (reinterpret_cast<uintptr_t>(p) + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1);
    const auto end = (reinterpret_cast<uintptr_t>(p) + bytes) & ~(HUGE_PAGE - 1);
    if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#endif
}

template <class V> void adviseHugePages(const V& v) {
    adviseHugePages(v.data(), v.capacity() * sizeof(typename V::value_type));
}

} // namespace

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

namespace normals_detail {

std::vector<Chord> chordsOf(const std::vector<glm::ivec3>& offsets, size_t k0, size_t k1) {
    std::vector<Chord> out;
    for (size_t k = k0; k < k1; ++k) {
        const glm::ivec3 d = offsets[k];
        if (out.empty() || out.back().dx != d.x || out.back().dy != d.y) out.push_back({d.x, d.y, 0});
        out.back().dzBits |= 1u << (d.z + 8);
    }
    return out;
}

BrickRows::BrickRows(const BrickTable& bt)
    : table(&bt), masks(bt.origins.size() * 64), near(bt.origins.size() * 27), rowStart(bt.origins.size() * 64) {
    const size_t nb = bt.origins.size();
    adviseHugePages(masks); // allocated, not yet touched
    adviseHugePages(near);
    adviseHugePages(rowStart);
    std::vector<int32_t> count(nb + 1, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nb, 256), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t b = r.begin(); b < r.end(); ++b) {
            const int32_t* s = bt.brickSlots(int32_t(b));
            int n = 0;
            for (int row = 0; row < 64; ++row) {
                unsigned bits = 0;
                for (int z = 0; z < 8; ++z) bits |= unsigned(s[row * 8 + z] != EMPTY_SLOT) << z;
                masks[b * 64 + size_t(row)] = uint8_t(bits);
                n += __builtin_popcount(bits);
            }
            count[b] = n;
            const glm::ivec3 bc = bt.origins[b] >> BRICK_LOG2;
            for (int i = 0; i < 27; ++i)
                near[b * 27 + size_t(i)] =
                    i == 13 ? int32_t(b) : bt.findBrick(bc + glm::ivec3(i / 9 - 1, i / 3 % 3 - 1, i % 3 - 1));
        }
    });
    int32_t total = 0; // the bricks' voxel counts → where each brick's voxels start in `packed`
    for (size_t b = 0; b <= nb; ++b) total += std::exchange(count[b], total);
    packed.reserve(size_t(total));
    adviseHugePages(packed);
    packed.resize(size_t(total));
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nb, 256), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t b = r.begin(); b < r.end(); ++b) {
            const int32_t* s = bt.brickSlots(int32_t(b));
            int32_t at = count[b];
            for (int row = 0; row < 64; ++row) {
                rowStart[b * 64 + size_t(row)] = at;
                for (int z = 0; z < 8; ++z)
                    if (s[row * 8 + z] != EMPTY_SLOT) packed[size_t(at++)] = s[row * 8 + z];
            }
        }
    });
}

} // namespace normals_detail

namespace {

using namespace normals_detail;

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

// Runs fn(voxel, localCoord, rows) for every voxel, in parallel over bricks, reporting progress.
template <class Fn>
void forEachVoxelByRows(Context& ctx, const BrickRows& src, int pad, double progressFrom, double progressTo, Fn&& fn) {
    forEachBrickByRows(ctx, src, pad, progressFrom, progressTo, [&](int32_t b, const RowNeighbours& rows) {
        const int32_t* own = src.table->brickSlots(b);
        for (int s = 0; s < BRICK_VOXELS; ++s)
            if (own[s] != EMPTY_SLOT) fn(own[s], BrickNeighbours::localOfSlot(s), rows);
    });
}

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
    const BrickRows brickRows(grid.bricks);
    NormalsSetup s;
    s.grid = &grid;
    s.centroids = pts.centroids.data();
    s.rows = &brickRows;
    s.offsets = normalOffsets(cfg, rVox, s.inner, s.whole);
    s.chords[INNER] = chordsOf(s.offsets, 0, s.inner);
    s.chords[SHELL] = chordsOf(s.offsets, s.inner, s.whole);
    s.chords[WIDE] = chordsOf(s.offsets, s.whole, s.offsets.size());
    s.radius = int(std::floor(rVox + 1e-9));
    s.wideRadius = int(std::floor(wideRadiusVoxels(cfg, rVox) + 1e-9));
    s.fit = {unsigned(cfg.minNeighbours), float(cfg.minSpread), s.inner < s.whole, s.whole < s.offsets.size()};
    const size_t nv = grid.voxelCount();
    const glm::vec3* c = s.centroids;

    // 1. PCA over the chords of each part. Every voxel's record is written here; TableAllocator leaves them unwritten
    //    until then (57 MB for the 7M office, in huge pages where granted: in 4 KB pages the first touch cost a tenth
    //    of the stage's CPU time).
    std::vector<VoxelPlane, TableAllocator<VoxelPlane>> planes(nv);
#if WALKSCAN_NORMALS_AVX2
    std::optional<LaneBlocks> blocks;
    std::optional<KeptLoads> kept;
    if (vectorPathEnabled()) {
        s.blocks = &blocks.emplace(brickRows);
        kept.emplace();
    }
#endif
    if (vectorPathEnabled()) {
#if WALKSCAN_NORMALS_AVX2
        fitPlanesLanes(ctx, s, planes.data(), *kept);
#endif
    } else {
        forEachVoxelByRows(ctx, brickRows, s.wideRadius, 0.0, 0.6,
                           [&](int32_t v, glm::ivec3 l, const RowNeighbours& rows) {
                               auto part = [&](int k, auto&& add) { rows.forEach(s.chords[k], l, add); };
                               VoxelPlane& q = planes[size_t(v)];
                               q.centroid = c[size_t(v)];
                               fitVoxel(s.fit, c, q.centroid, part, q.normal, q.sigma);
                               q.weight = 1.f / ((q.sigma + REPAIR_EPS) * (q.sigma + REPAIR_EPS));
                           });
    }
    if (ctx.isCancelled()) return Error::cancelled();

    // 2. Edge repair and 3. orientation over the radius sphere: each voxel's neighbours and their plane distances
    //    gathered once (RepairScratch), for both of the repair's passes.
    std::vector<glm::dvec3> scannersLocal;
    for (const auto& o : scannerOrigins) scannersLocal.push_back(o - grid.cloudOrigin);
    const float tau = float(0.5 * h);
    const RepairParams rp{tau, cfg.refinedEdges ? 1.f / tau : 0.f, cfg.refinedEdges};
    std::vector<glm::vec3> normals;
    normals.reserve(nv);
    adviseHugePages(normals); // before the zero fill, its first touch
    normals.resize(nv);
    if (vectorPathEnabled()) {
#if WALKSCAN_NORMALS_AVX2
        repairLanes(ctx, s, rp, planes.data(), *kept, pts, scannersLocal, normals.data());
#endif
    } else {
        tbb::enumerable_thread_specific<RepairScratch> scratch([&] { return RepairScratch(s.whole); });
        forEachVoxelByRows(ctx, brickRows, s.radius, 0.6, 1.0, [&](int32_t v, glm::ivec3 l, const RowNeighbours& rows) {
            RepairScratch& rs = scratch.local();
            size_t n = 0;
            auto collect = [&](int32_t u) { rs.voxel[n++] = u; };
            rows.forEach(s.chords[INNER], l, collect);
            rows.forEach(s.chords[SHELL], l, collect);
            const uint16_t st = pts.station[size_t(v)];
            const glm::dvec3* scanner = st != NO_STATION && st < scannersLocal.size() ? &scannersLocal[st] : nullptr;
            normals[size_t(v)] = repairGathered(rp, planes.data(), v, scanner, rs, n);
        });
    }
    if (ctx.isCancelled()) return Error::cancelled();
    orientByFreeSpace(cfg, grid, pts, normals);
    return normals;
}

} // namespace host
