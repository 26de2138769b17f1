// walkscan walk: the macro level (route) and the micro level (step-by-step synthesis) on a model folder.
#include "cli.h"
#include "commands.h"
#include "walk_json.h"

#include "core/parse.h"
#include "gait/database.h"
#include "gait/export.h"
#include "model/model_io.h"
#include "navgraph/graph_io.h"
#include "route/route.h"
#include "walk/walk.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace cli {

namespace fs = std::filesystem;

namespace {

constexpr double RAD2DEG = 180.0 / 3.14159265358979323846;

host::Status writeText(const fs::path& path, const std::string& text) {
    std::ofstream f(path, std::ios::binary);
    f << text;
    if (!f) return host::Error::runtime("cannot write " + path.string());
    return host::Ok{};
}

std::string footprintsCsv(const host::WalkResult& w, const glm::dvec3& origin) {
    std::string s = "index,side,step,frame,heel_x,heel_y,heel_z,yaw_deg,searched_x,searched_y,searched_z\n";
    char buf[256];
    for (size_t i = 0; i < w.footprints.size(); ++i) {
        const auto& f = w.footprints[i];
        const glm::dvec3 h = f.heel + origin, x = f.searched + origin;
        std::snprintf(buf, sizeof buf, "%zu,%s,%d,%zu,%.4f,%.4f,%.4f,%.2f,%.4f,%.4f,%.4f\n", i,
                      f.side == host::Side::Left ? "left" : "right", f.step, f.frame, h.x, h.y, h.z, f.yaw * RAD2DEG,
                      x.x, x.y, x.z);
        s += buf;
    }
    return s;
}

std::string trajectoryCsv(const host::Trajectory& t, const glm::dvec3& origin) {
    std::string s = "index,x,y,z\n";
    char buf[160];
    for (size_t i = 0; i < t.points.size(); ++i) {
        const glm::dvec3 p = t.points[i] + origin;
        std::snprintf(buf, sizeof buf, "%zu,%.4f,%.4f,%.4f\n", i, p.x, p.y, p.z);
        s += buf;
    }
    return s;
}

// Joint angles with the walk's own step and phase per frame.
std::string jointAnglesCsv(const host::WalkResult& w) {
    std::string s = "frame,time_s,step,leading,phase";
    for (int d = 0; d < host::DHM_DOFS; ++d) {
        const auto& di = host::dhmDofInfo(d);
        s += std::string(",") + di.name + (di.isTranslation ? "_m" : "_deg");
    }
    s += "\n";
    char buf[64];
    for (size_t f = 0; f < w.motion.frames.size(); ++f) {
        const int st = w.stepOfFrame[f];
        std::snprintf(buf, sizeof buf, "%zu,%.5f,%d,%s,%.2f", f, double(f) * w.motion.frameTime, st,
                      st < 0 ? "" : (w.steps[size_t(st)].leading == host::Side::Left ? "left" : "right"),
                      w.phaseOfFrame[f]);
        s += buf;
        for (int d = 0; d < host::DHM_DOFS; ++d) {
            const auto& di = host::dhmDofInfo(d);
            std::snprintf(buf, sizeof buf, ",%.5f", w.motion.frames[f][size_t(d)] * (di.isTranslation ? 1.0 : RAD2DEG));
            s += buf;
        }
        s += "\n";
    }
    return s;
}

} // namespace

nlohmann::json walkMetricsJson(const host::WalkMetrics& m); // cmd_validate.cpp

int cmdWalk(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "walk",
        "MODEL --subject ID|FILE --start X,Y,Z --goal X,Y,Z [--stride M] [--profile NAME|FILE] [--prefer P] -o DIR "
        "[--json]",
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
         {"json", "", "print metrics.json on stdout"}},
        1,
        1};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    const bool json = parsed->has("json");
    auto ctx = makeConsoleContext(json);
    if (!parsed->has("start") || !parsed->has("goal"))
        return fail("walk", host::Error::badInput("--start and --goal are required"));
    if (!parsed->has("output")) return fail("walk", host::Error::badInput("-o DIR is required"));
    auto start = host::parseVec3(*parsed->get("start"), "--start");
    if (!start) return fail("walk", start.error());
    auto goal = host::parseVec3(*parsed->get("goal"), "--goal");
    if (!goal) return fail("walk", goal.error());
    auto profile = host::loadProfile(parsed->getOr("profile", "adult"));
    if (!profile) return fail("walk", profile.error());
    auto pref = host::parsePreference(parsed->getOr("prefer", "shortest"));
    if (!pref) return fail("walk", pref.error());
    host::WalkConfig wcfg;
    if (parsed->has("stride")) {
        auto s = parsed->number("stride", 0);
        if (!s) return fail("walk", s.error());
        if (!(*s > 0 && *s <= 2.0))
            return fail("walk", host::Error::badInput("--stride " + *parsed->get("stride") + " m is outside (0, 2] m"));
        wcfg.stride = *s;
    }

    // 1. The subject: its reference gait and body.
    host::SubjectEntry subject;
    const std::string sid = parsed->getOr("subject", "builtin");
    if (sid == "builtin") {
        subject = host::builtinSubject();
    } else if (fs::exists(sid) && !fs::is_directory(sid)) {
        subject.id = fs::path(sid).stem().string();
        subject.file = sid;
    } else if (auto dbDir = parsed->get("subjects")) {
        auto db = host::openGaitDatabase(*dbDir);
        if (!db) return fail("walk", db.error());
        const host::SubjectEntry* e = db->find(sid);
        if (!e)
            return fail("walk", host::Error::badInput("subject '" + sid + "' is not in the gait database " + *dbDir));
        subject = *e;
    } else {
        return fail("walk", host::Error::badInput("--subject '" + sid +
                                                  "': no such clip file (for a database id, give "
                                                  "--subjects DIR)"));
    }
    auto gait = host::analyseSubject(*ctx, subject);
    if (!gait) return fail("walk", gait.error());

    // 2. The model folder and its graph.
    const fs::path dir = parsed->positional[0];
    double t0 = host::nowSeconds();
    auto model = host::loadModel(dir);
    if (!model) return fail("walk", model.error());
    auto graph = host::loadNavGraph(dir);
    if (!graph)
        return fail("walk", graph.error().withContext("the model has no usable navigation graph (build it with "
                                                      "'walkscan model' or 'walkscan graph')"));
    ctx->addTiming("load", host::nowSeconds() - t0);

    // 3. Macro level.
    host::RouteConfig rcfg;
    host::RouteQuery q{*start, *goal, *profile, *pref};
    auto route = host::planRoute(*ctx, rcfg, *model, *graph, q);
    if (!route) return fail("walk", route.error());
    for (const auto& t : route->timings) ctx->addTiming("macro: " + t.stage, t.seconds);
    if (!route->reachable) {
        std::cerr << "walkscan walk: goal unreachable for profile '" << profile->name << "': " << route->reason << "\n";
        return EXIT_USAGE;
    }

    // 4. Micro level.
    auto walk = host::synthesiseWalk(*ctx, wcfg, *model, route->trajectory, gait->gait, gait->gait.motion.body);
    if (!walk) return fail("walk", walk.error());

    // 5. Files, in world coordinates.
    const fs::path out = *parsed->get("output");
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) return fail("walk", host::Error::runtime("cannot create " + out.string() + ": " + ec.message()));
    host::DhmMotion world = walk->motion;
    for (auto& f : world.frames) f[0] += model->origin.x, f[1] += model->origin.y, f[2] += model->origin.z;
    world.name = "walk";
    if (auto s = host::writeMotionBvh(out / "motion.bvh", world); !s) return fail("walk", s.error());
    host::WalkResult wr = *walk;
    wr.motion = world;
    if (auto s = writeText(out / "joint_angles.csv", jointAnglesCsv(wr)); !s) return fail("walk", s.error());
    if (auto s = writeText(out / "footprints.csv", footprintsCsv(*walk, model->origin)); !s)
        return fail("walk", s.error());
    if (auto s = writeText(out / "trajectory.csv", trajectoryCsv(route->trajectory, model->origin)); !s)
        return fail("walk", s.error());
    nlohmann::json j = walkMetricsJson(walk->metrics);
    j["subject"] = subject.id;
    j["reference"] = gait->gait.motion.name;
    j["profile"] = profile->name;
    j["reached_goal"] = walk->reachedGoal;
    j["route_length_m"] = route->trajectory.length;
    j["stride_m"] = wcfg.stride > 0 ? wcfg.stride : gait->gait.strideLength;
    j["origin"] = {model->origin.x, model->origin.y, model->origin.z};
    nlohmann::json steps = nlohmann::json::array();
    for (const auto& s : walk->steps)
        steps.push_back({{"index", s.index},
                         {"leading", s.leading == host::Side::Left ? "left" : "right"},
                         {"length_m", s.length},
                         {"turn_deg", s.turn * RAD2DEG},
                         {"ik_residual_m", s.ikResidual},
                         {"clearance_lift_m", s.clearanceLift},
                         {"compute_s", s.computeSeconds},
                         {"fallback", s.fallback}});
    j["per_step"] = steps;
    double total = 0;
    nlohmann::json t;
    for (const auto& s : ctx->timings()) t[s.stage] = s.seconds, total += s.seconds;
    j["timings_s"] = t;
    if (auto s = writeText(out / "metrics.json", j.dump(2) + "\n"); !s) return fail("walk", s.error());
    if (json) {
        std::cout << j.dump(2) << "\n";
    } else {
        const auto& m = walk->metrics;
        std::printf("walked %d steps, %.2f m in %.2f s (%.2f m/s, %.1f steps/min)%s\n", m.steps, m.pathLength,
                    m.duration, m.speed, m.cadence, walk->reachedGoal ? "" : " - stopped before the goal");
        std::printf(
            "feet: slip %.2f mm, penetration %.2f mm, float %.2f mm, min swing clearance %.1f mm; %d fallbacks\n",
            m.footSlipMm, m.penetrationMm, m.floatMm, m.minSwingClearanceMm, m.fallbacks);
        std::printf("micro level: %.3f ms per step (max %.3f)\n", m.meanStepSeconds * 1e3, m.maxStepSeconds * 1e3);
        std::cerr << timingTable(ctx->timings(), "walk timings");
    }
    return walk->reachedGoal ? EXIT_OK : EXIT_RUNTIME;
}

} // namespace cli
