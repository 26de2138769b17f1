// walkscan walk: the macro level (route) and the micro level (step-by-step synthesis) on a model folder.
#include "cli.h"
#include "commands.h"
#include "stages.h"

#include "core/parse.h"
#include "pipeline/pipeline.h"
#include "walk/stair_peaks.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>

namespace cli {

namespace fs = std::filesystem;

int cmdWalk(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "walk",
        "MODEL --subject ID|FILE --start X,Y,Z --goal X,Y,Z [--stride M] [--profile NAME|FILE] [--prefer P] -o DIR "
        "[--twist | --no-twist] [--stride-heading | --no-stride-heading] [--heel-settle] [--json]",
        "Walk a digital human from start to goal through a model folder: route, then step-by-step gait synthesis.",
        "The subject is a clip file (.bvh, .c3d: its gait is the reference and its body the DHM's), 'builtin' (the "
        "project's reference gait), or an id from --subjects DIR (a gait database). The route follows the ability "
        "profile and the preference (as in 'walkscan route'); the DHM then walks the route's pelvis trajectory over "
        "the model's walk points. Writes motion.bvh, joint_angles.csv, footprints.csv, trajectory.csv and "
        "metrics.json to DIR; coordinates are world metres. An unreachable goal prints the reason and exits 2.",
        {{"subject", "ID|FILE", "reference clip file, 'builtin', or an id from --subjects"},
         {"subjects", "DIR", "gait database folder for subject ids"},
         {"start", "X,Y,Z", "start, world metres"},
         {"goal", "X,Y,Z", "goal, world metres"},
         {"stride", "M", "stride length in metres, (0, 2] (default: the subject's)"},
         {"profile", "NAME|FILE", "ability profile (default adult)"},
         {"prefer", "P", "path preference (default shortest)"},
         {"output", "DIR", "write the walk's files here", false, 'o'},
         {"twist", "",
          "let the flat stance foot twist on the floor about its loaded contact point as the clip's foot turns (the "
          "default)"},
         {"no-twist", "", "hold the flat stance foot's yaw; the stance hip's rotation takes the clip's turn"},
         {"stride-heading", "", "take each step's heading from the pelvis's travel over the stride centred on it"},
         {"no-stride-heading", "", "take each step's heading from the pelvis's direction at mid-step (the default)"},
         {"heel-settle", "",
          "land each level footprint where the clip's heel comes to rest, not where its posture at contact holds it "
          "(as 'walkscan validate' does by default)"},
         {"json", "", "print metrics.json on stdout"}},
        1,
        1};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    const bool json = parsed->has("json");
    auto ctx = makeConsoleContext(json);
    auto query = routeQueryFromArgs(*parsed);
    if (!query) return fail("walk", query.error());
    if (!parsed->has("output")) return fail("walk", host::Error::badInput("-o DIR is required"));
    if (parsed->has("twist") && parsed->has("no-twist"))
        return fail("walk", host::Error::badInput("--twist and --no-twist exclude each other"));

    double stride = 0;
    if (parsed->has("stride")) {
        auto s = parsed->number("stride", 0);
        if (!s) return fail("walk", s.error());
        if (!(*s > 0 && *s <= 2.0))
            return fail("walk", host::Error::badInput("--stride " + *parsed->get("stride") + " m is outside (0, 2] m"));
        stride = *s;
    }

    // 1. The subject, 2. the model folder and its graph, 3. route and walk (files written as they come).
    std::optional<fs::path> subjectsDir;
    if (auto d = parsed->get("subjects")) subjectsDir = *d;
    host::GaitConfig gait;
    if (parsed->has("stride-heading") && parsed->has("no-stride-heading"))
        return fail("walk", host::Error::badInput("--stride-heading and --no-stride-heading exclude each other"));
    if (parsed->has("stride-heading")) gait.strideHeading = true;
    if (parsed->has("no-stride-heading")) gait.strideHeading = false;
    auto subject = host::loadSubject(*ctx, parsed->getOr("subject", "builtin"), subjectsDir, stride, gait);
    if (!subject) return fail("walk", subject.error());
    const fs::path dir = parsed->positional[0];
    double t0 = host::nowSeconds();
    auto model = host::loadModelFolder(dir);
    if (!model) return fail("walk", model.error());
    if (auto g = model->requireGraph(); !g) return fail("walk", g.error());
    ctx->addTiming("load", host::nowSeconds() - t0);
    const fs::path out = *parsed->get("output");
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) return fail("walk", host::Error::runtime("cannot create " + out.string() + ": " + ec.message()));
    host::PipelineConfig cfg;
    if (parsed->has("twist")) cfg.walk.stanceFootTwist = true;
    if (parsed->has("no-twist")) cfg.walk.stanceFootTwist = false;
    if (parsed->has("heel-settle")) cfg.walk.heelSettle = true;
    auto walked = host::runWalkStage(*ctx, cfg, *model, {*query, *subject, stride, out});
    if (!walked) return fail("walk", walked.error());
    nlohmann::json j = walked->metrics;
    nlohmann::json t;
    for (const auto& s : ctx->timings()) t[s.stage] = s.seconds;
    j["timings_s"] = t;
    if (auto s = host::writeText(out / "metrics.json", j.dump(2) + "\n"); !s) return fail("walk", s.error());
    const host::WalkResult& walk = walked->walk;
    if (json) {
        std::cout << j.dump(2) << "\n";
    } else {
        const auto& m = walk.metrics;
        std::printf("walked %d steps, %.2f m in %.2f s (%.2f m/s, %.1f steps/min)%s\n", m.steps, m.pathLength,
                    m.duration, m.speed, m.cadence, walk.reachedGoal ? "" : " - stopped before the goal");
        if (!walk.reachedGoal) std::printf("stopped: %s\n", walk.stopReason.c_str());
        std::printf(
            "feet: slip %.2f mm, penetration %.2f mm, float %.2f mm, min swing clearance %.1f mm; %d fallbacks; %d "
            "unsupported steps (%d without a reported fallback)\n",
            m.footSlipMm, m.penetrationMm, m.floatMm, m.minSwingClearanceMm, m.fallbacks, m.unsupportedSteps,
            m.unreportedUnsupportedSteps);
        // The unsupported stance feet's height over the walk points below them, or why it could not be measured.
        const int unmeasured = m.unmeasuredUnsupportedSteps;
        if (m.unsupportedSteps > unmeasured)
            std::printf("unsupported steps: at most %.1f mm over the walk points below%s", m.unsupportedFloatMm,
                        unmeasured > 0 ? "; " : "\n");
        else if (unmeasured > 0)
            std::printf("unsupported steps: height over the walk points below ");
        if (unmeasured > 0) std::printf("not measured for %d: %s\n", unmeasured, host::UNSUPPORTED_UNMEASURED);
        if (!walk.startFallback.empty()) std::printf("start: %s\n", walk.startFallback.c_str());
        for (const auto mode : {host::StepMode::StairsUp, host::StepMode::StairsDown})
            if (const std::string l = host::stairPeaksLine(walk, mode); !l.empty()) std::printf("%s\n", l.c_str());
        std::printf("micro level: %.3f ms per step (max %.3f)\n", m.meanStepSeconds * 1e3, m.maxStepSeconds * 1e3);
        std::cerr << timingTable(ctx->timings(), "walk timings");
    }
    return walk.reachedGoal ? EXIT_OK : EXIT_RUNTIME;
}

} // namespace cli
