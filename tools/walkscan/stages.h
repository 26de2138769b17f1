#pragma once
// The main job's stages as the CLI runs them: model (with the GPU kernels when there is a device), graph, route,
// walk and report, each writing its files as soon as it finishes so that a later failure keeps what came before.
// `walkscan run` and `walkscan demo` chain them.

#include "core/context.h"
#include "core/result.h"
#include "gait/database.h"
#include "model/model_build.h"
#include "navgraph/navgraph.h"
#include "route/route.h"
#include "walk/walk.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>
#include <optional>

namespace gpu {
class Context;
class VoxelModelKernels;
} // namespace gpu

namespace cli {

/// The GPU kernels of the model stages: Gpu demands them on any Vulkan device; Auto takes them on a hardware GPU
/// and falls back to the CPU reference (with a note) on a CPU-only device or when there is none; Cpu never.
struct ModelDevice {
    std::shared_ptr<gpu::Context> vk;  ///< held only so the kernels outlive nothing they use
    std::unique_ptr<gpu::VoxelModelKernels> kernels;
    std::string name = "cpu";          ///< what built the model
    ModelDevice();
    ~ModelDevice();
    ModelDevice(ModelDevice&&) noexcept;
    ModelDevice& operator=(ModelDevice&&) noexcept;
};
host::Result<ModelDevice> openModelDevice(host::Context& ctx, host::Device device);

struct ModelStage {
    host::EnvironmentModel model;
    host::NavGraph graph;
};

/// Model and graph from a cloud, saved into `dir` (points.ply, grid.vdb, model.json, graph.bin, graph.json).
host::Result<ModelStage> runModelStage(host::Context& ctx, const host::ModelConfig& cfg,
                                       const host::NavGraphConfig& graphCfg, const host::PointCloud& cloud,
                                       ModelDevice& device, const std::filesystem::path& dir,
                                       const nlohmann::json& extra);

/// A model folder written before (its graph too).
host::Result<ModelStage> loadModelStage(const std::filesystem::path& dir);

/// The subject: 'builtin', a clip file (.bvh, .c3d), or an id in the gait database `subjectsDir`.
host::Result<host::SubjectGait> loadSubject(host::Context& ctx, const std::string& subject,
                                            const std::optional<std::filesystem::path>& subjectsDir);

struct WalkStage {
    host::RouteResult route;
    host::WalkResult walk;
    nlohmann::json metrics;
    std::vector<std::string> files;  ///< written, relative to the output folder
};

/// Route and walk, writing paths.json, trajectory.csv, motion.bvh, joint_angles.csv, footprints.csv, metrics.json.
/// An unreachable goal is a BadInput error carrying the reason (paths.json is still written).
host::Result<WalkStage> runWalkStage(host::Context& ctx, const ModelStage& model, const host::SubjectGait& subject,
                                     const host::RouteQuery& query, const host::RouteConfig& routeCfg,
                                     const host::WalkConfig& walkCfg, const std::filesystem::path& dir);

class ParsedArgs;
/// The query of --start, --goal (required, world metres), --profile (default adult) and --prefer (default shortest).
host::Result<host::RouteQuery> routeQueryFromArgs(const ParsedArgs& args);

/// footprints.csv and trajectory.csv contents, world coordinates (origin added).
std::string footprintsCsv(const host::WalkResult& walk, const glm::dvec3& origin);
std::string trajectoryCsv(const host::Trajectory& trajectory, const glm::dvec3& origin);
host::Status writeText(const std::filesystem::path& path, const std::string& text);

/// metrics.json of a walk (field names carry their units).
nlohmann::json walkStageMetrics(const host::WalkResult& walk, const host::RouteResult& route);

} // namespace cli

namespace cli {

/// Everything `walkscan run` and `walkscan demo` need: a cloud to model (or a model folder), the subject, the query.
struct MainJob {
    std::string command = "run";                 ///< for messages
    std::filesystem::path out;                   ///< output folder
    const host::PointCloud* cloud = nullptr;     ///< scans to model, or
    std::optional<std::filesystem::path> modelDir;  ///< a model folder to reuse
    host::ModelConfig model;
    host::NavGraphConfig graph;
    std::string subject = "builtin";
    std::optional<std::filesystem::path> subjectsDir;
    host::RouteQuery query;
    host::RouteConfig route;
    host::WalkConfig walk;
    std::string sceneName;                       ///< for the report
    std::vector<std::string> notes;              ///< for the report (sources cited)
    nlohmann::json extra;                        ///< merged into model.json
};

/// Runs the stages in order with progress and the timing table, writes DIR/report.html; returns the exit code.
/// A failing stage stops the run with its error and keeps what the stages before it wrote.
int runMainJob(host::Context& ctx, const MainJob& job);

} // namespace cli
