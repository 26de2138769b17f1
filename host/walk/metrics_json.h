#pragma once
// The walk metrics as JSON, shared by `walkscan walk`/`run`/`demo` (metrics.json), `walkscan validate --json` and the
// viewer's export. Field names carry their units (_m, _s, _mm, _deg).

#include "walk/walk.h"

#include <nlohmann/json.hpp>

namespace host {

nlohmann::json walkMetricsJson(const WalkMetrics& m);
/// One object per step (metrics.json `per_step`): index, leading foot, mode (level, stairs_up, stairs_down, ramp_up,
/// ramp_down), riser_m, slope_deg, length, turn, IK residual, clearance, compute time and fallback. Every figure that
/// is not finite (not measured) is null, never NaN.
nlohmann::json walkStepsJson(const WalkResult& w);

} // namespace host
