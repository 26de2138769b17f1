#pragma once
// The one orchestration of the main job's stages and their output files, used by the `walkscan` commands (model,
// graph, route, walk, run, demo) and by the viewer alike; they keep only argument parsing and presentation.
//
//   scans ──readScanStage──▶ PointCloud ──runModelStage──▶ BuiltModel (model, graph) ──writeModelFolder──▶ MODEL/
//                                          (model stage, then runGraphStage)              loadModelFolder ◀──┘
//   subject id ──loadSubject──▶ SubjectGait
//   BuiltModel + WalkRequest ──runWalkStage──▶ WalkOutput (route, walk, metrics)
//        (runRouteStage, then synthesiseWalk)    ──writeRouteFiles / writeWalkFiles──▶ paths.json, trajectory.csv,
//                                                   motion.bvh, joint_angles.csv, footprints.csv, metrics.json
//   BuiltModel + WalkOutput ──reportInputs + writeReportStage──▶ report.html
//
// Each stage is a free function: context first (log, timers, progress, cancel), then the config, then const inputs;
// it returns a value or an Error (Result), never a half-filled output. Built data (the model, the graph, a subject's
// gait, a route) is immutable and shared, so several walks can run on one model (runWalkStages).
//
// Where the front ends used to differ, the pipeline decides once (docs/design/pipeline.md):
// - a graph config that does not fit the step height is refused with a message naming the values (checkGraphConfig);
//   no front end lowers a threshold behind the user's back;
// - every exported file is in world coordinates (the model's origin added), motion.bvh included;
// - a graph build that fails keeps the model: BuiltModel::graph is null and graphError says why; the model folder is
//   still written without the graph, and a stage that needs the graph fails with that reason;
// - subjects load in one place (loadSubject), the built-in gait and database entries alike.

#include "audit/audit.h"
#include "core/context.h"
#include "core/result.h"
#include "gait/database.h"
#include "io/point_cloud.h"
#include "io/scan_reader.h"
#include "model/environment_model.h"
#include "model/model_build.h"
#include "model/model_io.h"
#include "model/out_of_core.h"
#include "navgraph/navgraph.h"
#include "register/register.h"
#include "report/report_html.h"
#include "route/route.h"
#include "walk/walk.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace host {

// ── the one config ───────────────────────────────────────────────────────────────────────────────────────────────
/// Everything the stages read, with the libraries' own configs and their defaults. The fields the front ends set:
struct PipelineConfig {
    /// The model stage (host/model/model_build.h). model.grid.voxelSize: metres, [0.001, 10], 0 derives it from
    /// model.grid.density (points per m², > 0, default 1000: voxel 1/√N m); model.classify.maxSlopeDeg: degrees,
    /// (0, 90), default 20; model.normals.radius: metres, > 0, 0 = three voxels; model.device: Auto, Cpu or Gpu.
    ModelConfig model;
    /// The graph stage (host/navgraph/navgraph.h). graph.stepHeight: metres, the highest step walked over, in
    /// [graph.stairRiserMin, graph.bodyHeight), default 0.2; graph.stairRiserMin: metres, default 0.1, a step at least
    /// this high is a stair; graph.barrierMinHeight: metres, (0, stairRiserMin], default 0.01. checkGraphConfig
    /// refuses values outside these limits; nothing is lowered to fit.
    NavGraphConfig graph;
    /// The route stage (host/route/route.h): route.maxCandidates in [1, 100], default 6; the trajectory's body half
    /// width comes from the query's ability profile.
    RouteConfig route;
    /// The walk stage's defaults (host/walk/walk.h); a WalkRequest's stride overrides walk.stride.
    WalkConfig walk;
};

// ── model stage ──────────────────────────────────────────────────────────────────────────────────────────────────
/// Reads and merges scan files (.ply .pcd .xyz .pts .txt .las). Non-finite points are dropped with a warning that
/// counts them by reason (`report` receives the counts). BadInput: a reader's error (naming the file), or scans that
/// hold no valid point.
Result<PointCloud> readScanStage(Context& ctx, const std::vector<ScanInput>& scans, ReadReport* report = nullptr);

/// The environment model and its navigation graph: immutable once built, shared by the walks and the viewer.
struct BuiltModel {
    std::shared_ptr<const EnvironmentModel> model; ///< never null in a returned value
    /// Null when the graph stage failed (graphError says why) or a loaded folder has no graph.bin.
    std::shared_ptr<const NavGraph> graph;
    std::optional<Error> graphError; ///< why there is no graph
    size_t droppedFragments = 0;     ///< walk-surface fragments dropped by the model stage (0 when loaded)
    /// The graph, or a BadInput error saying why there is none (for the route and walk stages).
    Result<const NavGraph*> requireGraph() const;
    /// The model's walk-point grid (the footprint search's index), built on first use and then shared by every walk
    /// on this model and its copies; safe to call from several threads. A copy whose model was replaced gets a grid of
    /// its own model (built for the call, not kept). BadInput: the model has no walk points.
    Result<std::shared_ptr<const WalkPointGrid>> walkPointGrid() const;

    /// Built data behind walkPointGrid (shared by the copies of one BuiltModel).
    struct WalkGridCache {
        std::mutex mutex;
        std::weak_ptr<const EnvironmentModel> builtFor; ///< the model `grid` indexes
        std::shared_ptr<const WalkPointGrid> grid;
    };
    std::shared_ptr<WalkGridCache> walkGridCache = std::make_shared<WalkGridCache>();
};

/// Model stage then graph stage. `accelerator` runs the per-voxel steps (the GPU kernels; null: the CPU reference);
/// cfg.model.device = Gpu demands one. The graph config is checked before the model is built (checkGraphConfig), so
/// a bad step height costs no model build. Errors: the model stage's (bad config values, named; an empty cloud),
/// cancellation at any point. A graph build that fails otherwise keeps the model (graph null, graphError set).
/// `onModel`, when given, is called with the model as soon as it is built, before the graph stage (to start writing
/// its files while the graph is built: buildModelFolder); the model does not change after.
using ModelReadyFn = std::function<void(const std::shared_ptr<const EnvironmentModel>&)>;
Result<BuiltModel> runModelStage(Context& ctx, const PipelineConfig& cfg, const PointCloud& cloud,
                                 ModelAccelerator* accelerator = nullptr, const ModelReadyFn& onModel = {});

/// Writes the model folder: points.ply, grid.vdb, model.json (with `extra` merged into it) and, when there is a
/// graph, graph.bin and graph.json. Runtime errors name the file that could not be written.
Status writeModelFolder(const BuiltModel& built, const std::filesystem::path& dir, const nlohmann::json& extra = {});
/// The model stage and the model folder, the one orchestration of `walkscan model` and runMainJob: runModelStage on
/// `cloud`, or runModelStageOutOfCore on `scans` with `outOfCore` (`report` receiving the read counts; model.json
/// then holds the tiles, outOfCoreJson), then the folder `dir` as writeModelFolder writes it. points.ply and grid.vdb
/// are written in the background from the moment the model is built, while the graph is built; model.json (with
/// `extra()` merged into it, made once the graph is built: the timings so far) and the graph's files follow, timed
/// as `writeStage`. A write that cannot begin is left to writeModelFolder, which reports its error. Out of core, the
/// folder is written after the graph: the grid's tree and the PLY's buffer are not held beside the graph's memory.
/// The folder appears whole or not at all: an error or a cancellation in the model stage abandons the background
/// write (its writers joined, its temporary folder removed). Errors: the model stage's, then the write's.
struct ModelFolderJob {
    std::filesystem::path dir;
    const PointCloud* cloud = nullptr;             ///< the scans read (in memory), or
    const std::vector<ScanInput>* scans = nullptr; ///< the scans streamed, with outOfCore
    const OutOfCoreConfig* outOfCore = nullptr;
    ReadReport* report = nullptr; ///< out of core: the read counts
    ModelAccelerator* accelerator = nullptr;
    std::function<nlohmann::json()> extra; ///< model.json's additions (none when empty)
    std::string writeStage = "write model";
};
Result<BuiltModel> buildModelFolder(Context& ctx, const PipelineConfig& cfg, const ModelFolderJob& job);

/// Reads a model folder written by writeModelFolder and, with `withGraph`, its graph when graph.bin is there (a
/// graph.bin that does not read is then an error). BadInput: not a model folder (no model.json), or a file that does
/// not parse (named). Without `withVoxels`, grid.vdb is not read (loadModel).
Result<BuiltModel> loadModelFolder(const std::filesystem::path& dir, bool withGraph = true, bool withVoxels = true);

// ── registration ─────────────────────────────────────────────────────────────────────────────────────────────────
/// Reads each scan file on its own (timed as "read") and registers them (host/register/register.h; scans[0] is the
/// reference). BadInput: a reader's error, fewer than two scans, a scan too small to register (named). A scan that
/// does not register is no error here: the result says why (Registration::failures).
Result<Registration> runRegisterStage(Context& ctx, const RegisterConfig& cfg,
                                      const std::vector<std::filesystem::path>& scans);

/// register.json: per scan its file, whether it registered (or why not), its 4×4 pose (row-major, file coordinates
/// into the common frame), overlap, residual RMS, ICP iterations, tilt; the voxel; `timings` merged in when given.
nlohmann::json registrationJson(const Registration& reg, const nlohmann::json& timings = {});

/// Writes DIR/register.json and, per registered scan, DIR/NN-STEM.pose.txt (the format --transform reads). Runtime
/// errors name the file.
Status writeRegistration(const Registration& reg, const std::filesystem::path& dir, const nlohmann::json& timings = {});

// ── graph stage ──────────────────────────────────────────────────────────────────────────────────────────────────
/// BadInput naming the values and what to change when the thresholds do not fit together: a step height below the
/// stair riser height (a step the walker takes would be a stair), a barrier height at or above the step height, a
/// step height at or above the body height, or a non-finite or non-positive value.
Status checkGraphConfig(const NavGraphConfig& cfg);

/// The navigation graph on a model (timed as "graph"). Errors: checkGraphConfig's, the builder's (no walk surface,
/// nothing walkable), cancellation.
Result<std::shared_ptr<const NavGraph>> runGraphStage(Context& ctx, const NavGraphConfig& cfg,
                                                      const EnvironmentModel& model);

/// Reads the graph of a model folder (graph.bin) alone.
Result<std::shared_ptr<const NavGraph>> loadGraphFiles(const std::filesystem::path& dir);

/// Writes graph.bin and graph.json into a model folder.
Status writeGraphFiles(const NavGraph& graph, const std::filesystem::path& dir);

// ── subjects ─────────────────────────────────────────────────────────────────────────────────────────────────────
/// The subject, analysed (timed as "subject"): "builtin" (the built-in reference gait), a clip file (.bvh, .c3d), or
/// an id in the gait database `subjectsDir`. BadInput: an id with no database, an id not in it, a clip that does not
/// read or analyse (named). A commanded `stride` (metres, > 0) picks the level gait of a subject with several level
/// clips (analyseSubjectAtStride: the blend of the two nearest by speed at that stride); 0 takes its first level clip.
/// `gait`: the analysis of the subject's clips (its step headings, GaitConfig::strideHeading).
Result<std::shared_ptr<const SubjectGait>> loadSubject(Context& ctx, const std::string& subject,
                                                       const std::optional<std::filesystem::path>& subjectsDir,
                                                       double stride = 0, const GaitConfig& gait = {});

/// One row of a subject listing.
struct SubjectRow {
    SubjectEntry entry;
    double speed = 0, stride = 0, cadence = 0; ///< m/s, m, steps/min, from the gait analysis (0 when it failed)
    std::string error;                         ///< why the clip could not be analysed
};
/// The built-in subject first, then every subject of the database folder (empty: only the built-in one), each
/// analysed for speed, stride and cadence; a clip that fails is listed with its error. BadInput: the folder is no
/// gait database.
Result<std::vector<SubjectRow>> listSubjects(Context& ctx, const std::filesystem::path& folder);

// ── route stage ──────────────────────────────────────────────────────────────────────────────────────────────────
/// A route query from its text form: start and goal in world metres, `profile` a built-in profile name (adult,
/// elderly, wheelchair) or a JSON file, `preference` shortest, fewest-turns, widest, avoid-stairs or weights.
Result<RouteQuery> makeRouteQuery(const glm::dvec3& start, const glm::dvec3& goal, const std::string& profile,
                                  const std::string& preference);

/// Candidate paths, the chosen one and its pelvis trajectory. An unreachable goal is not an error here (the result
/// says why); runWalkStage makes it one. Errors: no graph (BuiltModel::requireGraph), planRoute's BadInput.
Result<std::shared_ptr<const RouteResult>> runRouteStage(Context& ctx, const RouteConfig& cfg, const BuiltModel& model,
                                                         const RouteQuery& query);

/// paths.json as `walkscan route --json` prints it (world coordinates).
nlohmann::json routeJson(const RouteResult& route, const NavGraph& graph, const glm::dvec3& origin);
/// trajectory.csv (world coordinates).
std::string trajectoryCsv(const Trajectory& trajectory, const glm::dvec3& origin);
/// Writes paths.json and, when the goal is reachable, trajectory.csv into `dir`; returns the files written.
Result<std::vector<std::string>> writeRouteFiles(const std::filesystem::path& dir, const RouteResult& route,
                                                 const NavGraph& graph, const glm::dvec3& origin);

// ── walk stage ───────────────────────────────────────────────────────────────────────────────────────────────────
/// One walk on a model: who walks where.
struct WalkRequest {
    RouteQuery query;                           ///< start, goal (world metres), ability profile, preference
    std::shared_ptr<const SubjectGait> subject; ///< who walks (loadSubject); required
    double stride = 0;            ///< metres, (0, 2]; 0 takes PipelineConfig::walk.stride (0 there: the subject's own)
    std::filesystem::path outDir; ///< where its files go as each stage ends; empty: no files (writeWalkFiles later)
};

struct WalkOutput {
    std::shared_ptr<const SubjectGait> subject;
    RouteQuery query;
    std::shared_ptr<const RouteResult> route;
    WalkResult walk;                ///< the motion, footprints and steps in the model's local metres
    glm::dvec3 origin{0.0};         ///< the model's origin: world = local + origin (what the files add)
    nlohmann::json metrics;         ///< metrics.json as written (world coordinates)
    std::vector<std::string> files; ///< written, relative to the request's outDir
};

/// Route (timed as "route") then walk ("micro level"), writing paths.json and trajectory.csv after the route and
/// motion.bvh, joint_angles.csv, footprints.csv and metrics.json after the walk when the request has an outDir, so a
/// later failure keeps what came before. BadInput: no subject, a stride outside (0, 2] m, an unreachable goal
/// ("route: goal unreachable for profile 'P': REASON"), the route's and the walker's bad input.
Result<WalkOutput> runWalkStage(Context& ctx, const PipelineConfig& cfg, const BuiltModel& model,
                                const WalkRequest& request);

/// Several walks on one model, in order, each as runWalkStage; one that fails does not stop the others.
std::vector<Result<WalkOutput>> runWalkStages(Context& ctx, const PipelineConfig& cfg, const BuiltModel& model,
                                              const std::vector<WalkRequest>& requests);

/// The motion with the model's origin added to the pelvis positions: what motion.bvh and joint_angles.csv hold.
DhmMotion worldMotion(const WalkResult& walk, const glm::dvec3& origin);
/// footprints.csv (world coordinates).
std::string footprintsCsv(const WalkResult& walk, const glm::dvec3& origin);
/// metrics.json of a walk (without timings): the walker's metrics, per-step values, subject, profile, stride, origin.
/// `stride` is the stride the walk was given (metres; 0: the subject's own, written as stride_m).
nlohmann::json walkMetrics(const WalkOutput& walk, double stride);

/// Writes motion.bvh, joint_angles.csv, footprints.csv and metrics.json (walk.metrics) into `dir`, all in world
/// coordinates (walk.origin added); returns the files written. The viewer's export and `walkscan walk` write the same
/// bytes for the same walk.
Result<std::vector<std::string>> writeWalkFiles(const std::filesystem::path& dir, const WalkOutput& walk);

// ── audit ────────────────────────────────────────────────────────────────────────────────────────────────────────
/// What to audit a model against (docs/design/audit.md).
struct AuditRequest {
    std::string standard = "ada2010"; ///< a shipped standard (ada2010, din18040, japan-bf) or a JSON file
    /// Profiles whose reachability is judged: built-in names or JSON files (loadProfile).
    std::vector<std::string> profiles = {"adult", "elderly", "wheelchair"};
    std::optional<glm::dvec3> from; ///< world metres; nullopt: the largest walk surface
    AuditConfig config;
};

/// The audit of a built model (timed as "audit"). BadInput: no graph, an unknown standard or profile, a standard
/// file with an unknown key or a non-numeric value (named), a --from far from the graph.
Result<AuditResult> runAuditStage(Context& ctx, const BuiltModel& model, const AuditRequest& request);

// ── report ───────────────────────────────────────────────────────────────────────────────────────────────────────
/// The report's inputs from what the stages produced (model, graph, route, walk, reference, metrics, subject and the
/// walk's files); the caller adds the title, scene, device, notes and timings. `walk` may be null (stopped early).
ReportData reportInputs(const BuiltModel& model, const WalkOutput* walk);
/// Writes report.html and its images into `dir` (timed as "report").
Status writeReportStage(Context& ctx, const ReportData& data, const std::filesystem::path& dir);

// ── the main job ─────────────────────────────────────────────────────────────────────────────────────────────────
/// One walk of the main job, its subject given by id (loaded once per id).
struct MainJobWalk {
    RouteQuery query;
    std::string subject = "builtin"; ///< as loadSubject takes it
    /// metres; 0: PipelineConfig::walk.stride (0 there: the subject's own); loadSubject takes it too, so that it
    /// picks the level gait of a subject with several level clips
    double stride = 0;
    std::filesystem::path subdir; ///< its files' folder under the job's `out`; empty: `out` itself
    std::string name;             ///< how the report names it (walks after the first)
};

struct MainJob {
    std::filesystem::path out;                     ///< output folder (created)
    const PointCloud* cloud = nullptr;             ///< scans to build the model from, or
    std::optional<std::filesystem::path> modelDir; ///< a model folder to reuse, or
    /// scan files streamed and modelled tile by tile in the memory `outOfCore` bounds (runModelStageOutOfCore),
    /// when `outOfCore` is set; its tiles are recorded in model.json `out_of_core`.
    std::vector<ScanInput> scans;
    std::optional<OutOfCoreConfig> outOfCore;
    ModelAccelerator* accelerator = nullptr; ///< the model stage's device (null: the CPU reference)
    std::string deviceName = "cpu";          ///< what builds the model, for the report
    std::optional<std::filesystem::path> subjectsDir;
    std::vector<MainJobWalk> walks; ///< at least one; the report shows the first
    std::string sceneName;          ///< for the report
    std::vector<std::string> notes; ///< for the report (sources cited)
    nlohmann::json extra;           ///< merged into model.json
    /// The audit written beside the report (audit.json, .csv, .html, .bcfzip) and shown in it; nullopt: none.
    std::optional<AuditRequest> audit = AuditRequest{};
};

struct MainJobOutput {
    BuiltModel model;
    std::filesystem::path modelDir;
    std::string device;
    std::vector<WalkOutput> walks;
    std::optional<AuditResult> audit; ///< when the job asked for one
};

/// Model (built into OUT/model, or loaded), subjects, walks, report (OUT/report.html). A failing stage stops the job
/// with its error and keeps what the stages before it wrote; once the model exists the report is written even then,
/// saying where it stopped.
Result<MainJobOutput> runMainJob(Context& ctx, const PipelineConfig& cfg, const MainJob& job);

/// Writes a text file whole. Runtime error naming the file.
Status writeText(const std::filesystem::path& path, const std::string& text);

} // namespace host
