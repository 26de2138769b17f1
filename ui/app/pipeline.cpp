#include "ui/app/pipeline.h"

#include "scenes/scenes.h"

#include <cmath>
#include <cstdlib>
#include <system_error>

namespace ui {
namespace {
const std::string SCENE_PREFIX = "scene:";
} // namespace

host::Result<OpenedScene> openScene(host::Context& ctx, const std::vector<std::filesystem::path>& paths) {
    if (paths.empty()) return host::Error::badInput("open: no path given");
    const std::string first = paths[0].string();
    OpenedScene out;

    // 1. A built-in scene, scanned now.
    if (first.rfind(SCENE_PREFIX, 0) == 0) {
        if (paths.size() != 1) return host::Error::badInput("open: a scene is opened on its own");
        // "scene:NAME" or "scene:NAME@POINTS" (about that many points in all; default: the scene's own steps).
        std::string name = first.substr(SCENE_PREFIX.size());
        scenes::ScanConfig scfg;
        if (const size_t at = name.rfind('@'); at != std::string::npos) {
            const std::string count = name.substr(at + 1);
            char* end = nullptr;
            const unsigned long long n = std::strtoull(count.c_str(), &end, 10);
            if (count.empty() || *end != 0 || n < 1000 || n > 200'000'000ULL)
                return host::Error::badInput("open " + first +
                                             ": the point count after '@' must be a whole number "
                                             "in [1000, 200000000]");
            scfg.targetPoints = static_cast<size_t>(n);
            name.resize(at);
        }
        auto scene = scenes::loadScene(ctx, name);
        if (!scene) return scene.error();
        auto scan = scenes::scanScene(ctx, scfg, *scene);
        if (!scan) return scan.error();
        out.description = "scene " + name + " (" + std::to_string(scan->cloud.size()) + " simulated points)";
        out.scan = std::make_shared<host::PointCloud>(std::move(scan->cloud));
        return out;
    }
    std::error_code ec;
    for (const auto& p : paths)
        if (!std::filesystem::exists(p, ec)) return host::Error::badInput(p.string() + ": no such file or folder");

    // 2. A model folder, with its graph when one was saved beside it.
    if (std::filesystem::is_directory(paths[0], ec)) {
        if (paths.size() != 1) return host::Error::badInput("open: a model folder is opened on its own");
        auto loaded = host::loadModelFolder(paths[0]);
        if (!loaded) return loaded.error();
        out.model = loaded->model;
        out.graph = loaded->graph;
        out.description = "model " + first + " (" + std::to_string(out.model->size()) + " points)";
        if (out.graph) out.description += ", graph of " + std::to_string(out.graph->nodes.size()) + " nodes";
        return out;
    }

    // 3. Scans, merged.
    std::vector<host::ScanInput> scans;
    for (const auto& p : paths) scans.push_back({p, std::nullopt, std::nullopt});
    host::ReadReport report;
    auto cloud = host::readScanStage(ctx, scans, &report);
    if (!cloud) return cloud.error();
    out.description = std::to_string(cloud->size()) + " points from " + std::to_string(paths.size()) + " scan(s)";
    if (report.droppedTotal() > 0) out.description += ", " + std::to_string(report.droppedTotal()) + " dropped";
    out.scan = std::make_shared<host::PointCloud>(std::move(*cloud));
    return out;
}

host::PipelineConfig pipelineConfig(const PreprocessParams& params) {
    host::PipelineConfig cfg;
    cfg.model.grid.voxelSize = params.voxelSize;
    cfg.model.grid.density = params.density;
    cfg.model.normals.radius = params.normalRadius;
    cfg.model.classify.maxSlopeDeg = params.maxSlopeDeg;
    cfg.graph.stepHeight = params.stepHeight;
    cfg.model.device = params.device;
    return cfg;
}

host::Result<BuiltModel> buildModel(host::Context& ctx, const PreprocessParams& params, const host::PointCloud& cloud,
                                    host::ModelAccelerator* accelerator) {
    return host::runModelStage(ctx, pipelineConfig(params), cloud, accelerator);
}

host::Result<std::shared_ptr<const host::RouteResult>> planWalkRoute(host::Context& ctx, const BuiltModel& model,
                                                                     const WalkRequest& request) {
    auto query = host::makeRouteQuery(request.start, request.goal, request.profile, request.preference);
    if (!query) return query.error();
    return host::runRouteStage(ctx, host::PipelineConfig{}.route, model, *query);
}

host::Result<std::shared_ptr<const WalkOutput>> computeWalk(host::Context& ctx, const BuiltModel& model,
                                                            const WalkRequest& request,
                                                            const std::filesystem::path& subjectFolder) {
    // 1. The subject, 2. route and walk, as `walkscan walk` runs them (files: exportWalk).
    std::optional<std::filesystem::path> folder;
    if (!subjectFolder.empty()) folder = subjectFolder;
    auto subject = host::loadSubject(ctx, request.subject, folder);
    if (!subject) return subject.error();
    auto query = host::makeRouteQuery(request.start, request.goal, request.profile, request.preference);
    if (!query) return query.error();
    auto walked = host::runWalkStage(ctx, host::PipelineConfig{}, model, {*query, *subject, request.stride, {}});
    if (!walked) return walked.error();
    return std::shared_ptr<const WalkOutput>(std::make_shared<WalkOutput>(std::move(*walked)));
}

} // namespace ui
