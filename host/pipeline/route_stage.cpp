// Route stage: the query, the macro level on the model's graph, and its files (paths.json, trajectory.csv).
#include "pipeline/pipeline.h"

#include <cstdio>

namespace host {

namespace fs = std::filesystem;

Result<RouteQuery> makeRouteQuery(const glm::dvec3& start, const glm::dvec3& goal, const std::string& profile,
                                  const std::string& preference) {
    auto p = loadProfile(profile);
    if (!p) return p.error();
    auto w = parsePreference(preference);
    if (!w) return w.error();
    return RouteQuery{start, goal, *p, *w};
}

Result<std::shared_ptr<const RouteResult>> runRouteStage(Context& ctx, const RouteConfig& cfg, const BuiltModel& model,
                                                         const RouteQuery& query) {
    auto graph = model.requireGraph();
    if (!graph) return graph.error();
    auto r = planRoute(ctx, cfg, *model.model, **graph, query);
    if (!r) return r.error();
    return std::shared_ptr<const RouteResult>(std::make_shared<RouteResult>(std::move(*r)));
}

nlohmann::json routeJson(const RouteResult& r, const NavGraph& graph, const glm::dvec3& origin) {
    nlohmann::json j;
    j["reachable"] = r.reachable;
    if (!r.reachable) j["reason"] = r.reason;
    j["start_on_floor"] = {r.startOnFloor.x + origin.x, r.startOnFloor.y + origin.y, r.startOnFloor.z + origin.z};
    j["goal_on_floor"] = {r.goalOnFloor.x + origin.x, r.goalOnFloor.y + origin.y, r.goalOnFloor.z + origin.z};
    j["paths"] = nlohmann::json::array();
    for (const auto& p : r.paths) {
        nlohmann::json pj;
        pj["length_m"] = p.terms.length;
        pj["cost"] = p.cost;
        pj["nodes"] = p.nodes;
        pj["edges"] = p.edges;
        pj["terms"] = {{"length_m", p.terms.length},   {"turns_rad", p.terms.turns},
                       {"narrow", p.terms.narrow},     {"stairs_m", p.terms.stairs},
                       {"barriers", p.terms.barriers}, {"narrowest_per_m", p.terms.narrowest}};
        pj["min_width_m"] = p.minWidth;
        pj["uses_stairs"] = p.usesStairs;
        pj["barriers"] = p.barriers;
        nlohmann::json pts = nlohmann::json::array();
        for (uint32_t n : p.nodes) {
            const glm::dvec3 q(graph.nodes[n].position);
            pts.push_back({q.x + origin.x, q.y + origin.y, q.z + origin.z});
        }
        pj["node_positions"] = pts;
        j["paths"].push_back(pj);
    }
    j["chosen"] = r.chosen;
    j["trajectory_points"] = r.trajectory.points.size();
    j["trajectory_length_m"] = r.trajectory.length;
    j["trajectory_min_clearance_m"] = r.reachable ? r.trajectory.minClearance : 0.0;
    nlohmann::json t;
    double total = 0;
    for (const auto& s : r.timings) {
        t[s.stage] = s.seconds;
        if (!s.isPhase()) total += s.seconds;
    }
    t["total"] = total;
    j["timings_s"] = t;
    return j;
}

std::string trajectoryCsv(const Trajectory& t, const glm::dvec3& o) {
    std::string s = "index,x,y,z,floor_z,clearance_m,promised_m,curvature_per_m\n";
    char buf[256];
    for (size_t i = 0; i < t.points.size(); ++i) {
        const auto p = t.points[i] + o;
        std::snprintf(buf, sizeof buf, "%zu,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f\n", i, p.x, p.y, p.z, t.floor[i].z + o.z,
                      t.clearance[i], t.promised[i], t.curvature[i]);
        s += buf;
    }
    return s;
}

Result<std::vector<std::string>> writeRouteFiles(const fs::path& dir, const RouteResult& route, const NavGraph& graph,
                                                 const glm::dvec3& origin) {
    std::vector<std::string> files;
    WS_TRY(writeText(dir / "paths.json", routeJson(route, graph, origin).dump(2) + "\n"));
    files.push_back("paths.json");
    if (route.reachable) {
        WS_TRY(writeText(dir / "trajectory.csv", trajectoryCsv(route.trajectory, origin)));
        files.push_back("trajectory.csv");
    }
    return files;
}

} // namespace host
