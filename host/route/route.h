#pragma once
// The macro level: from a start and a goal in world coordinates to candidate paths over the navigation graph, the
// one chosen by cost and the subject's preference, and the smooth pelvis trajectory S^O along it.
// Cost terms and the optimisation are documented in docs/design/route.md.

#include "core/context.h"
#include "core/result.h"
#include "model/environment_model.h"
#include "navgraph/navgraph.h"
#include "route/constraints.h"
#include "route/profile.h"
#include "route/trajectory.h"

#include <memory>
#include <string>
#include <vector>

namespace host {

struct RouteConfig {
    /// A start or goal farther than this (m) from every walk surface is an error. (0, 5].
    double snapDistance = 0.5;
    /// Yen's k shortest loopless paths, [1, 50].
    size_t kShortest = 4;
    /// The method's bounded depth-first search: paths at most maxLengthRatio × the shortest weight (≥ 1), at most
    /// dfsMaxPaths of them, at most dfsMaxExpansions node expansions. dfsMaxPaths = 0 turns it off.
    double maxLengthRatio = 1.5;
    size_t dfsMaxPaths = 8;
    size_t dfsMaxExpansions = 20000;
    /// Candidates kept in the result (chosen first), [1, 100].
    size_t maxCandidates = 6;
    /// Two candidates sharing more than this fraction of their length are the same route for the user. (0, 1].
    double maxOverlap = 0.95;
    /// Edges within this distance (m) of the start or the goal do not count as the path's narrowest passage: a start
    /// beside a wall is not a narrow passage. [0, 10].
    double endZone = 1.0;
    TrajectoryConfig trajectory;
};

struct RouteQuery {
    glm::dvec3 start{0.0}; ///< world metres
    glm::dvec3 goal{0.0};  ///< world metres
    AbilityProfile profile;
    PreferenceWeights preference;
};

/// The cost terms of one candidate path (units in docs/design/route.md).
struct PathCostTerms {
    double length = 0;    ///< m
    double turns = 0;     ///< rad
    double narrow = 0;    ///< m / m
    double stairs = 0;    ///< m
    double barriers = 0;  ///< count
    double narrowest = 0; ///< 1/m: one over the narrowest passage width on the path
};

struct CandidatePath {
    std::vector<uint32_t> nodes;
    std::vector<uint32_t> edges;
    PathCostTerms terms;
    double cost = 0;
    double minWidth = 0; ///< m, narrowest passage on the path (2 × the smallest edge clearance), ends excluded
    bool usesStairs = false;
    std::vector<uint32_t> barriers; ///< barrier indices crossed
};

struct RouteResult {
    bool reachable = false;
    std::string reason;           ///< why not, when not reachable
    glm::dvec3 startOnFloor{0.0}; ///< local metres: the snapped start
    glm::dvec3 goalOnFloor{0.0};
    uint32_t startNode = 0, goalNode = 0;
    std::vector<CandidatePath> paths; ///< the chosen path first, then alternatives by cost
    int chosen = -1;                  ///< index into paths, -1 when unreachable
    Trajectory trajectory;            ///< of the chosen path (local metres)
    std::vector<StageTiming> timings; ///< snap, candidates, choice, trajectory
};

class GraphFreeSpace;
struct SearchGraph;

/// A route query object over one model and its graph: owns the walk-point index and the search graphs it has built
/// (one per profile and preference), so repeated queries stay fast. The model and the graph must outlive it.
class RoutePlanner {
  public:
    RoutePlanner(const EnvironmentModel& model, const NavGraph& graph);
    ~RoutePlanner();
    RoutePlanner(const RoutePlanner&) = delete;
    RoutePlanner& operator=(const RoutePlanner&) = delete;

    /// As planRoute below.
    Result<RouteResult> plan(Context& ctx, const RouteConfig& cfg, const RouteQuery& query);
    const GraphFreeSpace& freeSpace() const { return *m_space; }

  private:
    struct Cached;
    const EnvironmentModel* m_model;
    const NavGraph* m_graph;
    std::unique_ptr<GraphFreeSpace> m_space;
    std::vector<std::unique_ptr<Cached>> m_cache;
};

/// Plans a route. BadInput errors: NaN coordinates, a start or goal off every walk surface (the message says which
/// and how far), start equal to goal, a config outside its limits. An unreachable goal is not an error: the result
/// says reachable = false and why: "goal is not connected to the start" when no walker could get there, else the
/// profile's limits that bind and where (explainUnreachable: "needs stairs, profile forbids them", "passage 0.70 m
/// is narrower than 0.80 m at (...)", "threshold 0.03 m is higher than 0.02 m at (...)").
Result<RouteResult> planRoute(Context& ctx, const RouteConfig& cfg, const EnvironmentModel& model,
                              const NavGraph& graph, const RouteQuery& query);

} // namespace host
