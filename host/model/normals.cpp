// Stage "normals": PCA over a sphere of neighbour voxels with brick-level lookups: for each brick, the bricks its
// voxels' neighbourhoods can reach are found once, then every neighbour is a slot read in a small table.
#include "model/model_build.h"

#include "core/context.h"
#include "model/pca.h"

#include <tbb/parallel_for.h>

#include <atomic>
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

// Distance (metres) from p along dir to the first occupied voxel at least two voxels out, or 0 when none within reach.
double freeDistance(const SparseGrid& g, const glm::vec3& p, glm::dvec3 dir, double reach) {
    const double h = g.voxelSize;
    const glm::ivec3 self = g.voxelOf(p);
    for (double t = 2 * h; t <= reach; t += 0.5 * h) {
        const glm::ivec3 v = g.voxelOf(glm::vec3(glm::dvec3(p) + dir * t));
        if (v == self) continue;
        if (g.bricks.voxelAt(v) != EMPTY_SLOT) return t;
    }
    return 0;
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
    const auto offsets = sphereOffsets(rVox);
    const int R = int(std::floor(rVox + 1e-9));
    const int nb = (R + BRICK_DIM - 1) / BRICK_DIM;  // neighbour bricks on each side
    const int span = 2 * nb + 1;
    std::vector<glm::vec3> scannersLocal;
    for (const auto& s : scannerOrigins) scannersLocal.emplace_back(s - grid.cloudOrigin);

    const BrickTable& bt = grid.bricks;
    const size_t nBricks = bt.origins.size();
    std::vector<glm::vec3> normals(grid.voxelCount(), glm::vec3(0.f));
    std::atomic<size_t> done{0};
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nBricks, 16), [&](const tbb::blocked_range<size_t>& r) {
        std::vector<const int32_t*> near(size_t(span * span * span));
        for (size_t b = r.begin(); b < r.end(); ++b) {
            const glm::ivec3 bc = bt.origins[b] >> BRICK_LOG2;
            for (int x = 0; x < span; ++x)
                for (int y = 0; y < span; ++y)
                    for (int z = 0; z < span; ++z) {
                        const int32_t nbIdx = bt.findBrick(bc + glm::ivec3(x - nb, y - nb, z - nb));
                        near[size_t((x * span + y) * span + z)] = nbIdx < 0 ? nullptr : bt.brickSlots(nbIdx);
                    }
            const int32_t* own = bt.brickSlots(int32_t(b));
            for (int s = 0; s < BRICK_VOXELS; ++s) {
                const int32_t v = own[s];
                if (v == EMPTY_SLOT) continue;
                const glm::ivec3 l(s >> 6, (s >> 3) & 7, s & 7);
                const glm::dvec3 c(pts.centroids[size_t(v)]);
                double m[6] = {0, 0, 0, 0, 0, 0};
                glm::dvec3 sum(0.0);
                int count = 0;
                for (const auto& d : offsets) {
                    const glm::ivec3 q = l + d + nb * BRICK_DIM;  // ≥ 0
                    const int32_t* slots = near[size_t(((q.x >> 3) * span + (q.y >> 3)) * span + (q.z >> 3))];
                    if (!slots) continue;
                    const int32_t u = slots[BrickTable::slotOf(q & 7)];
                    if (u == EMPTY_SLOT) continue;
                    const glm::dvec3 e = glm::dvec3(pts.centroids[size_t(u)]) - c;
                    sum += e;
                    m[0] += e.x * e.x; m[1] += e.x * e.y; m[2] += e.x * e.z;
                    m[3] += e.y * e.y; m[4] += e.y * e.z; m[5] += e.z * e.z;
                    ++count;
                }
                if (count < cfg.minNeighbours) continue;
                const glm::dvec3 mean = sum / double(count);
                const double cov[6] = {m[0] / count - mean.x * mean.x, m[1] / count - mean.x * mean.y,
                                       m[2] / count - mean.x * mean.z, m[3] / count - mean.y * mean.y,
                                       m[4] / count - mean.y * mean.z, m[5] / count - mean.z * mean.z};
                glm::dvec3 n;
                if (!pca::smallestEigenvector(cov, n, cfg.minSpread)) continue;
                const uint16_t st = pts.station[size_t(v)];
                if (st != NO_STATION && st < scannersLocal.size()) {
                    if (glm::dot(n, glm::dvec3(scannersLocal[st]) - c) < 0) n = -n;
                } else {
                    const double up = freeDistance(grid, pts.centroids[size_t(v)], n, cfg.freeSpaceReach);
                    const double down = freeDistance(grid, pts.centroids[size_t(v)], -n, cfg.freeSpaceReach);
                    if (down > up || (down == up && n.z < 0)) n = -n;
                }
                normals[size_t(v)] = glm::vec3(n);
            }
        }
        const size_t d = done.fetch_add(r.size()) + r.size();
        ctx.progress("normals", double(d) / double(nBricks));
    });
    if (ctx.isCancelled()) return Error::cancelled();
    return normals;
}

} // namespace host
