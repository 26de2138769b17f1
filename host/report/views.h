#pragma once
// Headless pictures of a walk for the report: a top view of the environment model, the graph, the barriers, the
// candidate paths, the trajectory and the footprints; side views of the digital human; joint-angle plots.

#include "model/environment_model.h"
#include "navgraph/navgraph.h"
#include "report/canvas.h"
#include "route/route.h"
#include "walk/walk.h"

#include <glm/vec4.hpp>

#include <string>
#include <vector>

namespace host {

struct TopViewConfig {
    int width = 1400;          ///< pixels; the height follows the model's aspect ratio, [200, 8000]
    int maxHeight = 1400;      ///< pixels
    bool drawCylinders = true; ///< the graph's nodes as circles of their radius
    bool drawEdges = true;
    size_t maxPoints = 4000000; ///< points drawn at most (evenly decimated beyond)
    /// Each storey seen from below its ceiling: a point more than this (m) above the highest walk surface under it
    /// (within 0.5 m in plan) is left out, so the floor, not the ceiling, is seen. 0 draws every point.
    double ceilingHeadroom = 2.2;
    /// belowCeilingMask(model, ceilingHeadroom) computed once by a caller drawing many views of one model (null:
    /// computed here). Not owned; must match the model.
    const std::vector<uint8_t>* belowCeiling = nullptr;
    /// pointHeightRange(model), likewise (lowest above highest: computed here): the heights that shade the points.
    glm::vec2 heightRange{1, 0};
    /// planChunkBounds(model), likewise, for cropped views (null, or not the model's: every point is looked at).
    const std::vector<glm::vec4>* chunkBounds = nullptr;
    /// Crop to this plan rectangle (local metres, low and high corners); lo >= hi: the whole model.
    glm::dvec2 windowLo{0}, windowHi{0};
    /// Numbered marks drawn on top (the audit's findings): local plan position, colour, label.
    struct Marker {
        glm::dvec2 position{0};
        Rgba colour{214, 39, 40, 255};
        std::string label;
    };
    std::vector<Marker> markers;
};

/// Per point of the model, whether it lies at most `headroom` (m) above the highest walk surface below it (within
/// 0.5 m in plan; points over no walk surface are judged against the lowest one): what a plan view of each storey
/// shows.
std::vector<uint8_t> belowCeilingMask(const EnvironmentModel& model, double headroom);
/// The lowest and the highest of the model's points (local z, m).
glm::vec2 pointHeightRange(const EnvironmentModel& model);
/// The points taken in runs of this many consecutive ones, for planChunkBounds.
constexpr size_t PLAN_CHUNK_POINTS = 4096;
/// The plan bounds (x lo, y lo, x hi, y hi; local m) of each run of PLAN_CHUNK_POINTS consecutive points. A cropped
/// view passes over the runs that lie outside its rectangle without looking at their points: a model's points are
/// stored in voxel order, so a run covers a strip a few voxels wide (0.25 x 4 m on the 7 M office's model), and a
/// 6 m snapshot of a large model looks at a fraction of them. The points drawn and their order are the same.
std::vector<glm::vec4> planChunkBounds(const EnvironmentModel& model);

/// Top view, +Y up in the picture. Walk points coloured by walk-surface id, other points grey (darker = higher), the
/// graph, barriers (red), candidate paths (thin, the chosen one thick), the trajectory and the footprints (L blue,
/// R orange). Any of graph, route, walk may be null.
Image renderTopView(const TopViewConfig& cfg, const EnvironmentModel& model, const NavGraph* graph,
                    const RouteResult* route, const WalkResult* walk);

/// Side view of the DHM at one frame, looking across the walking direction, with the walk points within 0.5 m of
/// the walking plane as the ground and a few frames before it as faint ghosts.
Image renderDhmSideView(const WalkResult& walk, const EnvironmentModel& model, size_t frame, int width = 480,
                        int height = 420);

/// Joint-angle plot over the step phase: the DHM's mean curve against the reference clip's (named `referenceName` in
/// the legend; none drawn when empty), for one DOF and one leading side, in degrees.
Image renderJointPlot(const std::string& title, const PhaseCurve& dhm, const PhaseCurve& reference,
                      const std::string& referenceName = "reference clip");

} // namespace host
