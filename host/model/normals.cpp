// Stage "normals", in three steps over the voxels, each with brick-level neighbour lookups (BrickNeighbours):
//   1. PCA of the neighbour centroids in a sphere of voxel offsets → an unoriented normal and the surface variation
//      σ = λmin / (λ1 + λ2 + λ3) (0 on a plane, larger at edges and corners);
//   2. edge repair: a voxel takes the normal of the flattest neighbour (lowest σ, its own included) whose plane passes
//      within half a voxel of the voxel's centroid. Near a floor–wall edge the mixed neighbourhood tilts the PCA
//      normal; the flattest floor neighbour's plane contains the floor voxel, the wall's plane does not;
//   3. orientation toward the scanner, or by the free-space rule (see model_build.h).
#include "model/model_build.h"

#include "core/context.h"
#include "model/pca.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <glm/vector_relational.hpp>
#include <cmath>

namespace host {

double normalRadiusVoxels(const NormalsConfig& cfg, double h) { return cfg.radius > 0 ? cfg.radius / h : 3.0; }

std::vector<glm::ivec3> sphereOffsets(double r) {
    std::vector<glm::ivec3> out;
    const int R = int(std::floor(r + 1e-9));
    for (int x = -R; x <= R; ++x)
        for (int y = -R; y <= R; ++y)
            for (int z = -R; z <= R; ++z)
                if (double(x * x + y * y + z * z) <= r * r + 1e-9) out.emplace_back(x, y, z);
    return out;
}

namespace {

// Distance (metres) from p along dir to the first occupied voxel at least two voxels out, or 0 when none within reach
// or before the ray leaves the grid's bounding box. The ray is five voxels thick (± one voxel across its main axis)
// so that a one-voxel hole in a sparsely sampled surface does not let it through. Brick lookups are cached per ray.
double freeDistance(const SparseGrid& g, glm::ivec3 lo, glm::ivec3 hi, const glm::vec3& p, glm::dvec3 dir, double reach) {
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
            if (cachedBrick[k] == b) { slots = cachedSlots[k]; break; }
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

// Runs fn(voxel, localCoord, neighbours) for every voxel, in parallel over bricks, reporting progress as `stage`.
template <class Fn>
void forEachVoxelByBrick(Context& ctx, const SparseGrid& grid, int reach, double progressFrom, double progressTo, Fn&& fn) {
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
    if (!(cfg.minSpread >= 0 && cfg.minSpread < 1.0 / 3)) return Error::badInput("normals: minSpread must lie in [0, 1/3)");
    const auto offsets = sphereOffsets(rVox);
    const int R = int(std::floor(rVox + 1e-9));
    const size_t nv = grid.voxelCount();
    const auto& c = pts.centroids;

    // 1. PCA.
    std::vector<glm::vec3> raw(nv, glm::vec3(0.f));
    std::vector<float> variation(nv, 1.f);  // 1 = no normal
    forEachVoxelByBrick(ctx, grid, R, 0.0, 0.6, [&](int32_t v, glm::ivec3 l, const BrickNeighbours& near) {
        const glm::dvec3 cv(c[size_t(v)]);
        double m[6] = {0, 0, 0, 0, 0, 0};
        glm::dvec3 sum(0.0);
        int count = 0;
        for (const auto& d : offsets) {
            const int32_t u = near.at(l, d);
            if (u == EMPTY_SLOT) continue;
            const glm::dvec3 e = glm::dvec3(c[size_t(u)]) - cv;
            sum += e;
            m[0] += e.x * e.x; m[1] += e.x * e.y; m[2] += e.x * e.z;
            m[3] += e.y * e.y; m[4] += e.y * e.z; m[5] += e.z * e.z;
            ++count;
        }
        if (count < cfg.minNeighbours) return;
        const glm::dvec3 mean = sum / double(count);
        const double cov[6] = {m[0] / count - mean.x * mean.x, m[1] / count - mean.x * mean.y,
                               m[2] / count - mean.x * mean.z, m[3] / count - mean.y * mean.y,
                               m[4] / count - mean.y * mean.z, m[5] / count - mean.z * mean.z};
        glm::dvec3 n;
        double sigma = 1;
        if (!pca::smallestEigenvector(cov, n, cfg.minSpread, &sigma)) return;
        raw[size_t(v)] = glm::vec3(n);
        variation[size_t(v)] = float(sigma);
    });
    if (ctx.isCancelled()) return Error::cancelled();

    // 2. Edge repair and 3. orientation.
    std::vector<glm::dvec3> scannersLocal;
    for (const auto& s : scannerOrigins) scannersLocal.push_back(s - grid.cloudOrigin);
    const float tau = float(0.5 * h);
    glm::ivec3 lo(INT32_MAX), hi(INT32_MIN);
    for (const auto& v : grid.voxels) {
        lo = glm::min(lo, v);
        hi = glm::max(hi, v);
    }
    std::vector<glm::vec3> normals(nv, glm::vec3(0.f));
    forEachVoxelByBrick(ctx, grid, R, 0.6, 1.0, [&](int32_t v, glm::ivec3 l, const BrickNeighbours& near) {
        if (variation[size_t(v)] >= 1.f) return;
        const glm::vec3 cv = c[size_t(v)];
        int32_t best = v;
        float bestSigma = variation[size_t(v)];
        for (const auto& d : offsets) {
            const int32_t u = near.at(l, d);
            if (u == EMPTY_SLOT || u == v) continue;
            const float su = variation[size_t(u)];
            if (su > bestSigma || (su == bestSigma && u > best)) continue;
            if (std::abs(glm::dot(cv - c[size_t(u)], raw[size_t(u)])) > tau) continue;
            best = u;
            bestSigma = su;
        }
        glm::dvec3 n(raw[size_t(best)]);
        const uint16_t st = pts.station[size_t(v)];
        if (st != NO_STATION && st < scannersLocal.size()) {
            if (glm::dot(n, scannersLocal[st] - glm::dvec3(cv)) < 0) n = -n;
        } else {
            const double up = freeDistance(grid, lo, hi, cv, n, cfg.freeSpaceReach);
            const double down = freeDistance(grid, lo, hi, cv, -n, cfg.freeSpaceReach);
            if (down > up || (down == up && n.z < 0)) n = -n;
        }
        normals[size_t(v)] = glm::vec3(n);
    });
    if (ctx.isCancelled()) return Error::cancelled();
    return normals;
}

} // namespace host
