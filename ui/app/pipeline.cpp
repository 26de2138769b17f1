#include "ui/app/pipeline.h"

#include "io/scan_reader.h"
#include "model/model_build.h"
#include "model/model_io.h"
#include "navgraph/graph_io.h"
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
        if (!std::filesystem::exists(paths[0] / "model.json", ec))
            return host::Error::badInput(first + ": not a model folder (no model.json)");
        auto model = host::loadModel(paths[0]);
        if (!model) return model.error();
        out.model = std::make_shared<host::EnvironmentModel>(std::move(*model));
        out.description = "model " + first + " (" + std::to_string(out.model->size()) + " points)";
        if (std::filesystem::exists(paths[0] / "graph.bin", ec)) {
            auto graph = host::loadNavGraph(paths[0]);
            if (!graph) return graph.error();
            out.graph = std::make_shared<host::NavGraph>(std::move(*graph));
            out.description += ", graph of " + std::to_string(out.graph->nodes.size()) + " nodes";
        }
        return out;
    }

    // 3. Scans, merged.
    std::vector<host::ScanInput> scans;
    for (const auto& p : paths) scans.push_back({p, std::nullopt, std::nullopt});
    host::ReadReport report;
    auto cloud = host::readScans(ctx, {}, scans, &report);
    if (!cloud) return cloud.error();
    if (cloud->empty()) return host::Error::badInput(first + ": the scans hold no valid points");
    out.description = std::to_string(cloud->size()) + " points from " + std::to_string(paths.size()) + " scan(s)";
    if (report.droppedTotal() > 0) out.description += ", " + std::to_string(report.droppedTotal()) + " dropped";
    out.scan = std::make_shared<host::PointCloud>(std::move(*cloud));
    return out;
}

host::Result<BuiltModel> buildModel(host::Context& ctx, const PreprocessParams& params, const host::PointCloud& cloud) {
    // 1. The environment model (the model stage validates the values and names the one at fault).
    host::ModelConfig cfg;
    cfg.grid.voxelSize = params.voxelSize;
    cfg.grid.density = params.density;
    cfg.normals.radius = params.normalRadius;
    cfg.classify.maxSlopeDeg = params.maxSlopeDeg;
    auto built = host::buildEnvironmentModel(ctx, cfg, cloud);
    if (!built) return built.error();
    if (ctx.isCancelled()) return host::Error::cancelled();
    auto model = std::make_shared<host::EnvironmentModel>(std::move(built->model));

    // 2. The navigation graph on it.
    host::NavGraphConfig gcfg;
    gcfg.stepHeight = params.stepHeight;
    gcfg.stairRiserMin = std::min(gcfg.stairRiserMin, params.stepHeight);
    gcfg.barrierMinHeight = std::min(gcfg.barrierMinHeight, params.stepHeight * 0.5);
    auto graph = [&] {
        host::ScopedTimer t(ctx, "graph");
        return host::buildNavGraph(ctx, gcfg, *model);
    }();
    if (!graph) return graph.error();
    return BuiltModel{model, std::make_shared<host::NavGraph>(std::move(*graph))};
}

host::Result<std::shared_ptr<const host::RouteResult>> planWalkRoute(host::Context& ctx,
                                                                     const host::EnvironmentModel& model,
                                                                     const host::NavGraph& graph,
                                                                     const WalkRequest& request) {
    auto profile = host::loadProfile(request.profile);
    if (!profile) return profile.error();
    auto preference = host::parsePreference(request.preference);
    if (!preference) return preference.error();
    host::RouteConfig cfg;
    cfg.trajectory.bodyHalfWidth = profile->bodyHalfWidth;
    host::RouteQuery q{request.start, request.goal, *profile, *preference};
    auto r = host::planRoute(ctx, cfg, model, graph, q);
    if (!r) return r.error();
    return std::shared_ptr<const host::RouteResult>(std::make_shared<host::RouteResult>(std::move(*r)));
}

host::Result<std::vector<SubjectRow>> listSubjects(host::Context& ctx, const std::filesystem::path& folder) {
    std::vector<host::SubjectEntry> entries = {host::builtinSubject()};
    if (!folder.empty()) {
        auto db = host::openGaitDatabase(folder);
        if (!db) return db.error();
        entries.insert(entries.end(), db->subjects.begin(), db->subjects.end());
    }
    std::vector<SubjectRow> rows;
    for (size_t i = 0; i < entries.size(); ++i) {
        if (ctx.isCancelled()) return host::Error::cancelled();
        ctx.progress("subjects", static_cast<double>(i) / static_cast<double>(entries.size()));
        SubjectRow row;
        row.entry = entries[i];
        auto g = host::analyseSubject(ctx, entries[i]);
        if (g) {
            row.speed = g->gait.speed;
            row.stride = g->gait.strideLength;
            row.cadence = g->gait.cadence;
            if (!row.entry.height && g->gait.motion.body.height > 0) row.entry.height = g->gait.motion.body.height;
        } else {
            row.error = g.error().message;
        }
        rows.push_back(std::move(row));
    }
    ctx.progress("subjects", 1.0);
    return rows;
}

} // namespace ui
