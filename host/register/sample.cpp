// Stage "sample" of the registration: a scan's voxel model for the registration. The environment model's own grid,
// down-sampling and PCA normals (host/model) at the registration's voxel, so the ICP matches the same centroids and
// planes the model is later built from; only the voxels with a normal are kept (a plane to match against).
#include "register/register.h"

#include "core/context.h"
#include "model/model_build.h"

#include <algorithm>
#include <cmath>

namespace host {

namespace {

/// Voxels: the widest sphere the normals fit a voxel without a plane of its own on (NormalsConfig::wideRadiusFactor's
/// limit).
constexpr double WIDE_NORMAL_VOXELS = 8;

/// The 90th percentile of the distance from a sample to its nearest other sample (an even subset of at most 4000
/// asked), searched up to 20 voxels; at least the voxel. Not the median: most samples lie on the near walls, where the
/// scan is dense, and the overlap with other scans lies on the far ones, seen through doors, where it is sparse.
double sampleSpacing(const std::vector<glm::dvec3>& pts, double voxel) {
    const IcpTarget tree(pts, std::vector<glm::vec3>(pts.size()));
    const size_t stride = std::max<size_t>(1, pts.size() / 4000);
    std::vector<double> d;
    std::vector<uint32_t> near;
    for (size_t i = 0; i < pts.size(); i += stride) {
        double best = 20 * voxel;
        for (double r = 1.5 * voxel; r <= 20 * voxel && best >= 20 * voxel; r *= 2) {
            near.clear();
            tree.within(pts[i], r, near);
            for (uint32_t j : near) {
                const double e = glm::length(tree.points()[j] - pts[i]);
                if (e > 1e-9) best = std::min(best, e);
            }
            if (best > r) best = 20 * voxel; // the nearest may lie beyond r: widen
        }
        d.push_back(best);
    }
    if (d.empty()) return voxel;
    const size_t k = d.size() * 9 / 10;
    std::nth_element(d.begin(), d.begin() + long(k), d.end());
    return std::max(voxel, d[k]);
}

} // namespace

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
    // Where scans overlap is mostly on the far walls, seen through doors, where the rings lie furthest apart: a voxel
    // with no plane on the 3-voxel sphere is fitted again on the widest one the normals take (WIDE_NORMAL_VOXELS),
    // not twice the radius. At 300,000 points on the office (54–155 mm spacing) the walls that tie the rooms to the
    // corridor kept too few samples to hold them, and whole rooms settled 70–120 mm off in the plan.
    nc.wideRadiusFactor = std::max(nc.wideRadiusFactor, WIDE_NORMAL_VOXELS * cfg.voxelSize / nc.radius);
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
        if (!(glm::dot(n, n) > 0.5f)) {
            s.bare.push_back(glm::dvec3(pts->centroids[v]));
            continue;
        }
        s.points.push_back(glm::dvec3(pts->centroids[v]));
        s.normals.push_back(n);
        sum += s.points.back();
    }
    if (s.points.size() < cfg.minSamples)
        return Error::badInput(name + ": " + std::to_string(s.points.size()) + " voxels of " +
                               std::to_string(cfg.voxelSize) + " m with a surface normal, fewer than the " +
                               std::to_string(cfg.minSamples) + " a registration needs");
    s.centroid = sum / double(s.points.size());
    s.spacing = sampleSpacing(s.points, cfg.voxelSize);
    for (const auto& o : cloud.scannerOrigins) s.stations.push_back(o - cloud.origin);
    return s;
}

} // namespace host
