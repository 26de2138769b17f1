// The straightforward form of stage "normals": every offset of the sphere looked up in the brick table
// (BrickNeighbours::at), one by one, empty or not. estimateNormals (normals.cpp) visits the same neighbours in the
// same order through row bitmasks; this version is what the tests hold it to, bit for bit.
#include "model/normals_fit.h"

#include "core/context.h"

#include <tbb/parallel_for.h>

#include <atomic>

namespace host {

namespace {

using namespace normals_detail;

// Steps 2 and 3 for voxel v: the edge repair over its radius sphere and the orientation toward `scanner` (local
// metres; null: none, the free-space rule orients it later). sphere(visit) calls visit(u) for every occupied
// neighbour u of the radius sphere (parts INNER and SHELL) in offset order; it is called twice. Returns (0, 0, 0)
// where the voxel gets no normal.
template <class Sphere>
inline glm::vec3 repairVoxel(const RepairParams& p, const glm::vec3* c, const glm::vec3* raw, const float* variation,
                             int32_t v, const glm::dvec3* scanner, Sphere&& sphere) {
    const glm::vec3 cv = c[size_t(v)];
    // The candidate with the lowest score d · distanceWeight + σ · REPAIR_FLATNESS (ties to the lower index) picks the
    // plane: the flattest, or (refinedEdges) a flat plane near the centroid. The normals of the candidates on that
    // plane (within 25° of it) are averaged with weights 1 / (σ + ε)². With refinedEdges a voxel without a fit of its
    // own (a line, too few neighbours) takes the plane of its candidates, if any.
    const bool own = variation[size_t(v)] < 1.f;
    if (!own && !p.refinedEdges) return glm::vec3(0.f);
    int32_t best = own ? v : -1;
    float bestScore = own ? variation[size_t(v)] * REPAIR_FLATNESS : 1e30f; // its own plane: d = 0
    sphere([&](int32_t u) {
        if (u == v) return;
        const float su = variation[size_t(u)];
        if (su >= 1.f) return;
        const float flat = su * REPAIR_FLATNESS; // a lower bound of the score: skip the loads when it cannot win
        if (flat > bestScore || (flat == bestScore && u > best)) return;
        const float dist = std::abs(glm::dot(cv - c[size_t(u)], raw[size_t(u)]));
        if (dist > p.tau) return;
        const float score = dist * p.distanceWeight + flat;
        if (score > bestScore || (score == bestScore && u > best)) return;
        best = u;
        bestScore = score;
    });
    if (best < 0) return glm::vec3(0.f);
    const glm::vec3 ref = raw[size_t(best)];
    glm::vec3 acc(0.f);
    sphere([&](int32_t u) {
        const float su = variation[size_t(u)];
        if (su >= 1.f) return;
        const glm::vec3 nu = raw[size_t(u)];
        if (std::abs(glm::dot(cv - c[size_t(u)], nu)) > p.tau) return;
        const float align = glm::dot(nu, ref);
        if (std::abs(align) < REPAIR_COS) return;
        const float w = 1.f / ((su + REPAIR_EPS) * (su + REPAIR_EPS));
        acc += (align < 0.f ? -w : w) * nu;
    });
    if (acc == glm::vec3(0.f)) acc = ref; // the voxel's own normal may lie off the chosen plane
    glm::dvec3 n = glm::normalize(glm::dvec3(acc));
    if (scanner && glm::dot(n, *scanner - glm::dvec3(cv)) < 0) n = -n;
    return glm::vec3(n);
}

// Runs fn(voxel, localCoord, neighbours) for every voxel, in parallel over bricks, reporting progress.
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

Result<std::vector<glm::vec3>> estimateNormalsReference(Context& ctx, const NormalsConfig& cfg, const SparseGrid& grid,
                                                        const Downsampled& pts,
                                                        const std::vector<glm::dvec3>& scannerOrigins) {
    ScopedTimer timer(ctx, "normals");
    const double h = grid.voxelSize;
    WS_TRY(checkNormalsConfig(cfg, h));
    const double rVox = normalRadiusVoxels(cfg, h);
    size_t inner = 0, whole = 0;
    const std::vector<glm::ivec3> wide = normalOffsets(cfg, rVox, inner, whole);
    const size_t ends[3] = {inner, whole, wide.size()};
    const int R = int(std::floor(rVox + 1e-9));
    const int wideR = int(std::floor(wideRadiusVoxels(cfg, rVox) + 1e-9));
    const size_t nv = grid.voxelCount();
    const glm::vec3* c = pts.centroids.data();

    // 1. PCA over the offsets of each part, one lookup per offset.
    const FitParams fp{unsigned(cfg.minNeighbours), float(cfg.minSpread), inner < whole, whole < wide.size()};
    std::vector<glm::vec3> raw(nv, glm::vec3(0.f));
    std::vector<float> variation(nv, 1.f); // 1 = no normal
    forEachVoxelByBrick(ctx, grid, wideR, 0.0, 0.6, [&](int32_t v, glm::ivec3 l, const BrickNeighbours& near) {
        auto part = [&](int k, auto&& add) {
            for (size_t i = k == 0 ? 0 : ends[k - 1]; i < ends[k]; ++i) {
                const int32_t u = near.at(l, wide[i]);
                if (u != EMPTY_SLOT) add(u);
            }
        };
        fitVoxel(fp, c, c[size_t(v)], part, raw[size_t(v)], variation[size_t(v)]);
    });
    if (ctx.isCancelled()) return Error::cancelled();

    // 2. Edge repair and 3. orientation over the radius sphere.
    std::vector<glm::dvec3> scannersLocal;
    for (const auto& s : scannerOrigins) scannersLocal.push_back(s - grid.cloudOrigin);
    const float tau = float(0.5 * h);
    const RepairParams rp{tau, cfg.refinedEdges ? 1.f / tau : 0.f, cfg.refinedEdges};
    std::vector<glm::vec3> normals(nv, glm::vec3(0.f));
    forEachVoxelByBrick(ctx, grid, R, 0.6, 1.0, [&](int32_t v, glm::ivec3 l, const BrickNeighbours& near) {
        auto sphere = [&](auto&& visit) {
            for (size_t i = 0; i < whole; ++i) {
                const int32_t u = near.at(l, wide[i]);
                if (u != EMPTY_SLOT) visit(u);
            }
        };
        const uint16_t st = pts.station[size_t(v)];
        const glm::dvec3* scanner = st != NO_STATION && st < scannersLocal.size() ? &scannersLocal[st] : nullptr;
        normals[size_t(v)] = repairVoxel(rp, c, raw.data(), variation.data(), v, scanner, sphere);
    });
    if (ctx.isCancelled()) return Error::cancelled();
    orientByFreeSpaceReference(cfg, grid, pts, normals);
    return normals;
}

} // namespace host
