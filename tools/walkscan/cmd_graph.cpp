// walkscan graph: the navigation graph of a model folder: node and edge counts, connected components, barriers.
#include "cli.h"
#include "commands.h"

#include "navgraph/graph_io.h"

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
    std::cout << "  free area " << fixed(freeArea, 1) << " m2, " << fixed(freeArea > 0 ? 100 * covered / freeArea : 0, 1)
              << " % inside node cylinders; cell " << fixed(s["cell_size_m"], 3) << " m, step height "
              << fixed(s["step_height_m"], 3) << " m\n";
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
        if (b.contains("height_m")) std::cout << "height " << fixed(b["height_m"], 3) << " m";
        else if (b.contains("width_m")) std::cout << "width " << fixed(b["width_m"], 3) << " m";
        else std::cout << "slope " << fixed(b["slope_deg"], 1) << " deg";
        std::cout << " at " << fixed(p[0], 2) << ", " << fixed(p[1], 2) << ", " << fixed(p[2], 2) << "; "
                  << b["edges"] << " edges cross it\n";
    }
}

} // namespace

int cmdGraph(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "graph",
        "MODEL [--json]",
        "Summarise the navigation graph of a model folder: nodes, edges, connected components, barriers.",
        "Reads MODEL/graph.bin, written by 'walkscan model' (schema: docs/navgraph-format.md). Barriers are floor\n"
        "barriers and single steps (height), steps too high to climb (height), steep slopes (degrees) and narrow\n"
        "passages (width), each with its position in world coordinates and the number of edges that cross it.",
        {{"json", "", "print a JSON summary on stdout instead of text"}},
        1, 1};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    const std::filesystem::path dir = parsed->positional[0];
    if (!std::filesystem::is_directory(dir))
        return fail("graph", host::Error::badInput(dir.string() + ": not a model folder"));
    auto graph = host::loadNavGraph(dir);
    if (!graph) return fail("graph", graph.error());
    nlohmann::json summary = host::navGraphSummary(*graph);
    summary["model"] = dir.string();
    if (parsed->has("json")) {
        std::cout << summary.dump(2) << "\n";
        return EXIT_OK;
    }
    printSummary((dir / host::GRAPH_BIN_FILE).string(), summary);
    return EXIT_OK;
}

} // namespace cli
