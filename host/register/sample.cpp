// Stage "sample" of the registration: a scan's voxel model for the registration. The environment model's own grid,
// down-sampling and PCA normals (host/model) at the registration's voxel, so the ICP matches the same centroids and
// planes the model is later built from; only the voxels with a normal are kept (a plane to match against).
#include "register/register.h"

#include "core/context.h"
#include "model/model_build.h"

#include <cmath>

namespace host {

Result<ScanSample> sampleScan(Context& ctx, const SampleConfig& cfg, const PointCloud& cloud) {
    const std::string name = cloud.source.empty() ? std::string("a scan") : cloud.source;
    if (!(cfg.voxelSize >= 0.01 && cfg.voxelSize <= 1))
        return Error::badInput("register: sample voxel " + std::to_string(cfg.voxelSize) + " m is outside [0.01, 1]");
    if (cloud.empty()) return Error::badInput(name + ": the scan holds no points");
    // The model's stages time and log into a context of their own: their timings are this stage's.
    Context inner;
    GridConfig grid;
    grid.voxelSize = cfg.voxelSize;
    auto g = buildSparseGrid(inner, grid, cloud);
    if (!g) return g.error().withContext(name);
    auto pts = downsampleVoxels(inner, {}, *g, cloud);
    if (!pts) return pts.error();
    NormalsConfig nc;
    nc.radius = cfg.normalRadius > 0 ? cfg.normalRadius : 3 * cfg.voxelSize;
    // Oriented toward the scanner (or by free space, which for one scan is the scanner's side too): the ICP pairs
    // only samples that face the same way, so a wall's two faces, 10–20 cm apart, are never taken for one surface.
    auto normals = estimateNormals(inner, nc, *g, *pts, cloud.scannerOrigins);
    if (!normals) return normals.error();
    if (ctx.isCancelled()) return Error::cancelled();

    ScanSample s;
    s.source = cloud.source;
    s.origin = cloud.origin;
    glm::dvec3 sum(0.0);
    for (size_t v = 0; v < pts->centroids.size(); ++v) {
        const glm::vec3 n = (*normals)[v];
        if (!(glm::dot(n, n) > 0.5f)) continue;
        s.points.push_back(glm::dvec3(pts->centroids[v]));
        s.normals.push_back(n);
        sum += s.points.back();
    }
    if (s.points.size() < cfg.minSamples)
        return Error::badInput(name + ": " + std::to_string(s.points.size()) + " voxels of " +
                               std::to_string(cfg.voxelSize) + " m with a surface normal, fewer than the " +
                               std::to_string(cfg.minSamples) + " a registration needs");
    s.centroid = sum / double(s.points.size());
    for (const auto& o : cloud.scannerOrigins) s.stations.push_back(o - cloud.origin);
    return s;
}

} // namespace host
