#pragma once
// A built-in preset scanned, modelled and given its graph as `walkscan scene NAME [--points N]` then
// `walkscan model --device cpu` do it (the voxel from --density 1000 or, where the scan is sparser, from its own
// point spacing): shared by the scene tests that route and walk on a preset.
#include "model/model_build.h"
#include "navgraph/navgraph.h"
#include "scenes/scenes.h"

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

} // namespace testsupport
