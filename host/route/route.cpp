#include "route/route.h"

#include "core/parse.h"
#include "route/free_space.h"
#include "route/search_graph.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

namespace host {

namespace {

constexpr double PI = 3.14159265358979323846;

std::string metres(double v) {
    return formatMetres(v);
}

double horizontalLength(const NavGraph& g, const NavEdge& e) {
    const glm::vec3 d = g.nodes[e.b].position - g.nodes[e.a].position;
    return std::hypot(static_cast<double>(d.x), static_cast<double>(d.y));
}

double arcWeight(const NavGraph& g, const NavEdge& e, const PreferenceWeights& w) {
    const double len = std::max(1e-3, static_cast<double>(e.length));
    double weight = w.length * len + w.narrow * len / std::max(0.05, static_cast<double>(e.minClearance)) +
                    w.stairs * (e.isStair ? len : 0.0) + w.barriers * static_cast<double>(e.barriers.size());
    (void)g;
    // Keep every weight positive so that searches terminate even for a turns-only preference.
    return weight + 1e-3 * len;
}

SearchGraph searchGraphFor(const NavGraph& g, const AbilityProfile* profile, const PreferenceWeights& w) {
    std::vector<Arc> arcs;
    arcs.reserve(g.edges.size() * 2);
    for (uint32_t i = 0; i < g.edges.size(); ++i) {
        const NavEdge& e = g.edges[i];
        const double weight = arcWeight(g, e, w);
        if (!profile || profileAllowsEdge(*profile, g, i, e.a, nullptr)) arcs.push_back({e.a, e.b, weight, i});
        if (!profile || profileAllowsEdge(*profile, g, i, e.b, nullptr)) arcs.push_back({e.b, e.a, weight, i});
    }
    return buildSearchGraph(g.nodes.size(), arcs);
}

/// Whether edge e lies within `zone` metres (horizontally) of the start or the goal.
bool nearEnds(const NavGraph& g, const NavEdge& e, const glm::dvec3& start, const glm::dvec3& goal, double zone) {
    for (uint32_t n : {e.a, e.b}) {
        const glm::dvec3 p(g.nodes[n].position);
        if (std::hypot(p.x - start.x, p.y - start.y) < zone || std::hypot(p.x - goal.x, p.y - goal.y) < zone)
            return true;
    }
    return false;
}

PathCostTerms costTerms(const NavGraph& g, const GraphPath& p, const SearchGraph& sg, const glm::dvec3& start,
                        const glm::dvec3& goal, double endZone, CandidatePath& out) {
    PathCostTerms t;
    std::vector<uint32_t> barriers;
    out.minWidth = 1e9;
    for (uint32_t a : p.arcs) {
        const uint32_t ei = sg.edgeIds[a];
        const NavEdge& e = g.edges[ei];
        out.edges.push_back(ei);
        const double len = horizontalLength(g, e);
        t.length += len;
        t.narrow += len / std::max(0.05, static_cast<double>(e.minClearance));
        if (e.isStair) {
            t.stairs += len;
            out.usesStairs = true;
        }
        barriers.insert(barriers.end(), e.barriers.begin(), e.barriers.end());
        if (!nearEnds(g, e, start, goal, endZone)) out.minWidth = std::min(out.minWidth, edgePassageWidth(g, ei));
    }
    if (out.minWidth > 1e8) { // every edge lies near the ends: take them all
        for (uint32_t ei : out.edges) out.minWidth = std::min(out.minWidth, edgePassageWidth(g, ei));
    }
    if (p.arcs.empty()) out.minWidth = 0;
    t.narrowest = out.minWidth > 0 ? 1.0 / out.minWidth : 0.0;
    // Turning: heading changes along start → node centres → goal.
    std::vector<glm::dvec2> pts{{start.x, start.y}};
    for (uint32_t n : p.nodes) pts.emplace_back(g.nodes[n].position.x, g.nodes[n].position.y);
    pts.emplace_back(goal.x, goal.y);
    double prevHeading = NAN;
    for (size_t i = 1; i < pts.size(); ++i) {
        const glm::dvec2 d = pts[i] - pts[i - 1];
        if (std::hypot(d.x, d.y) < 0.05) continue;
        const double h = std::atan2(d.y, d.x);
        if (!std::isnan(prevHeading)) {
            double dh = std::fmod(h - prevHeading + 3 * PI, 2 * PI) - PI;
            t.turns += std::abs(dh);
        }
        prevHeading = h;
    }
    std::sort(barriers.begin(), barriers.end());
    barriers.erase(std::unique(barriers.begin(), barriers.end()), barriers.end());
    t.barriers = static_cast<double>(barriers.size());
    out.barriers = std::move(barriers);
    out.nodes = p.nodes;
    return t;
}

double weighted(const PathCostTerms& t, const PreferenceWeights& w) {
    return w.length * t.length + w.turns * t.turns + w.narrow * t.narrow + w.stairs * t.stairs +
           w.barriers * t.barriers + w.narrowest * t.narrowest;
}

/// The fraction of a's length on edges that b uses too; `bSorted` is b's edges in increasing order.
double overlap(const NavGraph& g, const CandidatePath& a, const std::vector<uint32_t>& bSorted) {
    double shared = 0, total = 0;
    for (uint32_t e : a.edges) {
        const double len = g.edges[e].length;
        total += len;
        if (std::binary_search(bSorted.begin(), bSorted.end(), e)) shared += len;
    }
    return total > 0 ? shared / total : 1.0;
}

std::vector<uint32_t> sortedEdges(const CandidatePath& c) {
    std::vector<uint32_t> v = c.edges;
    std::sort(v.begin(), v.end());
    return v;
}

Status checkConfig(const RouteConfig& cfg) {
    if (!(cfg.snapDistance > 0 && cfg.snapDistance <= 5))
        return Error::badInput("route: snap distance outside (0, 5] m");
    if (cfg.kShortest < 1 || cfg.kShortest > 50) return Error::badInput("route: k shortest outside [1, 50]");
    if (!(cfg.maxLengthRatio >= 1)) return Error::badInput("route: max length ratio below 1");
    if (cfg.maxCandidates < 1 || cfg.maxCandidates > 100) return Error::badInput("route: candidates outside [1, 100]");
    if (!(cfg.maxOverlap > 0 && cfg.maxOverlap <= 1)) return Error::badInput("route: max overlap outside (0, 1]");
    if (!(cfg.endZone >= 0 && cfg.endZone <= 10)) return Error::badInput("route: end zone outside [0, 10] m");
    return Ok{};
}

bool finite(const glm::dvec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

} // namespace

struct RoutePlanner::Cached {
    std::string key;
    SearchGraph graph;
    std::unique_ptr<PathSearch> search;
};

namespace {

/// Snaps an end of the route to the walk surface and to the widest graph node that holds it. `p` is local, `world`
/// the same point in world coordinates for the message, `which` "start" or "goal".
Status snapToGraph(const GraphFreeSpace& space, const NavGraph& graph, const RouteConfig& cfg, const glm::dvec3& p,
                   const char* which, const glm::dvec3& world, glm::dvec3& onFloor, uint32_t& node) {
    auto w = space.nearestWalkPoint(p, cfg.snapDistance);
    if (!w) {
        // The floor under a scanner is never seen, but the graph fills it: a point inside a node's cylinder stands on
        // that node's floor.
        const glm::vec3 q(p);
        for (uint32_t n : space.locator().containing(q, static_cast<float>(cfg.snapDistance)))
            if (!w || std::abs(graph.nodes[n].position.z - q.z) < std::abs(float(w->z) - q.z))
                w = glm::dvec3(p.x, p.y, graph.nodes[n].position.z);
    }
    if (!w)
        return Error::badInput(std::string("route: ") + which + " " + formatVec3(world) + " is more than " +
                               metres(cfg.snapDistance) + " from any walk surface");
    onFloor = *w;
    // Of the cylinders that hold the point, the widest: a walker standing there can move into it, and a small node
    // squeezed against a table next to the goal must not make the goal look narrower than it is.
    int32_t n = -1;
    const float reachZ = static_cast<float>(graph.config.stepHeight + 0.1);
    for (uint32_t c : space.locator().containing(glm::vec3(*w), reachZ))
        if (n < 0 || graph.nodes[c].radius > graph.nodes[size_t(n)].radius) n = int32_t(c);
    if (n < 0) n = space.locator().nearest(glm::vec3(*w), reachZ, 2.0f);
    if (n < 0)
        return Error::badInput(std::string("route: ") + which + " " + formatVec3(world) +
                               " is on a walk surface that has no free space around it (no graph node within 2 m)");
    node = static_cast<uint32_t>(n);
    return Ok{};
}

/// The raw candidate paths: the widest ones when the preference weighs the narrowest passage, the k shortest, and
/// a bounded depth-first search up to maxLengthRatio times the shortest (`toGoal`: the search's distances to the goal).
std::vector<GraphPath> candidatePaths(const NavGraph& graph, const SearchGraph& sg, PathSearch& search,
                                      const RouteConfig& cfg, const RouteQuery& query, const RouteResult& out,
                                      const std::vector<double>& toGoal) {
    std::vector<GraphPath> raw;
    if (query.preference.narrowest > 0) {
        // Widest first: the paths whose narrowest passage is as wide as any path allows (2 cm of scan tolerance).
        std::vector<double> width(sg.arcCount());
        for (size_t a = 0; a < sg.arcCount(); ++a) {
            const NavEdge& e = graph.edges[sg.edgeIds[a]];
            width[a] = nearEnds(graph, e, out.startOnFloor, out.goalOnFloor, cfg.endZone)
                           ? 1e9
                           : edgePassageWidth(graph, sg.edgeIds[a]);
        }
        const double best = widestPathCapacity(sg, width, out.startNode, out.goalNode);
        const SearchGraph wide = filterArcs(sg, width, best - 0.02);
        PathSearch wideSearch(wide);
        for (GraphPath& p : wideSearch.kShortest(out.startNode, out.goalNode, cfg.kShortest)) {
            // Arc indices refer to `wide`; map them back to `sg` through the edge and its direction.
            GraphPath q{p.nodes, {}, p.weight};
            for (size_t i = 0; i + 1 < p.nodes.size(); ++i) {
                const uint32_t e = wide.edgeIds[p.arcs[i]];
                for (uint32_t a = sg.offsets[p.nodes[i]]; a < sg.offsets[p.nodes[i] + 1]; ++a)
                    if (sg.edgeIds[a] == e && sg.targets[a] == p.nodes[i + 1]) {
                        q.arcs.push_back(a);
                        break;
                    }
            }
            raw.push_back(std::move(q));
        }
    }
    for (GraphPath& p : search.kShortest(out.startNode, out.goalNode, cfg.kShortest)) raw.push_back(std::move(p));
    if (cfg.dfsMaxPaths > 0) {
        auto dfs = search.boundedDepthFirst(out.startNode, out.goalNode, toGoal[out.startNode] * cfg.maxLengthRatio,
                                            cfg.dfsMaxPaths, cfg.dfsMaxExpansions);
        raw.insert(raw.end(), dfs.begin(), dfs.end());
    }
    return raw;
}

/// The candidates by cost (the terms weighted by the preference), near-duplicates dropped, into out.paths.
void choosePaths(const NavGraph& graph, const SearchGraph& sg, const std::vector<GraphPath>& raw,
                 const RouteConfig& cfg, const RouteQuery& query, RouteResult& out) {
    std::vector<CandidatePath> cands;
    std::set<std::vector<uint32_t>> seen;
    for (const GraphPath& p : raw) {
        if (!seen.insert(p.nodes).second) continue;
        CandidatePath c;
        c.terms = costTerms(graph, p, sg, out.startOnFloor, out.goalOnFloor, cfg.endZone, c);
        c.cost = weighted(c.terms, query.preference);
        cands.push_back(std::move(c));
    }
    std::stable_sort(cands.begin(), cands.end(), [](const auto& a, const auto& b) { return a.cost < b.cost; });
    std::vector<std::vector<uint32_t>> keptEdges; // each kept path's edges, sorted
    for (auto& c : cands) {
        std::vector<uint32_t> edges = sortedEdges(c);
        bool duplicate = false;
        for (size_t k = 0; k < out.paths.size() && !duplicate; ++k)
            duplicate = overlap(graph, c, keptEdges[k]) > cfg.maxOverlap &&
                        overlap(graph, out.paths[k], edges) > cfg.maxOverlap;
        if (!duplicate) {
            out.paths.push_back(std::move(c));
            keptEdges.push_back(std::move(edges));
        }
        if (out.paths.size() >= cfg.maxCandidates) break;
    }
}

/// The waypoints of the trajectory along the chosen path, from the start on the floor to the goal on the floor.
///
/// The walker heads straight for the farthest of the path's first nodes whose cylinder already holds the start,
/// instead of stepping back to the start node's centre and turning round, which would bend the band into a hairpin;
/// likewise at the goal. A cylinder is convex and free of obstacles, so the straight segment from a point inside it
/// to its centre is free, and no tighter than the cylinder's clearance at that point. Where the path still turns
/// back at its first node (by more than 120°), the walker heads for the next node when the two cylinders together
/// cover the straight segment (so it is free as well); likewise at the goal.
std::vector<glm::dvec3> trajectoryWaypoints(const NavGraph& graph, const RouteResult& out) {
    const std::vector<uint32_t>& nodes = out.paths[0].nodes;
    auto centre = [&](size_t i) { return glm::dvec3(graph.nodes[nodes[i]].position); };
    auto holds = [&](size_t i, const glm::dvec3& p) {
        const NavNode& v = graph.nodes[nodes[i]];
        const glm::dvec3 c = centre(i);
        return std::hypot(p.x - c.x, p.y - c.y) < static_cast<double>(v.radius) &&
               std::abs(p.z - c.z) <= graph.config.stepHeight + 0.1;
    };
    // Whether the cylinders of nodes i and j (1 cm less, for the scan's single precision) cover the segment a→b.
    auto covered = [&](const glm::dvec3& a, const glm::dvec3& b, size_t i, size_t j) {
        const glm::dvec2 d(b.x - a.x, b.y - a.y);
        const double dd = glm::dot(d, d);
        if (dd < 1e-12) return true;
        double lo[2], hi[2];
        int k = 0;
        for (size_t n : {i, j}) {
            const glm::dvec3 c = centre(n);
            const double r = static_cast<double>(graph.nodes[nodes[n]].radius) - 0.01;
            const glm::dvec2 f(a.x - c.x, a.y - c.y);
            // |f + u d|² < r²: dd u² + 2 (f·d) u + f·f − r² < 0.
            const double bq = glm::dot(f, d), cq = glm::dot(f, f) - r * r, disc = bq * bq - dd * cq;
            if (r <= 0 || disc <= 0) return false;
            lo[k] = (-bq - std::sqrt(disc)) / dd;
            hi[k] = (-bq + std::sqrt(disc)) / dd;
            ++k;
        }
        if (lo[0] > lo[1]) std::swap(lo[0], lo[1]), std::swap(hi[0], hi[1]);
        return lo[0] <= 0 && hi[0] >= lo[1] && std::max(hi[0], hi[1]) >= 1;
    };
    auto turnsBack = [](const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
        const glm::dvec2 u(b.x - a.x, b.y - a.y), v(c.x - b.x, c.y - b.y);
        const double nu = glm::length(u), nv = glm::length(v);
        return nu > 1e-6 && nv > 1e-6 && glm::dot(u, v) < -0.5 * nu * nv;
    };
    size_t first = 0, last = nodes.size(); // the nodes [first, last) are waypoints
    for (size_t k = first + 1; k < last; ++k)
        if (holds(k, out.startOnFloor)) first = k;
    for (size_t k = last - 1; k-- > first;)
        if (holds(k, out.goalOnFloor)) last = k + 1;
    while (last - first >= 2 && turnsBack(out.startOnFloor, centre(first), centre(first + 1)) &&
           std::abs(out.startOnFloor.z - centre(first + 1).z) <= graph.config.stepHeight + 0.1 &&
           covered(out.startOnFloor, centre(first + 1), first, first + 1))
        ++first;
    while (last - first >= 2 && turnsBack(centre(last - 2), centre(last - 1), out.goalOnFloor) &&
           std::abs(out.goalOnFloor.z - centre(last - 2).z) <= graph.config.stepHeight + 0.1 &&
           covered(out.goalOnFloor, centre(last - 2), last - 1, last - 2))
        --last;
    std::vector<glm::dvec3> waypoints{out.startOnFloor};
    for (size_t i = first; i < last; ++i) waypoints.emplace_back(graph.nodes[nodes[i]].position);
    waypoints.push_back(out.goalOnFloor);
    // Drop waypoints closer than 5 cm to the previous one (start inside its node's cylinder, say).
    std::vector<glm::dvec3> wp;
    for (const auto& p : waypoints)
        if (wp.empty() || std::hypot(p.x - wp.back().x, p.y - wp.back().y) > 0.05 || &p == &waypoints.back())
            wp.push_back(p);
    return wp;
}

} // namespace

RoutePlanner::RoutePlanner(const EnvironmentModel& model, const NavGraph& graph)
    : m_model(&model), m_graph(&graph), m_space(std::make_unique<GraphFreeSpace>(graph, model)) {}

RoutePlanner::~RoutePlanner() = default;

Result<RouteResult> planRoute(Context& ctx, const RouteConfig& cfg, const EnvironmentModel& model,
                              const NavGraph& graph, const RouteQuery& query) {
    RoutePlanner planner(model, graph);
    return planner.plan(ctx, cfg, query);
}

Result<RouteResult> RoutePlanner::plan(Context& ctx, const RouteConfig& cfg, const RouteQuery& query) {
    const EnvironmentModel& model = *m_model;
    const NavGraph& graph = *m_graph;
    WS_TRY(checkConfig(cfg));
    if (!finite(query.start)) return Error::badInput("route: start coordinates are not finite");
    if (!finite(query.goal)) return Error::badInput("route: goal coordinates are not finite");
    if (graph.nodes.empty()) return Error::badInput("route: the model's navigation graph has no nodes");
    RouteResult out;

    // 1. Snap start and goal to the walk surface and to a node.
    double t0 = nowSeconds();
    const GraphFreeSpace& space = *m_space;
    const glm::dvec3 startLocal = query.start - model.origin, goalLocal = query.goal - model.origin;
    WS_TRY(snapToGraph(space, graph, cfg, startLocal, "start", query.start, out.startOnFloor, out.startNode));
    WS_TRY(snapToGraph(space, graph, cfg, goalLocal, "goal", query.goal, out.goalOnFloor, out.goalNode));
    {
        const glm::dvec3 d = out.goalOnFloor - out.startOnFloor;
        if (std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z) < 0.05)
            return Error::badInput("route: start and goal are the same place " + formatVec3(query.start));
    }
    out.timings.push_back({"snap", nowSeconds() - t0});

    // 2. Candidates over the graph the profile can pass.
    t0 = nowSeconds();
    // The search graph of this profile and preference, built once per planner.
    char keyBuf[256];
    const AbilityProfile& pr = query.profile;
    const PreferenceWeights& pw = query.preference;
    std::snprintf(keyBuf, sizeof keyBuf, "%g %g %g %d %g|%g %g %g %g %g %g", pr.maxStepUp, pr.maxStepDown,
                  pr.minPassageWidth, pr.mayUseStairs ? 1 : 0, pr.maxSlopeDeg, pw.length, pw.turns, pw.narrow,
                  pw.stairs, pw.barriers, pw.narrowest);
    Cached* cached = nullptr;
    for (auto& c : m_cache)
        if (c->key == keyBuf) cached = c.get();
    if (!cached) {
        auto c = std::make_unique<Cached>();
        c->key = keyBuf;
        c->graph = searchGraphFor(graph, &query.profile, query.preference);
        c->search = std::make_unique<PathSearch>(c->graph);
        cached = c.get();
        m_cache.push_back(std::move(c));
    }
    const SearchGraph& sg = cached->graph;
    PathSearch& search = *cached->search;
    const auto& toGoal = search.distancesTo(out.goalNode);
    if (toGoal[out.startNode] == PathSearch::INF) {
        out.reachable = false;
        if (graph.nodes[out.startNode].component != graph.nodes[out.goalNode].component) {
            out.reason = "goal is not connected to the start: they lie in separate parts of the walkable space";
        } else {
            // The limits of the profile that bind, and the obstacles that break them.
            out.reason = explainUnreachable(graph, query.profile, out.startNode, out.goalNode);
            if (out.reason.empty()) out.reason = "no path the profile '" + query.profile.name + "' can walk";
        }
        out.timings.push_back({"candidates", nowSeconds() - t0});
        return out;
    }
    const std::vector<GraphPath> raw = candidatePaths(graph, sg, search, cfg, query, out, toGoal);
    out.timings.push_back({"candidates", nowSeconds() - t0});

    // 3. Choice: cost terms, weighted by the preference; near-duplicates dropped.
    t0 = nowSeconds();
    choosePaths(graph, sg, raw, cfg, query, out);
    out.chosen = 0;
    out.reachable = true;
    out.timings.push_back({"choice", nowSeconds() - t0});

    // 4. The trajectory along the chosen path.
    t0 = nowSeconds();
    TrajectoryConfig tc = cfg.trajectory;
    tc.bodyHalfWidth = query.profile.bodyHalfWidth;
    auto traj = optimiseTrajectory(ctx, tc, trajectoryWaypoints(graph, out), space);
    if (!traj) return traj.error();
    out.trajectory = std::move(traj).value();
    out.timings.push_back({"trajectory", nowSeconds() - t0});
    return out;
}

} // namespace host
