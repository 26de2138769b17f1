#pragma once
// The walk metrics as JSON, shared by `walkscan walk`/`run`/`demo` (metrics.json), `walkscan validate --json` and the
// viewer's export. Field names carry their units (_m, _s, _mm, _deg).

#include "walk/walk.h"

#include <nlohmann/json.hpp>

namespace host {

nlohmann::json walkMetricsJson(const WalkMetrics& m);

} // namespace host
