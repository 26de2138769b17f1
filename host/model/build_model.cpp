// The environment-model pipeline as numbered steps, on the device the config chooses.
#include "model/out_of_core.h"

#include "core/context.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace host {

Result<Device> parseDevice(const std::string& text) {
    if (text == "auto") return Device::Auto;
    if (text == "cpu") return Device::Cpu;
    if (text == "gpu") return Device::Gpu;
    return Error::badInput("--device '" + text + "': expected auto, gpu or cpu");
}

const char* deviceName(Device d) {
    switch (d) {
    case Device::Auto:
        return "auto";
    case Device::Cpu:
        return "cpu";
    case Device::Gpu:
        return "gpu";
    }
    return "?";
}

double voxelForSpacing(Context& ctx, const ModelConfig& cfg, double h, const PointSpacing& sp, std::string& voxelFrom) {
    const double spacing = sp.spacing();
    // The nearest size that divides 1 m: its voxel boundaries lie on world multiples of it, so the voxels do not
    // depend on where the cloud's local origin lies (a file read back, a cloud in memory), and a lattice export's
    // points sit at its voxels' centres.
    const double rounded = spacing < 0.5 ? 1.0 / std::max(1.0, std::round(1.0 / spacing)) : std::ceil(spacing);
    char line[300];
    if (rounded > h) {
        std::snprintf(line, sizeof line,
                      "voxel %.3f m from the scan's point spacing %.4f m (nearest neighbours %.4f m, coverage "
                      "%.4f m: sparser than --density %g asks for, %.4f m); give --voxel to override",
                      rounded, spacing, sp.nearest, sp.coverage, cfg.grid.density, h);
        voxelFrom = "spacing";
        ctx.warn(line);
        return rounded;
    }
    std::snprintf(line, sizeof line,
                  "voxel %.4f m from --density %g (the scan's point spacing is %.4f m: nearest neighbours "
                  "%.4f m, coverage %.4f m)",
                  h, cfg.grid.density, spacing, sp.nearest, sp.coverage);
    ctx.info(line);
    return h;
}

Result<ModelBuild> buildEnvironmentModel(Context& ctx, const ModelConfig& cfg, const PointCloud& cloud,
                                         ModelAccelerator* accelerator) {
    // 0. Device.
    if (cfg.device == Device::Gpu && !accelerator)
        return Error::runtime("--device gpu: no GPU (Vulkan compute) device is available; use --device cpu or auto");
    ModelAccelerator* gpu = cfg.device == Device::Cpu ? nullptr : accelerator;
    // Validate every parameter before the first long stage, so a typo fails in milliseconds.
    auto h = voxelSizeFor(cfg.grid);
    if (!h) return h.error();
    // The voxel: given, or the larger of the density's and the scan's own point spacing (said on the log).
    GridConfig gridCfg = cfg.grid;
    std::string voxelFrom = cfg.grid.voxelSize > 0 ? "voxel" : "density";
    double spacing = 0;
    if (cfg.grid.voxelSize <= 0 && cfg.voxelFromSpacing && !cloud.empty()) {
        auto sp = estimatePointSpacing(ctx, cloud);
        if (!sp) return sp.error();
        spacing = sp->spacing();
        *h = voxelForSpacing(ctx, cfg, *h, *sp, voxelFrom);
    }
    gridCfg.voxelSize = *h;
    const double rVox = normalRadiusVoxels(cfg.normals, *h);
    if (!(rVox >= 1 && rVox <= 8))
        return Error::badInput("--normal-radius " + std::to_string(rVox * *h) + " m is " + std::to_string(rVox) +
                               " voxels of " + std::to_string(*h) + " m; it must lie in [1, 8] voxels");
    if (!(cfg.classify.maxSlopeDeg > 0 && cfg.classify.maxSlopeDeg < 90))
        return Error::badInput("--max-slope " + std::to_string(cfg.classify.maxSlopeDeg) +
                               ": it must lie in (0, 90) degrees");

    // 1. Grid.
    auto grid = buildSparseGrid(ctx, gridCfg, cloud);
    if (!grid) return grid.error();
    // 2. Down-sampling.
    auto down =
        gpu ? gpu->downsample(ctx, cfg.downsample, *grid, cloud) : downsampleVoxels(ctx, cfg.downsample, *grid, cloud);
    if (!down) return down.error();
    // 3. Normals.
    auto normals = gpu ? gpu->normals(ctx, cfg.normals, *grid, *down, cloud.scannerOrigins)
                       : estimateNormals(ctx, cfg.normals, *grid, *down, cloud.scannerOrigins);
    if (!normals) return normals.error();
    // 4. Classification.
    auto walk = gpu ? gpu->classify(ctx, cfg.classify, *normals) : classifyWalk(ctx, cfg.classify, *normals);
    if (!walk) return walk.error();
    // 4b. Stair treads the normals' spheres blurred into a slope (at a voxel as coarse as a tread): walk, facing up.
    {
        auto treads = findLevelTreads(ctx, cfg.treads, cfg.classify.maxSlopeDeg, rVox * *h, *grid, down->centroids,
                                      *normals, *walk);
        if (!treads) return treads.error();
        for (const uint32_t v : *treads) {
            (*walk)[v] = 1;
            (*normals)[v] = glm::vec3(0.f, 0.f, 1.f);
        }
    }
    // 4c. A lattice scan's floors split by a cell boundary: their walk points on the boundary (one level surface).
    auto lattice = levelLatticeWalkSurfaces(ctx, cfg.lattice, *grid, down->centroids, *normals, *walk);
    if (!lattice) return lattice.error();
    for (const auto& [v, z] : lattice->heights) down->centroids[v].z = z;
    for (const uint32_t v : lattice->stacked) (*walk)[v] = 0;
    for (const uint32_t v : lattice->edges) {
        (*walk)[v] = 1;
        (*normals)[v] = glm::vec3(0.f, 0.f, 1.f);
    }
    // 5. Walk surfaces.
    std::vector<glm::vec3> stations;
    for (const auto& o : cloud.scannerOrigins) stations.emplace_back(o - cloud.origin);
    auto surfaces = growWalkSurfaces(ctx, cfg.surfaces, *grid, down->centroids, *walk, stations);
    if (!surfaces) return surfaces.error();

    ModelBuild out;
    EnvironmentModel& m = out.model;
    m.origin = cloud.origin;
    m.voxelSize = grid->voxelSize;
    m.gridOrigin = grid->gridOrigin;
    m.points = std::move(down->centroids);
    m.voxels = grid->voxels;
    m.normals = std::move(normals).value();
    m.isWalk = std::move(walk).value();
    m.surfaceId = std::move(surfaces->surfaceId);
    m.surfaces = std::move(surfaces->surfaces);
    m.scannerOrigins = cloud.scannerOrigins;
    m.maxSlopeDeg = cfg.classify.maxSlopeDeg;
    m.normalRadius = rVox * grid->voxelSize;
    m.normalWideRadius = wideRadiusVoxels(cfg.normals, rVox) * grid->voxelSize;
    m.device = gpu ? gpu->deviceName() : "cpu";
    m.voxelFrom = voxelFrom;
    m.pointSpacing = spacing;
    m.latticePitch = lattice->pitch;
    out.droppedFragments = surfaces->droppedFragments;
    out.grid = std::move(grid).value();
    return out;
}

} // namespace host
