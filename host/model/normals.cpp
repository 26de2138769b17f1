// Stage "normals", in three steps over the voxels, each with brick-level neighbour lookups (BrickNeighbours):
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
// bit-identical centroids: the choices of step 2 hinge on near-ties, which a float/double difference would tip.
#include "model/model_build.h"

#include "core/context.h"
#include "model/pca.h"
#include "shaders/shared/voxel_model.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <glm/vector_relational.hpp>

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

// The edge repair's constants are the kernels' (shaders/shared/voxel_model.h), so both paths cannot drift apart.
constexpr float REPAIR_EPS = shaders::VOXEL_REPAIR_EPS;
constexpr float REPAIR_FLATNESS = shaders::VOXEL_REPAIR_FLATNESS;
constexpr float REPAIR_COS = shaders::VOXEL_REPAIR_COS;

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

// Runs fn(voxel, localCoord, neighbours) for every voxel, in parallel over bricks, reporting progress as `stage`.
template <class Fn>
void forEachVoxelByBrick(Context& ctx, const SparseGrid& grid, int reach, double progressFrom, double progressTo,
                         Fn&& fn) {
    const BrickTable& bt = grid.bricks;
    const size_t nBricks = bt.origins.size();
    std::atomic<size_t> done{0};
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nBricks, 16), [&](const tbb::blocked_range<size_t>& r) {
        if (ctx.isCancelled()) return;
        BrickNeighbours near(bt, reach);
        for (size_t b = r.begin(); b < r.end(); ++b) {
            near.load(int32_t(b));
            const int32_t* own = bt.brickSlots(int32_t(b));
            for (int s = 0; s < BRICK_VOXELS; ++s)
                if (own[s] != EMPTY_SLOT) fn(own[s], BrickNeighbours::localOfSlot(s), near);
        }
        const size_t d = done.fetch_add(r.size()) + r.size();
        ctx.progress("normals", progressFrom + (progressTo - progressFrom) * double(d) / double(nBricks));
    });
}

} // namespace

Result<std::vector<glm::vec3>> estimateNormals(Context& ctx, const NormalsConfig& cfg, const SparseGrid& grid,
                                               const Downsampled& pts, const std::vector<glm::dvec3>& scannerOrigins) {
    ScopedTimer timer(ctx, "normals");
    const double h = grid.voxelSize;
    const double rVox = normalRadiusVoxels(cfg, h);
    if (!(rVox >= 1 && rVox <= 8))
        return Error::badInput("--normal-radius " + std::to_string(rVox * h) + " m is " + std::to_string(rVox) +
                               " voxels; it must lie in [1, 8] voxels (voxel " + std::to_string(h) + " m)");
    if (cfg.minNeighbours < 3) return Error::badInput("normals: minNeighbours must be at least 3");
    if (!(cfg.minSpread >= 0 && cfg.minSpread < 1.0 / 3))
        return Error::badInput("normals: minSpread must lie in [0, 1/3)");
    if (!(cfg.wideRadiusFactor >= 1)) return Error::badInput("normals: wideRadiusFactor must be at least 1");
    size_t inner = 0, whole = 0;
    const std::vector<glm::ivec3> wide = normalOffsets(cfg, rVox, inner, whole);
    const std::vector<glm::ivec3> offsets(wide.begin(), wide.begin() + std::ptrdiff_t(whole));
    const int R = int(std::floor(rVox + 1e-9));
    const int wideR = int(std::floor(wideRadiusVoxels(cfg, rVox) + 1e-9));
    const size_t nv = grid.voxelCount();
    const auto& c = pts.centroids;

    // 1. PCA, with refinedEdges at two scales: the inner sphere is the first `inner` offsets; where neither fits a
    //    plane, the wide sphere continues the moments.
    std::vector<glm::vec3> raw(nv, glm::vec3(0.f));
    std::vector<float> variation(nv, 1.f); // 1 = no normal
    forEachVoxelByBrick(ctx, grid, wideR, 0.0, 0.6, [&](int32_t v, glm::ivec3 l, const BrickNeighbours& near) {
        const glm::vec3 cv = c[size_t(v)];
        // Moments relative to the voxel's own centroid; the inner sphere (the first `inner` offsets) is fitted between
        // the two loops, as the kernel does.
        float m[6] = {0, 0, 0, 0, 0, 0};
        glm::vec3 sum(0.f);
        unsigned count = 0;
        auto accumulate = [&](size_t k0, size_t k1) {
            for (size_t k = k0; k < k1; ++k) {
                const int32_t u = near.at(l, wide[k]);
                if (u == EMPTY_SLOT) continue;
                const glm::vec3 e = c[size_t(u)] - cv;
                sum += e;
                m[0] += e.x * e.x;
                m[1] += e.x * e.y;
                m[2] += e.x * e.z;
                m[3] += e.y * e.y;
                m[4] += e.y * e.z;
                m[5] += e.z * e.z;
                ++count;
            }
        };
        glm::vec3 acc(0.f); // the fits' normals, weighted by 1 / (σ + ε)², signs aligned to the first
        float bestSigma = 1;
        auto fit = [&](const float* mo, glm::vec3 s1, unsigned n) {
            if (n < unsigned(cfg.minNeighbours)) return;
            const float inv = 1.f / float(n);
            const glm::vec3 mean = s1 * inv;
            const float cov[6] = {mo[0] * inv - mean.x * mean.x, mo[1] * inv - mean.x * mean.y,
                                  mo[2] * inv - mean.x * mean.z, mo[3] * inv - mean.y * mean.y,
                                  mo[4] * inv - mean.y * mean.z, mo[5] * inv - mean.z * mean.z};
            glm::vec3 nrm;
            float sigma = 1;
            if (!pca::smallestEigenvector(cov, nrm, float(cfg.minSpread), &sigma)) return;
            const float w = 1.f / ((sigma + REPAIR_EPS) * (sigma + REPAIR_EPS));
            acc += (glm::dot(acc, nrm) < 0.f ? -w : w) * nrm;
            bestSigma = std::min(bestSigma, sigma);
        };
        accumulate(0, inner);
        if (inner < whole) fit(m, sum, count);
        accumulate(inner, whole);
        fit(m, sum, count);
        if (bestSigma >= 1 && whole < wide.size()) {
            accumulate(whole, wide.size());
            fit(m, sum, count);
        }
        if (bestSigma >= 1) return;
        raw[size_t(v)] = glm::normalize(acc);
        variation[size_t(v)] = float(bestSigma);
    });
    if (ctx.isCancelled()) return Error::cancelled();

    // 2. Edge repair and 3. orientation.
    std::vector<glm::dvec3> scannersLocal;
    for (const auto& s : scannerOrigins) scannersLocal.push_back(s - grid.cloudOrigin);
    const float tau = float(0.5 * h);
    const float distanceWeight = cfg.refinedEdges ? 1.f / tau : 0.f; // 0: the flattest candidate picks the plane
    std::vector<glm::vec3> normals(nv, glm::vec3(0.f));
    forEachVoxelByBrick(ctx, grid, R, 0.6, 1.0, [&](int32_t v, glm::ivec3 l, const BrickNeighbours& near) {
        const glm::vec3 cv = c[size_t(v)];
        // The candidate with the lowest score d · distanceWeight + σ · REPAIR_FLATNESS (ties to the lower index) picks
        // the plane: the flattest, or (refinedEdges) a flat plane near the centroid. The normals of the candidates on
        // that plane (within 25° of it) are averaged with weights 1 / (σ + ε)². With refinedEdges a voxel without a
        // fit of its own (a line, too few neighbours) takes the plane of its candidates, if any.
        const bool own = variation[size_t(v)] < 1.f;
        if (!own && !cfg.refinedEdges) return;
        int32_t best = own ? v : -1;
        float bestScore = own ? variation[size_t(v)] * REPAIR_FLATNESS : 1e30f; // its own plane: d = 0
        for (const auto& d : offsets) {
            const int32_t u = near.at(l, d);
            if (u == EMPTY_SLOT || u == v) continue;
            const float su = variation[size_t(u)];
            if (su >= 1.f) continue;
            const float flat = su * REPAIR_FLATNESS; // a lower bound of the score: skip the loads when it cannot win
            if (flat > bestScore || (flat == bestScore && u > best)) continue;
            const float dist = std::abs(glm::dot(cv - c[size_t(u)], raw[size_t(u)]));
            if (dist > tau) continue;
            const float score = dist * distanceWeight + flat;
            if (score > bestScore || (score == bestScore && u > best)) continue;
            best = u;
            bestScore = score;
        }
        if (best < 0) return;
        const glm::vec3 ref = raw[size_t(best)];
        glm::vec3 acc(0.f);
        for (const auto& d : offsets) {
            const int32_t u = near.at(l, d);
            if (u == EMPTY_SLOT) continue;
            const float su = variation[size_t(u)];
            if (su >= 1.f) continue;
            const glm::vec3 nu = raw[size_t(u)];
            if (std::abs(glm::dot(cv - c[size_t(u)], nu)) > tau) continue;
            const float align = glm::dot(nu, ref);
            if (std::abs(align) < REPAIR_COS) continue;
            const float w = 1.f / ((su + REPAIR_EPS) * (su + REPAIR_EPS));
            acc += (align < 0.f ? -w : w) * nu;
        }
        if (acc == glm::vec3(0.f)) acc = ref; // the voxel's own normal may lie off the chosen plane
        glm::dvec3 n = glm::normalize(glm::dvec3(acc));
        const uint16_t st = pts.station[size_t(v)];
        if (st != NO_STATION && st < scannersLocal.size() && glm::dot(n, scannersLocal[st] - glm::dvec3(cv)) < 0)
            n = -n;
        normals[size_t(v)] = glm::vec3(n);
    });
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
