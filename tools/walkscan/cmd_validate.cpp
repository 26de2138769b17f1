// walkscan validate: the micro level on flat ground against a target clip
// (joint-angle errors after phase normalisation), optionally writing the DHM's
// motion and the target retargeted onto the DHM as BVH.
#include "cli.h"
#include "commands.h"
#include "walk/metrics_json.h"

#include "gait/export.h"
#include "walk/validate.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

namespace cli {

namespace {

// The command's options as the validation's config; BadInput for an unknown interpolation.
host::Result<host::ValidateConfig> validateConfig(const ParsedArgs& parsed, const std::string& mode) {
    host::ValidateConfig cfg;
    cfg.targetClearance = !parsed.has("walk-clearance");
    if (parsed.has("twist") && parsed.has("no-twist"))
        return host::Error::badInput("--twist and --no-twist exclude each other");
    if (parsed.has("twist")) cfg.walk.stanceFootTwist = true;
    if (parsed.has("no-twist")) cfg.walk.stanceFootTwist = false;
    cfg.walk.exactStride = parsed.has("exact-stride");
    if (parsed.has("no-heel-settle")) cfg.heelSettle = false;
    if (parsed.has("stride-heading") && parsed.has("no-stride-heading"))
        return host::Error::badInput("--stride-heading and --no-stride-heading exclude each other");
    if (parsed.has("stride-heading")) cfg.gait.strideHeading = true;
    if (parsed.has("no-stride-heading")) cfg.gait.strideHeading = false;
    if (mode == "keyframes")
        cfg.walk.interpolation = host::WalkInterpolation::KeyFrames;
    else if (mode != "displacement")
        return host::Error::badInput("--interpolation must be displacement or keyframes, not '" + mode + "'");
    return cfg;
}

// -o DIR: the DHM's motion and the target retargeted onto the DHM.
host::Status writeValidateFiles(const std::string& dir, const host::ValidationResult& r,
                                const host::GaitReference& target) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return host::Error::runtime(dir + ": cannot create folder: " + ec.message());
    WS_TRY(host::writeMotionBvh(std::filesystem::path(dir) / "motion.bvh", r.walk.motion));
    host::DhmMotion t = target.motion;
    t.name = "target";
    return host::writeMotionBvh(std::filesystem::path(dir) / "target.bvh", t);
}

nlohmann::json finiteOrNull(double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

// The gait lab's comparison: both walks normalised by their own detected events, the replay baseline beside it.
void addEventComparison(nlohmann::json& j, const host::EventValidation& ev) {
    auto summaryJson = [](const host::JointSummary& m) {
        return nlohmann::json{{"hip_max_deg", m.hipMaxDeg},         {"hip_rms_deg", m.hipRmsDeg},
                              {"knee_max_deg", m.kneeMaxDeg},       {"knee_rms_deg", m.kneeRmsDeg},
                              {"ankle_max_deg", m.ankleMaxDeg},     {"ankle_rms_deg", m.ankleRmsDeg},
                              {"mean_leg_rms_deg", m.meanLegRmsDeg}};
    };
    nlohmann::json dhmErr = nlohmann::json::object(), repErr = nlohmann::json::object(),
                   diffErr = nlohmann::json::object();
    for (size_t i = 0; i < ev.errors.size() && i < ev.replayErrors.size(); ++i) {
        const auto &d = ev.errors[i], &p = ev.replayErrors[i];
        dhmErr[d.dof] = {{"max_deg", d.maxDeg}, {"rms_deg", d.rmsDeg}};
        repErr[p.dof] = {{"max_deg", p.maxDeg}, {"rms_deg", p.rmsDeg}};
        diffErr[d.dof] = {{"max_deg", d.maxDeg - p.maxDeg}, {"rms_deg", d.rmsDeg - p.rmsDeg}};
    }
    nlohmann::json offsets = nlohmann::json::object();
    for (const host::EventOffset& o : ev.offsets) {
        const std::string key =
            std::string(o.kind == host::GaitEventKind::InitialContact ? "heel_strike_" : "toe_off_") +
            (o.foot == host::Side::Left ? "left" : "right");
        offsets[key] = {
            {"matched", o.matched}, {"mean_ms", finiteOrNull(o.meanMs)}, {"max_abs_ms", finiteOrNull(o.maxAbsMs)}};
    }
    const host::JointSummary &a = ev.summary, &b = ev.replaySummary;
    j["by_events"] = {{"summary", summaryJson(a)},
                      {"errors", dhmErr},
                      {"event_offsets_ms", offsets},
                      {"max_event_offset_ms", ev.maxAbsOffsetMs},
                      {"target_frame_ms", ev.targetFrameMs},
                      {"dhm_stride_m", ev.dhmStride},
                      {"dhm_cadence_steps_per_min", ev.dhmCadence}};
    j["replay"] = {
        {"summary", summaryJson(b)}, {"errors", repErr}, {"toe_off_offset_ms", finiteOrNull(ev.replayToeOffMs)}};
    j["dhm_minus_replay"] = {{"summary",
                              {{"hip_max_deg", a.hipMaxDeg - b.hipMaxDeg},
                               {"hip_rms_deg", a.hipRmsDeg - b.hipRmsDeg},
                               {"knee_max_deg", a.kneeMaxDeg - b.kneeMaxDeg},
                               {"knee_rms_deg", a.kneeRmsDeg - b.kneeRmsDeg},
                               {"ankle_max_deg", a.ankleMaxDeg - b.ankleMaxDeg},
                               {"ankle_rms_deg", a.ankleRmsDeg - b.ankleRmsDeg},
                               {"mean_leg_rms_deg", a.meanLegRmsDeg - b.meanLegRmsDeg}}},
                             {"errors", diffErr}};
}

// What --json prints.
nlohmann::json validateJson(const std::string& reference, const std::string& target, const std::string& mode,
                            const host::ValidationResult& r) {
    nlohmann::json j;
    j["reference"] = reference;
    j["target"] = target;
    j["interpolation"] = mode;
    j["target_walk"] = {{"stride_m", r.targetStride},
                        {"cadence_steps_per_min", r.targetCadence},
                        {"speed_m_per_s", r.targetSpeed},
                        {"heading_change_deg", r.targetHeadingChange * 180 / 3.14159265358979}};
    // How far the target's stance feet move over its floor per step: the planted DHM feet do not.
    j["target_walk"]["stance_foot_travel_m"] = {{"heel_slide", finiteOrNull(r.targetFootTravel.heelSlide)},
                                                {"forefoot", finiteOrNull(r.targetFootTravel.forefoot)}};
    j["dhm_walk"] = {{"stride_m", r.dhmStride},
                     {"cadence_steps_per_min", r.dhmCadence},
                     {"speed_m_per_s", r.dhmSpeed},
                     {"heading_change_deg", r.dhmHeadingChange * 180 / 3.14159265358979}};
    j["summary"] = {{"hip_max_deg", r.hipMaxDeg},   {"hip_rms_deg", r.hipRmsDeg},     {"knee_max_deg", r.kneeMaxDeg},
                    {"knee_rms_deg", r.kneeRmsDeg}, {"ankle_max_deg", r.ankleMaxDeg}, {"ankle_rms_deg", r.ankleRmsDeg}};
    nlohmann::json je = nlohmann::json::object();
    for (const auto& e : r.errors) je[e.dof] = {{"max_deg", e.maxDeg}, {"rms_deg", e.rmsDeg}};
    j["errors"] = je;
    addEventComparison(j, r.byEvents);
    j["clearance"] = {{"target_min_mm", std::isfinite(r.targetMinClearance) ? nlohmann::json(r.targetMinClearance * 1e3)
                                                                            : nlohmann::json(nullptr)},
                      {"walk_min_mm", r.walkMinClearance * 1e3}};
    j["metrics"] = host::walkMetricsJson(r.walk.metrics);
    j["reached_goal"] = r.walk.reachedGoal;
    return j;
}

// What the command prints without --json.
void printValidation(const host::ValidationResult& r) {
    const host::EventValidation& ev = r.byEvents;
    std::printf("target: stride %.3f m, cadence %.1f steps/min, speed %.3f m/s, "
                "heading change %.1f deg\n",
                r.targetStride, r.targetCadence, r.targetSpeed, r.targetHeadingChange * 180 / 3.14159265358979);
    std::printf("target's stance feet over its floor, per step: heel slide %.1f cm after contact, forefoot %.1f cm "
                "from mid-stance to toe-off (planted DHM feet do neither)\n",
                r.targetFootTravel.heelSlide * 100, r.targetFootTravel.forefoot * 100);
    std::printf("DHM:    stride %.3f m, cadence %.1f steps/min, speed %.3f m/s, "
                "heading change %.1f deg, %d steps\n",
                r.dhmStride, r.dhmCadence, r.dhmSpeed, r.dhmHeadingChange * 180 / 3.14159265358979,
                r.walk.metrics.steps);
    std::printf("joint-angle error, each walk normalised by its own detected heel strikes (deg); replay: the "
                "reference's own curves against the target's:\n  %-30s %8s %8s %10s %10s %12s\n",
                "dof", "DHM max", "DHM rms", "replay max", "replay rms", "DHM-replay rms");
    for (size_t i = 0; i < ev.errors.size() && i < ev.replayErrors.size(); ++i) {
        const auto &d = ev.errors[i], &p = ev.replayErrors[i];
        std::printf("  %-30s %8.2f %8.2f %10.2f %10.2f %+12.2f\n", d.dof.c_str(), d.maxDeg, d.rmsDeg, p.maxDeg,
                    p.rmsDeg, d.rmsDeg - p.rmsDeg);
    }
    for (const auto* m : {&ev.summary, &ev.replaySummary})
        std::printf("%s hip max %.2f rms %.2f, knee max %.2f rms %.2f, ankle max %.2f rms %.2f, mean leg rms %.2f\n",
                    m == &ev.summary ? "summary, DHM:   " : "summary, replay:", m->hipMaxDeg, m->hipRmsDeg,
                    m->kneeMaxDeg, m->kneeRmsDeg, m->ankleMaxDeg, m->ankleRmsDeg, m->meanLegRmsDeg);
    std::printf("DHM minus replay: mean leg rms %+.2f deg (negative: the adaptation helped)\n",
                ev.summary.meanLegRmsDeg - ev.replaySummary.meanLegRmsDeg);
    std::printf("event timing, DHM against target (ms, + later; the target's frame is %.1f ms):\n", ev.targetFrameMs);
    for (const host::EventOffset& o : ev.offsets)
        std::printf("  %-12s %-5s  mean %+7.1f  max |%5.1f|  (%d events)\n",
                    o.kind == host::GaitEventKind::InitialContact ? "heel strike" : "toe-off",
                    o.foot == host::Side::Left ? "left" : "right", o.meanMs, o.maxAbsMs, o.matched);
    std::printf("DHM stride from its detected heel strikes: %.3f m (target %.3f m, %+.1f %%)\n", ev.dhmStride,
                r.targetStride, 100 * (ev.dhmStride / r.targetStride - 1));
    std::printf("by the DHM's synthesised step phase (deg):\n  %-30s %8s %8s\n", "dof", "max", "rms");
    for (const auto& e : r.errors) std::printf("  %-30s %8.2f %8.2f\n", e.dof.c_str(), e.maxDeg, e.rmsDeg);
    std::printf("summary by step phase: hip max %.2f rms %.2f, knee max %.2f rms %.2f, ankle "
                "max %.2f rms %.2f\n",
                r.hipMaxDeg, r.hipRmsDeg, r.kneeMaxDeg, r.kneeRmsDeg, r.ankleMaxDeg, r.ankleRmsDeg);
    const auto& m = r.walk.metrics;
    std::printf("feet: slip %.2f mm at the loaded contact point (any sole point %.2f mm), penetration %.2f mm, float "
                "%.2f mm, min swing clearance %.1f mm\n",
                m.footSlipMm, m.solePointSlipMm, m.penetrationMm, m.floatMm, m.minSwingClearanceMm);
    std::printf("swing clearance kept: %.1f mm (the target's own: %.1f mm)\n", r.walkMinClearance * 1e3,
                r.targetMinClearance * 1e3);
    std::printf("compute: %.3f ms per step (max %.3f)\n", m.meanStepSeconds * 1e3, m.maxStepSeconds * 1e3);
}

} // namespace

int cmdValidate(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "validate",
        "--reference CLIP --target CLIP [--interpolation displacement|keyframes] "
        "[--walk-clearance] [--twist | --no-twist] [--exact-stride] [--stride-heading | --no-stride-heading] "
        "[--no-heel-settle] [--json] "
        "[-o DIR]",
        "Walk the target clip's walk on flat ground with only the reference clip "
        "and report joint-angle errors.",
        "The DHM (the target's body) follows the target's pelvis path with the "
        "target's stride and cadence over a "
        "generated flat plane of walk points; its synthesis uses only the "
        "reference clip's phase curves and "
        "key-frames. Errors are per joint, max and RMS in degrees, after phase "
        "normalisation of both walks. "
        "The DHM's walk is then analysed as the target clip is (heel strikes and toe-offs from the foot "
        "kinematics, one method for both): both normalised by their own events, the errors sit beside the replay "
        "baseline (the reference clip's own curves against the target's) and their difference, with each event's "
        "timing offset in ms. "
        "Reference equal to target is the method paper's evaluation. -o writes "
        "motion.bvh (the DHM) and target.bvh "
        "(the target retargeted onto the DHM), both openable in Blender.",
        {{"reference", "CLIP", "reference clip (.bvh or .c3d)"},
         {"target", "CLIP", "target clip (.bvh or .c3d)"},
         {"interpolation", "MODE", "displacement (default) or keyframes (the method's own spline)"},
         {"walk-clearance", "", "keep the walk's 11 mm swing clearance even where the target's own foot passes lower"},
         {"twist", "",
          "let the flat stance foot twist on the floor about its loaded contact point as the clip's foot turns (the "
          "default)"},
         {"no-twist", "", "hold the flat stance foot's yaw; the stance hip's rotation takes the clip's turn"},
         {"exact-stride", "", "land each footprint half the target's stride ahead (not where the key-frame puts it)"},
         {"stride-heading", "",
          "take each step's heading (the clips' and the DHM's) from the pelvis's travel over the stride centred on it "
          "(the default)"},
         {"no-stride-heading", "",
          "take each step's heading from the pelvis's direction at mid-step (the walk's default)"},
         {"no-heel-settle", "",
          "land each level footprint where the reference's posture at contact holds the heel (the walk's default), "
          "not where the clip's heel comes to rest"},
         {"json", "", "print JSON instead of text"},
         {"output", "DIR", "write motion.bvh and target.bvh here", false, 'o'}},
        0,
        0};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    const bool isJson = parsed->has("json");
    if (!parsed->has("reference") || !parsed->has("target"))
        return fail("validate", host::Error::badInput("--reference and --target are required"));
    const std::string mode = parsed->getOr("interpolation", "displacement");
    auto cfg = validateConfig(*parsed, mode);
    if (!cfg) return fail("validate", cfg.error());
    auto ctx = makeConsoleContext(isJson);
    auto ref = host::gaitFromClipFile(*ctx, *parsed->get("reference"), cfg->gait);
    if (!ref) return fail("validate", ref.error());
    auto target = host::gaitFromClipFile(*ctx, *parsed->get("target"), cfg->gait);
    if (!target) return fail("validate", target.error());
    auto r = host::validateWalk(*ctx, *cfg, *ref, *target);
    if (!r) return fail("validate", r.error());

    if (auto dir = parsed->get("output"))
        if (auto s = writeValidateFiles(*dir, *r, *target); !s) return fail("validate", s.error());

    if (isJson) {
        std::cout << validateJson(*parsed->get("reference"), *parsed->get("target"), mode, *r).dump(2) << "\n";
        return EXIT_OK;
    }
    printValidation(*r);
    return EXIT_OK;
}

} // namespace cli
