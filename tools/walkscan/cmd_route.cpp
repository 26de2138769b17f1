// walkscan route: the macro level on a model folder.
#include "cli.h"
#include "commands.h"
#include "stages.h"

#include "core/parse.h"
#include "pipeline/pipeline.h"

#include <cstdio>
#include <filesystem>
#include <iostream>

namespace cli {

int cmdRoute(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "route",
        "MODEL --start X,Y,Z --goal X,Y,Z [--prefer P] [--profile NAME|FILE] [-o DIR] [--json]",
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
        1,
        1};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    const bool json = parsed->has("json");
    auto ctx = makeConsoleContext(json);
    auto query = routeQueryFromArgs(*parsed);
    if (!query) return fail("route", query.error());
    host::PipelineConfig cfg;
    if (auto n = parsed->get("candidates")) {
        auto v = host::parseInteger(*n, "--candidates", 1, 100);
        if (!v) return fail("route", v.error());
        cfg.route.maxCandidates = static_cast<size_t>(*v);
    }

    const std::filesystem::path dir = parsed->positional[0];
    double t0 = host::nowSeconds();
    auto model = host::loadModelFolder(dir);
    if (!model) return fail("route", model.error());
    auto graph = model->requireGraph();
    if (!graph) return fail("route", graph.error());
    ctx->addTiming("load", host::nowSeconds() - t0);

    auto routed = host::runRouteStage(*ctx, cfg.route, *model, *query);
    if (!routed) return fail("route", routed.error());
    const host::RouteResult* r = routed->get();
    for (const auto& t : r->timings) ctx->addTiming(t.stage, t.seconds);

    nlohmann::json j = host::routeJson(*r, **graph, model->model->origin);
    if (auto out = parsed->get("output")) {
        std::error_code ec;
        std::filesystem::create_directories(*out, ec);
        if (ec) return fail("route", host::Error::runtime("cannot create " + *out + ": " + ec.message()));
        auto written = host::writeRouteFiles(*out, *r, **graph, model->model->origin);
        if (!written) return fail("route", written.error());
    }
    if (json) std::cout << j.dump(2) << "\n";
    if (!r->reachable) {
        std::cerr << "walkscan route: goal unreachable for profile '" << query->profile.name << "': " << r->reason
                  << "\n";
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
