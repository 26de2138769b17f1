#pragma once
// "Walk": the macro level (route) then the micro level (footprints, target postures, splines) for the chosen subject,
// as `walkscan walk` runs them. The result is immutable and shared with the panels and the playback.

#include "ui/app/pipeline.h"

#include "gait/gait.h"
#include "walk/walk.h"

#include <memory>

namespace ui {

struct WalkOutput {
    std::shared_ptr<const host::RouteResult> route;
    host::GaitReference reference; ///< the subject's gait (phase curves the plots compare against)
    host::WalkResult walk;         ///< the DHM's motion (local metres of the model), footprints, metrics
};

/// Plans the route, analyses the subject's clip (or takes the built-in gait) and synthesises the walk. The subject
/// is "builtin" or an id of the gait database in `subjectFolder`.
host::Result<std::shared_ptr<const WalkOutput>> computeWalk(host::Context& ctx, const host::EnvironmentModel& model,
                                                            const host::NavGraph& graph, const WalkRequest& request,
                                                            const std::filesystem::path& subjectFolder);

} // namespace ui
