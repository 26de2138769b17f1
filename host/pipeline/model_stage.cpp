// Model stage: scans → cloud → environment model + navigation graph, and the model folder on disk.
#include "pipeline/pipeline.h"

#include "pipeline/out_of_core_stage.h"

#include "model/model_io.h"
#include "navgraph/graph_io.h"

#include <fstream>
#include <system_error>

namespace host {

namespace fs = std::filesystem;

Result<const NavGraph*> BuiltModel::requireGraph() const {
    if (graph) return graph.get();
    if (graphError) return *graphError;
    return Error::badInput("the model has no navigation graph (build it with 'walkscan graph MODEL')");
}

Result<std::shared_ptr<const WalkPointGrid>> BuiltModel::walkPointGrid() const {
    if (!model) return Error::badInput("no model");
    auto build = [&]() -> Result<std::shared_ptr<const WalkPointGrid>> {
        auto grid = WalkPointGrid::build(*model);
        if (!grid) return grid.error();
        return std::shared_ptr<const WalkPointGrid>(std::make_shared<WalkPointGrid>(std::move(*grid)));
    };
    if (!walkGridCache) return build();
    std::lock_guard lock(walkGridCache->mutex);
    if (walkGridCache->grid) {
        if (walkGridCache->builtFor.lock() == model) return walkGridCache->grid;
        return build(); // a copy whose model was replaced: its own grid, the shared one kept for the others
    }
    auto grid = build();
    if (!grid) return grid.error();
    walkGridCache->grid = *grid;
    walkGridCache->builtFor = model;
    return grid;
}

Result<PointCloud> readScanStage(Context& ctx, const std::vector<ScanInput>& scans, ReadReport* report) {
    ReadReport local;
    ReadReport& r = report ? *report : local;
    auto cloud = readScans(ctx, {}, scans, &r);
    if (!cloud) return cloud.error();
    if (r.droppedTotal() > 0) {
        std::string reasons;
        for (const auto& [reason, count] : r.dropped)
            reasons += (reasons.empty() ? "" : ", ") + std::to_string(count) + " " + reason;
        // "nan"/"inf": non-finite coordinates; "invalid": E57 points flagged invalid, PTX points without a return.
        ctx.warn("dropped " + std::to_string(r.droppedTotal()) + " points without valid coordinates (" + reasons + ")");
    }
    if (cloud->empty()) return Error::badInput("the scans hold no valid points");
    return std::move(*cloud);
}

namespace {

/// The model's navigation graph; a failed one keeps the model (the user can look at it and try other settings).
/// `onModel` (when given) sees the model before the graph is built on it.
Result<BuiltModel> withGraph(Context& ctx, const PipelineConfig& cfg, ModelBuild&& built, const ModelReadyFn& onModel) {
    if (ctx.isCancelled()) return Error::cancelled();
    BuiltModel out;
    out.droppedFragments = built.droppedFragments;
    auto model = std::make_shared<EnvironmentModel>(std::move(built.model));
    out.model = model;
    if (onModel) onModel(out.model);
    auto graph = runGraphStage(ctx, cfg.graph, *model);
    if (graph) {
        out.graph = std::move(*graph);
    } else if (graph.error().code == ErrorCode::Cancelled) {
        return graph.error();
    } else {
        ctx.warn("no navigation graph: " + graph.error().message);
        out.graphError = graph.error();
    }
    return out;
}

} // namespace

Result<BuiltModel> runModelStage(Context& ctx, const PipelineConfig& cfg, const PointCloud& cloud,
                                 ModelAccelerator* accelerator, const ModelReadyFn& onModel) {
    // 1. The graph's thresholds first: a bad step height should not cost a model build.
    WS_TRY(checkGraphConfig(cfg.graph));
    // 2. The environment model, 3. its navigation graph.
    auto built = buildEnvironmentModel(ctx, cfg.model, cloud, accelerator);
    if (!built) return built.error();
    return withGraph(ctx, cfg, std::move(*built), onModel);
}

Result<BuiltModel> runModelStageOutOfCore(Context& ctx, const PipelineConfig& cfg, const std::vector<ScanInput>& scans,
                                          const OutOfCoreConfig& ooc, ReadReport* report, OutOfCoreStats* stats,
                                          ModelAccelerator* accelerator, const ModelReadyFn& onModel) {
    WS_TRY(checkGraphConfig(cfg.graph));
    auto built = buildEnvironmentModelOutOfCore(ctx, cfg.model, ooc, scans, report, stats, accelerator);
    if (!built) return built.error();
    return withGraph(ctx, cfg, std::move(*built), onModel);
}

nlohmann::json outOfCoreJson(const OutOfCoreConfig& ooc, const OutOfCoreStats& stats) {
    return {{"max_memory_gb", ooc.maxMemory / 1e9},
            {"tiles", stats.tiles},
            {"tile_bricks", stats.tileBricks},
            {"largest_tile_points", stats.maxTilePoints},
            {"spill_bytes", stats.spillBytes}};
}

Status writeModelFolder(const BuiltModel& built, const fs::path& dir, const nlohmann::json& extra) {
    if (!built.model) return Error::runtime("writeModelFolder: no model");
    // One folder, written whole: a reused folder never keeps an older model's graph beside the new model.
    return saveModelWithGraph(*built.model, built.graph.get(), dir, extra);
}

namespace {

/// writeModelFolder in two steps (ModelFolderWrite, host/model/model_io.h): beginModelFolder starts writing the
/// model's points.ply and grid.vdb in the background; finishModelFolder adds model.json and the graph's files and
/// renames the folder into place. The same folder and errors as writeModelFolder's.
Result<std::unique_ptr<ModelFolderWrite>> beginModelFolder(std::shared_ptr<const EnvironmentModel> model,
                                                           const fs::path& dir) {
    return ModelFolderWrite::begin(std::move(model), dir);
}

Status finishModelFolder(ModelFolderWrite& writing, const BuiltModel& built, const nlohmann::json& extra) {
    if (!built.model) return Error::runtime("finishModelFolder: no model");
    // The graph's files stamped with the model's content id, as saveModelWithGraph writes them.
    const NavGraph* graph = built.graph.get();
    return writing.finish(extra, [graph](const fs::path& folder, const std::string& id) -> Status {
        if (!graph) return Ok{};
        return saveNavGraph(*graph, folder, id);
    });
}

} // namespace

Result<BuiltModel> buildModelFolder(Context& ctx, const PipelineConfig& cfg, const ModelFolderJob& job) {
    if (!job.cloud && !(job.scans && job.outOfCore)) return Error::badInput("buildModelFolder: no cloud and no scans");
    // Declared before the model stage's result: an error or a cancellation there abandons the write (its
    // destructor joins the background writers and removes the temporary folder).
    std::unique_ptr<ModelFolderWrite> writing;
    auto startWriting = [&](const std::shared_ptr<const EnvironmentModel>& model) {
        if (auto w = beginModelFolder(model, job.dir)) writing = std::move(*w);
    };
    OutOfCoreStats stats;
    auto built =
        job.cloud ? runModelStage(ctx, cfg, *job.cloud, job.accelerator, startWriting)
                  : runModelStageOutOfCore(ctx, cfg, *job.scans, *job.outOfCore, job.report, &stats, job.accelerator);
    if (!built) return built.error();
    nlohmann::json extra = job.extra ? job.extra() : nlohmann::json();
    if (!job.cloud) extra["out_of_core"] = outOfCoreJson(*job.outOfCore, stats);
    ScopedTimer t(ctx, job.writeStage);
    WS_TRY(writing ? finishModelFolder(*writing, *built, extra) : writeModelFolder(*built, job.dir, extra));
    return built;
}

Result<BuiltModel> loadModelFolder(const fs::path& dir, bool withGraph, bool withVoxels) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return Error::badInput(dir.string() + ": not a model folder");
    if (!fs::exists(dir / "model.json", ec))
        return Error::badInput(dir.string() + ": not a model folder (no model.json)");
    auto model = loadModel(dir, withVoxels);
    if (!model) return model.error();
    BuiltModel out;
    out.model = std::make_shared<EnvironmentModel>(std::move(*model));
    if (!withGraph) {
        out.graphError = Error::badInput(dir.string() + ": the navigation graph was not loaded");
    } else if (fs::exists(dir / GRAPH_BIN_FILE, ec)) {
        auto graph = loadNavGraph(dir);
        if (!graph)
            return graph.error().withContext("the model has no usable navigation graph (rebuild it with "
                                             "'walkscan graph " +
                                             dir.string() + " --rebuild')");
        out.graph = std::make_shared<NavGraph>(std::move(*graph));
    } else {
        out.graphError =
            Error::badInput(dir.string() + ": the model has no navigation graph (no " + std::string(GRAPH_BIN_FILE) +
                            "); build it with 'walkscan graph " + dir.string() + "'");
    }
    return out;
}

Status writeText(const fs::path& path, const std::string& text) {
    std::ofstream f(path);
    if (!f) return Error::runtime("cannot write " + path.string());
    f << text;
    if (!f) return Error::runtime("write failed: " + path.string());
    return Ok{};
}

} // namespace host
