#pragma once
// The walk metrics as JSON, shared by `walkscan walk` (metrics.json) and `walkscan validate --json`.

#include "walk/walk.h"

#include <nlohmann/json.hpp>

namespace cli {

/// Field names carry their units (_m, _s, _mm, _deg).
nlohmann::json walkMetricsJson(const host::WalkMetrics& m);

} // namespace cli
