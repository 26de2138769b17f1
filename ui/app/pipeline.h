#pragma once
// The viewer's requests to the pipeline (host/pipeline, which the CLI runs too): its panels' values turned into the
// pipeline's config and queries, and the built-in scenes, which host/ cannot open. No stage logic lives here.

#include "core/context.h"
#include "core/result.h"
#include "gait/database.h"
#include "io/point_cloud.h"
#include "model/environment_model.h"
#include "navgraph/navgraph.h"
#include "pipeline/pipeline.h"
#include "route/route.h"

#include <glm/vec3.hpp>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ui {

using host::BuiltModel;
using host::SubjectRow;
using host::WalkOutput;

/// What "Build model" uses; the UI's preprocessing panel edits it.
struct PreprocessParams {
    double voxelSize = 0;    ///< metres; 0: derived from `density`. [0.001, 10] when set
    double density = 1000;   ///< target points per m² when voxelSize is 0, > 0
    double maxSlopeDeg = 20; ///< walk-surface angle threshold (degrees), (0, 90)
    /// metres, highest step the graph walks over, [stair riser height 0.1, 0.5]; a lower one is refused with a
    /// message (host::checkGraphConfig), never fitted by lowering the stair and barrier thresholds.
    double stepHeight = 0.20;
    double normalRadius = 0; ///< metres; 0: three voxels
    /// Who runs the per-voxel stages, as `walkscan model --device`: Auto the Vulkan kernels on the renderer's device
    /// when it is a hardware GPU, else the CPU reference; Gpu the kernels on any device; Cpu the reference.
    host::Device device = host::Device::Auto;
};

/// The pipeline config of the panel's values (the rest at the pipeline's defaults, as the CLI has them).
host::PipelineConfig pipelineConfig(const PreprocessParams& params);

/// Who walks where: what "Route" and "Walk" ask of the route and gait stages.
struct WalkRequest {
    glm::dvec3 start{0.0}, goal{0.0}; ///< world metres
    std::string subject = "builtin";  ///< subject id in the gait database ("builtin": the built-in gait)
    std::string profile = "adult";    ///< ability profile name (host::builtinProfiles()) or JSON file
    std::string preference = "shortest";
    double stride = 0; ///< metres; 0: the subject's own
};

/// What "open" produced: scans (a cloud), or a saved model folder (the model and, when saved, its graph).
struct OpenedScene {
    std::shared_ptr<const host::PointCloud> scan;
    std::shared_ptr<const host::EnvironmentModel> model;
    std::shared_ptr<const host::NavGraph> graph;
    std::string description;
};

/// Opens scans (several are merged), one model folder (containing model.json), or "scene:NAME[@POINTS]", a built-in
/// scene scanned by the simulated scanner (scenes::listPresets(); NAME may also be a scene .json file), with about
/// POINTS points when given.
host::Result<OpenedScene> openScene(host::Context& ctx, const std::vector<std::filesystem::path>& paths);

/// Builds the environment model from a cloud, then its navigation graph (host::runModelStage), the per-voxel stages on
/// `accelerator` (the GPU kernels; null: the CPU reference). A graph that fails keeps the model (BuiltModel::graphError
/// says why).
host::Result<BuiltModel> buildModel(host::Context& ctx, const PreprocessParams& params, const host::PointCloud& cloud,
                                    host::ModelAccelerator* accelerator);

/// Plans the route (candidates, the chosen path, the pelvis trajectory) for a request (host::runRouteStage).
host::Result<std::shared_ptr<const host::RouteResult>> planWalkRoute(host::Context& ctx, const BuiltModel& model,
                                                                     const WalkRequest& request);

/// Loads the subject ("builtin" or an id of the gait database `subjectFolder`), plans the route and walks it
/// (host::loadSubject, host::runWalkStage), writing no files; exportWalk writes them (host::writeWalkFiles).
host::Result<std::shared_ptr<const WalkOutput>> computeWalk(host::Context& ctx, const BuiltModel& model,
                                                            const WalkRequest& request,
                                                            const std::filesystem::path& subjectFolder);

} // namespace ui
