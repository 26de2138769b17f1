#include "walk/metrics_json.h"

#include <cmath>

namespace host {

nlohmann::json walkMetricsJson(const WalkMetrics& m) {
    nlohmann::json j;
    j["steps"] = m.steps;
    j["frames"] = m.frames;
    j["path_length_m"] = m.pathLength;
    j["duration_s"] = m.duration;
    j["step_lengths_m"] = m.stepLengths;
    j["cadence_steps_per_min"] = m.cadence;
    j["speed_m_per_s"] = m.speed;
    j["foot_slip_mm"] = m.footSlipMm;
    j["sole_point_slip_mm"] = m.solePointSlipMm;
    j["penetration_mm"] = m.penetrationMm;
    j["float_mm"] = m.floatMm;
    j["unsupported_steps"] = m.unsupportedSteps;
    j["unsupported_float_mm"] = m.unsupportedFloatMm;
    j["unreported_unsupported_steps"] = m.unreportedUnsupportedSteps;
    j["min_swing_clearance_mm"] = m.minSwingClearanceMm;
    j["min_foot_separation_m"] = m.minFootSeparation;
    j["max_yaw_rate_deg_per_frame"] = m.maxYawRateDegPerFrame;
    j["step_compute_s"] = {{"mean", m.meanStepSeconds}, {"max", m.maxStepSeconds}};
    j["fallbacks"] = m.fallbacks;
    nlohmann::json jd = nlohmann::json::object();
    for (const auto& d : m.jointDifferences) jd[d.dof] = {{"max_deg", d.maxDeg}, {"rms_deg", d.rmsDeg}};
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
             {"riser_m", s.riser},
             {"slope_deg", s.slopeDeg},
             {"length_m", s.length},
             {"turn_deg", s.turn * DEG},
             {"ik_residual_m", s.ikResidual},
             {"clearance_lift_m", s.clearanceLift},
             {"min_clearance_mm", s.minClearance * 1000},
             {"slip_mm", s.slipMm},
             {"penetration_mm", s.penetrationMm},
             {"float_mm", s.floatMm},
             {"unsupported", s.unsupported},
             {"unsupported_float_mm",
              std::isnan(s.unsupportedFloatMm) ? nlohmann::json(nullptr) : nlohmann::json(s.unsupportedFloatMm)},
             {"unsupported_reason", s.unsupported ? nlohmann::json(s.unsupportedReason) : nlohmann::json(nullptr)},
             {"compute_s", s.computeSeconds},
             {"fallback", s.fallback}});
    return steps;
}

} // namespace host
