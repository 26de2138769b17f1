#pragma once
// Headless pictures of a walk for the report: a top view of the environment model, the graph, the barriers, the
// candidate paths, the trajectory and the footprints; side views of the digital human; joint-angle plots.

#include "model/environment_model.h"
#include "navgraph/navgraph.h"
#include "report/canvas.h"
#include "route/route.h"
#include "walk/walk.h"

#include <vector>

namespace host {

struct TopViewConfig {
    int width = 1400;          ///< pixels; the height follows the model's aspect ratio, [200, 8000]
    int maxHeight = 1400;      ///< pixels
    bool drawCylinders = true; ///< the graph's nodes as circles of their radius
    bool drawEdges = true;
    size_t maxPoints = 4000000; ///< points drawn at most (evenly decimated beyond)
};

/// Top view, +Y up in the picture. Walk points coloured by walk-surface id, other points grey (darker = higher), the
/// graph, barriers (red), candidate paths (thin, the chosen one thick), the trajectory and the footprints (L blue,
/// R orange). Any of graph, route, walk may be null.
Image renderTopView(const TopViewConfig& cfg, const EnvironmentModel& model, const NavGraph* graph,
                    const RouteResult* route, const WalkResult* walk);

/// Side view of the DHM at one frame, looking across the walking direction, with the walk points within 0.5 m of
/// the walking plane as the ground and a few frames before it as faint ghosts.
Image renderDhmSideView(const WalkResult& walk, const EnvironmentModel& model, size_t frame, int width = 480,
                        int height = 420);

/// Joint-angle plot over the step phase: the DHM's mean curve against the reference clip's, for one DOF and one
/// leading side, in degrees.
Image renderJointPlot(const std::string& title, const PhaseCurve& dhm, const PhaseCurve& reference);

} // namespace host
