#include "walk/metrics_json.h"

#include <cmath>

namespace host {

namespace {
/// A figure as JSON: null where it is not finite (not measured). NaN is no JSON number; the object is read in memory
/// too (the report), where a NaN left in it would print as "nan".
nlohmann::json figure(double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
} // namespace

nlohmann::json walkMetricsJson(const WalkMetrics& m) {
    nlohmann::json j;
    j["steps"] = m.steps;
    j["frames"] = m.frames;
    j["path_length_m"] = figure(m.pathLength);
    j["duration_s"] = figure(m.duration);
    nlohmann::json lengths = nlohmann::json::array();
    for (const double v : m.stepLengths) lengths.push_back(figure(v));
    j["step_lengths_m"] = lengths;
    j["cadence_steps_per_min"] = figure(m.cadence);
    j["speed_m_per_s"] = figure(m.speed);
    j["foot_slip_mm"] = figure(m.footSlipMm);
    j["sole_point_slip_mm"] = figure(m.solePointSlipMm);
    j["penetration_mm"] = figure(m.penetrationMm);
    j["float_mm"] = figure(m.floatMm);
    j["unsupported_steps"] = m.unsupportedSteps;
    j["unsupported_float_mm"] = figure(m.unsupportedFloatMm);
    j["unsupported_float_unmeasured_steps"] = m.unmeasuredUnsupportedSteps;
    j["unreported_unsupported_steps"] = m.unreportedUnsupportedSteps;
    j["min_swing_clearance_mm"] = figure(m.minSwingClearanceMm);
    j["min_foot_separation_m"] = figure(m.minFootSeparation);
    j["max_yaw_rate_deg_per_frame"] = figure(m.maxYawRateDegPerFrame);
    j["step_compute_s"] = {{"mean", figure(m.meanStepSeconds)}, {"max", figure(m.maxStepSeconds)}};
    j["fallbacks"] = m.fallbacks;
    nlohmann::json jd = nlohmann::json::object();
    for (const auto& d : m.jointDifferences) jd[d.dof] = {{"max_deg", figure(d.maxDeg)}, {"rms_deg", figure(d.rmsDeg)}};
    j["joint_differences_to_clip"] = jd;
    return j;
}

nlohmann::json walkStepsJson(const WalkResult& w) {
    constexpr double DEG = 180.0 / 3.14159265358979323846;
    nlohmann::json steps = nlohmann::json::array();
    for (const auto& s : w.steps)
        steps.push_back(
            {{"index", s.index},
             {"leading", s.leading == Side::Left ? "left" : "right"},
             {"mode", stepModeName(s.mode)},
             {"riser_m", figure(s.riser)},
             {"slope_deg", figure(s.slopeDeg)},
             {"length_m", figure(s.length)},
             {"turn_deg", figure(s.turn * DEG)},
             {"ik_residual_m", figure(s.ikResidual)},
             {"clearance_lift_m", figure(s.clearanceLift)},
             {"min_clearance_mm", figure(s.minClearance * 1000)},
             {"slip_mm", figure(s.slipMm)},
             {"penetration_mm", figure(s.penetrationMm)},
             {"float_mm", figure(s.floatMm)},
             {"unsupported", s.unsupported},
             {"unsupported_float_mm", figure(s.unsupportedFloatMm)},
             {"unsupported_reason", s.unsupported ? nlohmann::json(s.unsupportedReason) : nlohmann::json(nullptr)},
             {"compute_s", figure(s.computeSeconds)},
             {"fallback", s.fallback}});
    return steps;
}

} // namespace host
