// walkscan route: the macro level on a model folder.
#include "cli.h"
#include "commands.h"
#include "stages.h"

#include "core/parse.h"
#include "model/model_io.h"
#include "navgraph/graph_io.h"
#include "route/route.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace cli {

namespace {

nlohmann::json routeJson(const host::RouteResult& r, const host::NavGraph& graph, const glm::dvec3& origin) {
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
        pj["terms"] = {{"length_m", p.terms.length}, {"turns_rad", p.terms.turns}, {"narrow", p.terms.narrow},
                       {"stairs_m", p.terms.stairs}, {"barriers", p.terms.barriers}, {"narrowest_per_m", p.terms.narrowest}};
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
        total += s.seconds;
    }
    t["total"] = total;
    j["timings_s"] = t;
    return j;
}

} // namespace

int cmdRoute(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "route", "MODEL --start X,Y,Z --goal X,Y,Z [--prefer P] [--profile NAME|FILE] [-o DIR] [--json]",
        "Find candidate paths from start to goal over the model's navigation graph, choose one, and smooth it into a "
        "pelvis trajectory.",
        "Coordinates are world metres (as in the scan). --prefer is shortest (default), fewest-turns, widest, "
        "avoid-stairs, or weights like length=1,turns=0.5,stairs=2. Built-in profiles: adult (default), elderly, "
        "wheelchair; or a JSON file. An unreachable goal prints the reason and exits 2.",
        {{"start", "X,Y,Z", "start, world metres"},
         {"goal", "X,Y,Z", "goal, world metres"},
         {"prefer", "P", "path preference (default shortest)"},
         {"profile", "NAME|FILE", "ability profile (default adult)"},
         {"candidates", "N", "candidate paths kept (default 6)"},
         {"output", "DIR", "write paths.json and trajectory.csv here", false, 'o'},
         {"json", "", "print a JSON summary on stdout"}},
        1, 1};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    const bool json = parsed->has("json");
    auto ctx = makeConsoleContext(json);
    auto query = routeQueryFromArgs(*parsed);
    if (!query) return fail("route", query.error());
    host::RouteConfig cfg;
    if (auto n = parsed->get("candidates")) {
        auto v = host::parseInteger(*n, "--candidates", 1, 100);
        if (!v) return fail("route", v.error());
        cfg.maxCandidates = static_cast<size_t>(*v);
    }

    const std::filesystem::path dir = parsed->positional[0];
    double t0 = host::nowSeconds();
    auto model = host::loadModel(dir);
    if (!model) return fail("route", model.error());
    auto graph = host::loadNavGraph(dir);
    if (!graph)
        return fail("route", graph.error().withContext("the model has no usable navigation graph (build it with "
                                                       "'walkscan model' or 'walkscan graph')"));
    ctx->addTiming("load", host::nowSeconds() - t0);

    auto r = host::planRoute(*ctx, cfg, *model, *graph, *query);
    if (!r) return fail("route", r.error());
    for (const auto& t : r->timings) ctx->addTiming(t.stage, t.seconds);

    nlohmann::json j = routeJson(*r, *graph, model->origin);
    if (auto out = parsed->get("output")) {
        std::error_code ec;
        std::filesystem::create_directories(*out, ec);
        if (ec) return fail("route", host::Error::runtime("cannot create " + *out + ": " + ec.message()));
        std::ofstream(std::filesystem::path(*out) / "paths.json") << j.dump(2) << "\n";
        if (r->reachable) {
            auto st = writeText(std::filesystem::path(*out) / "trajectory.csv", trajectoryCsv(r->trajectory, model->origin));
            if (!st) return fail("route", st.error());
        }
    }
    if (json) std::cout << j.dump(2) << "\n";
    if (!r->reachable) {
        std::cerr << "walkscan route: goal unreachable for profile '" << query->profile.name << "': " << r->reason << "\n";
        return EXIT_USAGE;
    }
    if (!json) {
        const auto& c = r->paths[0];
        std::printf("chosen path: %.2f m, cost %.3f, %zu nodes, narrowest %.2f m%s; %zu alternatives\n", c.terms.length,
                    c.cost, c.nodes.size(), c.minWidth, c.usesStairs ? ", uses stairs" : "", r->paths.size() - 1);
        std::printf("trajectory: %zu points, %.2f m, min clearance %.2f m\n", r->trajectory.points.size(),
                    r->trajectory.length, r->trajectory.minClearance);
        std::cerr << timingTable(ctx->timings(), "route timings");
    }
    return EXIT_OK;
}

} // namespace cli
