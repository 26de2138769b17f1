#pragma once
// A built-in preset scanned, modelled and given its graph as `walkscan scene NAME [--points N]` then
// `walkscan model --device cpu` do it (the voxel from --density 1000 or, where the scan is sparser, from its own
// point spacing): shared by the scene tests that route and walk on a preset.
#include "model/model_build.h"
#include "navgraph/navgraph.h"
#include "pipeline/pipeline.h"
#include "scenes/scenes.h"

#include <filesystem>
#include <string>

namespace testsupport {

struct SceneModel {
    scenes::BuiltScene scene;
    size_t points = 0; ///< of the scan
    host::EnvironmentModel model;
    host::NavGraph graph;
};

/// targetPoints 0: the preset's own density; voxel (m) 0: the model's own choice.
inline host::Result<SceneModel> sceneModel(host::Context& ctx, const std::string& preset, size_t targetPoints = 0,
                                           double voxel = 0) {
    auto scene = scenes::loadPreset(ctx, preset);
    if (!scene) return scene.error();
    scenes::ScanConfig scfg;
    scfg.targetPoints = targetPoints;
    auto scan = scenes::scanScene(ctx, scfg, *scene);
    if (!scan) return scan.error();
    host::ModelConfig mc;
    mc.device = host::Device::Cpu;
    mc.grid.voxelSize = voxel;
    auto built = host::buildEnvironmentModel(ctx, mc, scan->cloud);
    if (!built) return built.error();
    auto graph = host::buildNavGraph(ctx, host::NavGraphConfig{}, built->model);
    if (!graph) return graph.error();
    SceneModel out{std::move(*scene), scan->cloud.size(), std::move(built->model), std::move(*graph)};
    return out;
}

/// A preset as the command line gives it to `walkscan walk`: `walkscan scene NAME [--points N] -o DIR/scan.ply`, then
/// `walkscan model DIR/scan.ply --device cpu` (the same files, readScanStage and runModelStage). The scan goes through
/// its PLY file because the reader moves the points to a local origin (the middle of their box, rounded to the metre):
/// float positions about that origin round otherwise than the scanner's world ones, a few voxels' centroids move, and
/// on office-small at 2 M points a walk on the in-process model took 3.05 mm penetration where the CLI's took 9.54 mm.
/// (The model folder's round trip, writeModelFolder then loadModelFolder, gives the same points and the same walks.)
struct CliSceneModel {
    scenes::BuiltScene scene;
    size_t points = 0;
    host::BuiltModel built;
};

inline host::Result<CliSceneModel> cliSceneModel(host::Context& ctx, const std::string& preset,
                                                 const std::filesystem::path& dir, size_t targetPoints = 0) {
    auto scene = scenes::loadPreset(ctx, preset);
    if (!scene) return scene.error();
    scenes::ScanConfig scfg;
    scfg.targetPoints = targetPoints;
    auto scan = scenes::scanScene(ctx, scfg, *scene);
    if (!scan) return scan.error();
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return host::Error::runtime(dir.string() + ": cannot create folder: " + ec.message());
    const auto ply = dir / "scan.ply";
    WS_TRY(scenes::writeScan(ply, *scan, *scene));
    auto cloud = host::readScanStage(ctx, {{ply, {}, {}}});
    if (!cloud) return cloud.error();
    host::PipelineConfig cfg;
    cfg.model.device = host::Device::Cpu;
    auto built = host::runModelStage(ctx, cfg, *cloud);
    if (!built) return built.error();
    CliSceneModel out{std::move(*scene), cloud->size(), std::move(*built)};
    return out;
}

} // namespace testsupport
