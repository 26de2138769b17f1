#pragma once
// What an ability profile asks of each navigation-graph edge, and why a goal the graph connects stays out of reach
// for a profile: the limits that bind, with the obstacles that break them.

#include "navgraph/navgraph.h"
#include "route/profile.h"

#include <cstdint>
#include <string>
#include <vector>

namespace host {

/// The profile limits an edge can break, in the order they are checked.
enum class Constraint : uint8_t {
    Stairs,    ///< a stair edge, and the profile may not use stairs
    Width,     ///< the passage is narrower than minPassageWidth
    Threshold, ///< a floor barrier (threshold, cable cover) higher than the profile's step up or down
    StepUp,    ///< a step up (not over a floor barrier) higher than maxStepUp
    StepDown,  ///< a step down (not over a floor barrier) deeper than maxStepDown
    Slope,     ///< a ramp steeper than maxSlopeDeg
};
constexpr int CONSTRAINT_COUNT = 6;

/// One limit an edge breaks for a walker leaving a given node: the edge's value and the profile's limit, in metres
/// (degrees for Slope; both 0 for Stairs).
struct EdgeViolation {
    Constraint kind = Constraint::Stairs;
    double value = 0;
    double limit = 0;
};

/// "needs stairs, profile forbids them", "passage 0.70 m is narrower than 0.80 m", "threshold 0.03 m is higher than
/// 0.02 m", "step up 0.15 m is higher than 0.02 m", "step down 0.15 m is deeper than 0.02 m", "slope 6.0 deg is
/// steeper than 4.8 deg".
std::string describe(const EdgeViolation& v);

/// The width (m) of the passage an edge crosses: 2 × the larger of two lower bounds on a walker's half-width that
/// fits — the smallest clearance along the segment between the node centres, and the half-chord where the two free
/// cylinders overlap (a disc of that radius slides from one cylinder into the other).
double edgePassageWidth(const NavGraph& graph, uint32_t e);

/// The height (m) of the highest floor barrier (threshold, cable cover) that edge e crosses, or a negative value
/// when it crosses none. A stair edge's steps are steps, not barriers: negative as well.
double edgeBarrierHeight(const NavGraph& graph, uint32_t e);

/// The highest step (m) walking edge e from node `from`, up or down: the measured floor barriers it crosses
/// (thresholds, cables: detected robustly against scan noise) where it crosses any, else the edge's own steps.
double edgeStep(const NavGraph& graph, uint32_t e, uint32_t from, bool up);

/// Every limit of the profile that edge e breaks for a walker leaving node `from` (empty: the profile passes).
/// Tolerances absorb voxel-level scan noise: 1 mm on widths, 5 mm on steps, 0.5° on slopes.
std::vector<EdgeViolation> edgeViolations(const AbilityProfile& profile, const NavGraph& graph, uint32_t e,
                                          uint32_t from);

/// Whether the profile can traverse edge e starting from node `from`; when not, `why` names every limit it breaks.
bool profileAllowsEdge(const AbilityProfile& profile, const NavGraph& graph, uint32_t e, uint32_t from,
                       std::string* why);

/// Why the profile cannot walk from node s to node t of the same graph component: the smallest sets of the
/// profile's limits that, relaxed, would open a way (a limit that alone opens one is named alone; limits that only
/// together open one are named together, joined by "and"; separate ways by "; "), each with the obstacles on the
/// shortest way it opens and where they are (world coordinates). For example "threshold 0.03 m is higher than
/// 0.02 m at (3.00,5.00,0.00)" or "passage 0.70 m is narrower than 0.80 m at (9.35,2.10,0.00); threshold 0.03 m
/// is higher than 0.02 m at (3.00,5.00,0.00)". Empty when the profile can reach t, or when nothing can.
std::string explainUnreachable(const NavGraph& graph, const AbilityProfile& profile, uint32_t s, uint32_t t);

} // namespace host
