// Stage "downsample": one centroid per occupied voxel, the mean of its points summed relative to the voxel's corner in
// float, in the grid's point order: the GPU kernel's arithmetic step for step, so both paths give the same centroid
// to the last bit (the normals' neighbour choices hinge on near-ties that a last-bit difference can tip).
// Relative to the corner, |p − corner| < h√3, so float keeps sub-micrometre precision.
#include "model/model_build.h"

#include "core/context.h"

#include <tbb/parallel_for.h>

#include <algorithm>

namespace host {

Result<Downsampled> downsampleVoxels(Context& ctx, const DownsampleConfig&, const SparseGrid& grid,
                                     const PointCloud& cloud) {
    ScopedTimer timer(ctx, "downsample");
    const size_t nv = grid.voxelCount();
    Downsampled out;
    out.centroids.assign(nv, glm::vec3(0.f));
    out.station.assign(nv, NO_STATION);
    out.pointCount.resize(nv);
    const bool haveStations = cloud.station.size() == cloud.size();
    const float h = float(grid.voxelSize);
    // The points are read in voxel order, scattered over the scan's order: each read a cache miss without the
    // prefetch of the point PREFETCH places ahead in the block (the block's own range; none past its end).
    constexpr uint32_t PREFETCH = 24;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 4096), [&](const tbb::blocked_range<size_t>& r) {
        const uint32_t blockEnd = grid.voxelStart[r.end()];
        for (size_t v = r.begin(); v < r.end(); ++v) {
            const glm::vec3 corner = glm::vec3(grid.voxels[v]) * h;
            glm::vec3 sum(0.f);
            uint16_t st = NO_STATION;
            const uint32_t b = grid.voxelStart[v], e = grid.voxelStart[v + 1];
            for (uint32_t k = b; k < e; ++k) {
                if (k + PREFETCH < blockEnd) {
                    const uint32_t ahead = grid.pointOrder[k + PREFETCH];
                    __builtin_prefetch(&cloud.positions[ahead]);
                    if (haveStations) __builtin_prefetch(&cloud.station[ahead]);
                }
                const uint32_t i = grid.pointOrder[k];
                sum += cloud.positions[i] - corner;
                if (haveStations) st = std::min(st, cloud.station[i]);
            }
            out.centroids[v] = corner + sum * (1.f / float(e - b));
            out.station[v] = st;
            out.pointCount[v] = e - b;
        }
    });
    if (ctx.isCancelled()) return Error::cancelled();
    ctx.progress("downsample", 1.0);
    return out;
}

} // namespace host
