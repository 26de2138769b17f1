#pragma once
// The pipeline stages the viewer runs, behind one small seam so that the app and its panels hold no pipeline
// logic: each function calls the host library's stages in order, as the CLI does. Stages the library does not have
// yet return an error that says so; the UI shows it and draws nothing for that part.

#include "core/context.h"
#include "core/result.h"
#include "io/point_cloud.h"
#include "model/environment_model.h"

#include <glm/vec3.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace ui {

/// What "Build model" uses; the UI's preprocessing panel edits it.
struct PreprocessParams {
    double voxelSize = 0;         ///< metres; 0: derived from `density`
    double density = 1000;        ///< target points per m² when voxelSize is 0
    double maxSlopeDeg = 20;      ///< walk-surface angle threshold (degrees), (0, 90)
    double stepHeight = 0.20;     ///< metres, highest step the graph joins, [0, 0.5]
    double normalRadius = 0;      ///< metres; 0: three voxels
};

/// Who walks where: what "Walk" asks of the route and gait stages.
struct WalkRequest {
    glm::dvec3 start{0.0}, goal{0.0};  ///< world metres
    std::string subject;               ///< subject id in the gait database, or a clip file
    std::string profile = "adult";     ///< ability profile name (host::builtinProfiles()) or JSON file
    std::string preference = "shortest";
    double stride = 0;                 ///< metres; 0: the subject's own
};

/// What "open" produced: scans (a cloud) or a saved model (a model, perhaps with its source cloud absent).
struct OpenedScene {
    std::shared_ptr<const host::PointCloud> scan;
    std::shared_ptr<const host::EnvironmentModel> model;
    std::string description;
};

/// Opens scans (several are merged) or one model folder (containing model.json).
host::Result<OpenedScene> openScene(host::Context& ctx, const std::vector<std::filesystem::path>& paths);

/// Builds the environment model from a cloud.
host::Result<std::shared_ptr<const host::EnvironmentModel>> buildModel(host::Context& ctx,
                                                                        const PreprocessParams& params,
                                                                        const host::PointCloud& cloud);

/// Which stages this build has, for the panels (e.g. "readers", "model").
bool hasStage(const std::string& name);

} // namespace ui
