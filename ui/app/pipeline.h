#pragma once
// The pipeline stages the viewer runs, behind one small seam so that the app and its panels hold no pipeline
// logic: each function calls the library's stages in order, as the CLI does (readers, scenes, the model stage, the
// navigation graph, the route, the gait database). Stages the library does not have yet (the micro-level walk)
// return an error that says so; the UI shows it and draws nothing for that part.

#include "core/context.h"
#include "core/result.h"
#include "gait/database.h"
#include "io/point_cloud.h"
#include "model/environment_model.h"
#include "navgraph/navgraph.h"
#include "route/route.h"

#include <glm/vec3.hpp>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ui {

/// What "Build model" uses; the UI's preprocessing panel edits it.
struct PreprocessParams {
    double voxelSize = 0;     ///< metres; 0: derived from `density`. [0.001, 10] when set
    double density = 1000;    ///< target points per m² when voxelSize is 0, > 0
    double maxSlopeDeg = 20;  ///< walk-surface angle threshold (degrees), (0, 90)
    double stepHeight = 0.20; ///< metres, highest step the graph walks over, (0, 0.5]
    double normalRadius = 0;  ///< metres; 0: three voxels
};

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

struct BuiltModel {
    std::shared_ptr<const host::EnvironmentModel> model;
    std::shared_ptr<const host::NavGraph> graph;
};

/// Builds the environment model from a cloud, then its navigation graph (stages grid … surfaces, then graph).
host::Result<BuiltModel> buildModel(host::Context& ctx, const PreprocessParams& params, const host::PointCloud& cloud);

/// Plans the route (candidates, the chosen path, the pelvis trajectory) for a request.
host::Result<std::shared_ptr<const host::RouteResult>> planWalkRoute(host::Context& ctx,
                                                                     const host::EnvironmentModel& model,
                                                                     const host::NavGraph& graph,
                                                                     const WalkRequest& request);

/// One row of the subject table.
struct SubjectRow {
    host::SubjectEntry entry;
    double speed = 0, stride = 0, cadence = 0; ///< m/s, m, steps/min, from the gait analysis (0 when it failed)
    std::string error;                         ///< why the clip could not be analysed
};
/// The built-in subject first, then every subject of the database folder (empty: only the built-in one), each
/// analysed for speed, stride and cadence. A clip that fails is listed with its error.
host::Result<std::vector<SubjectRow>> listSubjects(host::Context& ctx, const std::filesystem::path& folder);

/// Whether this build has the micro-level walk (footprints, IK, splines; see app_walk.cpp).
bool hasWalkStage();

} // namespace ui
