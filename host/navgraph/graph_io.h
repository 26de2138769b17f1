#pragma once
// The navigation graph on disk, inside the model folder: graph.bin (compact, what loadNavGraph reads) and graph.json
// (the same content for people and other tools). The schema is documented in docs/navgraph-format.md. Both carry a
// format version; a file of another version is refused with a BadInput error that names the file and both versions.

#include "core/result.h"
#include "navgraph/navgraph.h"

#include <nlohmann/json.hpp>

#include <filesystem>

namespace host {

inline constexpr const char* GRAPH_BIN_FILE = "graph.bin";
inline constexpr const char* GRAPH_JSON_FILE = "graph.json";

/// Writes graph.bin and graph.json into the model folder `dir` (created if missing), stamped with `modelId` (the
/// content id of the model it belongs to; empty: graph.modelId).
Status saveNavGraph(const NavGraph& graph, const std::filesystem::path& dir, const std::string& modelId = {});
/// Writes the model folder whole with its graph (none: a model without a graph), see saveModel.
Status saveModelWithGraph(const EnvironmentModel& model, const NavGraph* graph, const std::filesystem::path& dir,
                          const nlohmann::json& extra = {});
/// Reads dir/graph.bin. Errors name the file: missing, truncated, another format or version, a value out of range
/// (not finite, a negative radius, a node outside ±100 km or outside the model's bounds), or a graph built on
/// another model than dir/model.json's (content ids differ).
Result<NavGraph> loadNavGraph(const std::filesystem::path& dir);
/// Reads dir/graph.json (the same graph as graph.bin).
Result<NavGraph> loadNavGraphJson(const std::filesystem::path& dir);

/// The JSON form of a graph, and back. fromJson errors name `what` (the file) and the field at fault.
nlohmann::json navGraphToJson(const NavGraph& graph);
Result<NavGraph> navGraphFromJson(const nlohmann::json& j, const std::string& what);

/// Summary for the CLI: counts, components (largest first), barriers by kind.
nlohmann::json navGraphSummary(const NavGraph& graph);

} // namespace host
