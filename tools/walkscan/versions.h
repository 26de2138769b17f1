#pragma once
// Versions of walkscan and the libraries it was built against, for `walkscan info` and the outputs' metadata.
#include <nlohmann/json.hpp>

namespace cli {
nlohmann::json libraryVersions();
}
