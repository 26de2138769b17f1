// walkscan graph: the navigation graph of a model folder: node and edge counts, connected components, barriers.
#include "cli.h"
#include "commands.h"

#include "navgraph/graph_io.h"
#include "pipeline/pipeline.h"

#include <cstdio>
#include <iostream>

namespace cli {

namespace {

std::string fixed(double v, int decimals) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return buf;
}

void printSummary(const std::string& where, const nlohmann::json& s) {
    std::cout << "navigation graph: " << where << "\n";
    const auto& comps = s["components"];
    std::cout << "  nodes " << s["nodes"] << ", edges " << s["edges"] << " (" << s["stair_edges"] << " on stairs), "
              << comps["count"] << " connected component" << (comps["count"] == 1 ? "" : "s");
    if (!comps["node_counts"].empty()) std::cout << " (largest " << comps["node_counts"][0] << " nodes)";
    std::cout << "\n";
    const double freeArea = s["free_area_m2"], covered = s["covered_area_m2"];
    std::cout << "  free area " << fixed(freeArea, 1) << " m2, "
              << fixed(freeArea > 0 ? 100 * covered / freeArea : 0, 1) << " % inside node cylinders; cell "
              << fixed(s["cell_size_m"], 3) << " m, step height " << fixed(s["step_height_m"], 3) << " m\n";
    const auto& bars = s["barriers"];
    std::cout << "  barriers " << bars["count"];
    std::string sep = ": ";
    for (auto& [kind, count] : bars["by_kind"].items()) {
        std::cout << sep << count << " " << kind;
        sep = ", ";
    }
    std::cout << "\n";
    for (const auto& b : bars["list"]) {
        const auto& p = b["position_world"];
        std::cout << "    " << b["kind"].get<std::string>() << " ";
        if (b.contains("height_m"))
            std::cout << "height " << fixed(b["height_m"], 3) << " m";
        else if (b.contains("width_m"))
            std::cout << "width " << fixed(b["width_m"], 3) << " m";
        else
            std::cout << "slope " << fixed(b["slope_deg"], 1) << " deg";
        std::cout << " at " << fixed(p[0], 2) << ", " << fixed(p[1], 2) << ", " << fixed(p[2], 2) << "; " << b["edges"]
                  << " edges cross it\n";
    }
}

} // namespace

int cmdGraph(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "graph",
        "MODEL [--rebuild] [--step-height M] [--body-height M] [--min-width M] [--max-slope DEG] [--json]",
        "Summarise the navigation graph of a model folder: nodes, edges, connected components, barriers.",
        "Reads MODEL/graph.bin, written by 'walkscan model' (schema: docs/navgraph-format.md). When the folder has no\n"
        "graph, or with --rebuild or any build option, builds the graph from the model and writes graph.bin and\n"
        "graph.json. Barriers are floor barriers and single steps (height), steps too high to climb (height), steep\n"
        "slopes (degrees) and narrow passages (width), each with its position in world coordinates and the number of\n"
        "edges that cross it.",
        {{"rebuild", "", "build the graph again from the model even if the folder has one"},
         {"step-height", "M", "walkable step height, > 0 and below the body height (default 0.2)"},
         {"body-height", "M", "clear height a person needs above the floor (default 1.8)"},
         {"min-width", "M", "passages narrower than this are barriers (default 0.8)"},
         {"max-slope", "DEG", "slopes steeper than this are barriers (default 6)"},
         {"json", "", "print a JSON summary on stdout instead of text"},
         {"verbose", "", "more log lines on stderr"}},
        1,
        1};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    const bool json = parsed->has("json");
    const std::filesystem::path dir = parsed->positional[0];
    if (!std::filesystem::is_directory(dir))
        return fail("graph", host::Error::badInput(dir.string() + ": not a model folder"));

    host::NavGraphConfig cfg;
    auto step = parsed->number("step-height", cfg.stepHeight);
    auto body = parsed->number("body-height", cfg.bodyHeight);
    auto width = parsed->number("min-width", cfg.minPassageWidth);
    auto slope = parsed->number("max-slope", cfg.slopeLimit * 180.0 / 3.14159265358979323846);
    for (auto* r : {&step, &body, &width, &slope})
        if (!r->ok()) return fail("graph", r->error());
    cfg.stepHeight = *step;
    cfg.bodyHeight = *body;
    cfg.minPassageWidth = *width;
    cfg.slopeLimit = *slope * 3.14159265358979323846 / 180.0;
    bool build = parsed->has("rebuild") || !std::filesystem::exists(dir / host::GRAPH_BIN_FILE);
    for (const char* o : {"step-height", "body-height", "min-width", "max-slope"}) build = build || parsed->has(o);

    auto ctx = makeConsoleContext(json, parsed->has("verbose"));
    std::shared_ptr<const host::NavGraph> graph;
    if (build) {
        auto model = host::loadModelFolder(dir, false);
        if (!model) return fail("graph", model.error());
        auto g = host::runGraphStage(*ctx, cfg, *model->model);
        if (!g) return fail("graph", g.error());
        graph = *g;
        host::ScopedTimer t(*ctx, "write");
        auto saved = host::writeGraphFiles(*graph, dir);
        if (!saved) return fail("graph", saved.error());
    } else {
        auto g = host::loadGraphFiles(dir);
        if (!g) return fail("graph", g.error().withContext("(rebuild it with --rebuild)"));
        graph = *g;
    }
    nlohmann::json summary = host::navGraphSummary(*graph);
    summary["model"] = dir.string();
    summary["built"] = build;
    if (build) {
        nlohmann::json timings = nlohmann::json::object();
        for (const auto& t : ctx->timings()) timings[t.stage] = t.seconds;
        for (const auto& t : graph->buildTimings) timings["graph." + t.stage] = t.seconds;
        summary["timings_s"] = timings;
    }
    if (json) {
        std::cout << summary.dump(2) << "\n";
        return EXIT_OK;
    }
    printSummary((dir / host::GRAPH_BIN_FILE).string(), summary);
    if (build) std::cout << timingTable(graph->buildTimings, "graph build steps") << std::flush;
    return EXIT_OK;
}

} // namespace cli
