// walkscan subjects: the gait database's subjects with their speed, stride and cadence.
#include "cli.h"
#include "commands.h"

#include "gait/database.h"
#include "gait/export.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

namespace cli {
namespace fs = std::filesystem;

namespace {

nlohmann::json orNull(const std::string& s) {
    return s.empty() ? nlohmann::json() : nlohmann::json(s);
}
nlohmann::json orNull(double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

} // namespace

int cmdSubjects(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "subjects",
        "[DIR|CLIP] [--manifest FILE] [-o OUT] [--json]",
        "List the gait database's subjects with speed, stride and cadence.",
        "DIR is a folder of BVH/C3D clips, described by --manifest FILE or DIR/manifest.json when present, else each "
        "clip is a subject named after its file. A single CLIP file lists just that clip. Without DIR or CLIP the "
        "built-in reference gait is listed. Each clip is read, retargeted onto the 41-DOF digital human and analysed "
        "(gait events, steps, cycles). With -o, each subject's DHM motion (<id>.bvh) and joint angles "
        "(<id>_angles.csv) are written to OUT. Exit code 2 when a clip or the manifest is bad (the others are still "
        "listed).",
        {{"manifest", "FILE", "the database manifest (JSON)"},
         {"output", "OUT", "write <id>.bvh and <id>_angles.csv per subject into OUT", false, 'o'},
         {"json", "", "print JSON to stdout"},
         {"verbose", "", "log each stage", false, 'v'}},
        0,
        1};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    const bool json = parsed->has("json");
    auto ctx = makeConsoleContext(json, parsed->has("verbose"));

    // 1. The subjects: built-in, one clip, or a database folder.
    host::GaitDatabase db;
    if (parsed->positional.empty()) {
        db.name = "built-in";
        db.subjects.push_back(host::builtinSubject());
    } else {
        const fs::path p = parsed->positional[0];
        if (!fs::exists(p)) return fail("subjects", host::Error::badInput(p.string() + ": no such file or folder"));
        if (fs::is_directory(p)) {
            std::optional<fs::path> manifest;
            if (auto m = parsed->get("manifest")) manifest = fs::path(*m);
            auto r = host::openGaitDatabase(p, manifest);
            if (!r) return fail("subjects", r.error());
            db = std::move(*r);
        } else {
            db.name = p.stem().string();
            host::SubjectEntry s;
            s.id = p.stem().string();
            s.file = p;
            db.subjects.push_back(s);
        }
    }
    std::optional<fs::path> out;
    if (auto o = parsed->get("output")) {
        out = fs::path(*o);
        std::error_code ec;
        fs::create_directories(*out, ec);
        if (ec)
            return fail("subjects",
                        host::Error::runtime("cannot create output folder '" + out->string() + "': " + ec.message()));
    }

    // 2. Analyse each subject; a bad clip is reported and the rest still listed.
    nlohmann::json j;
    j["database"] = db.name;
    j["folder"] = db.folder.string();
    j["manifest"] = db.manifest.string();
    j["subjects"] = nlohmann::json::array();
    int worst = EXIT_OK;
    if (!json)
        std::printf("%-34s %-10s %-7s %6s %7s %8s %9s %6s %8s\n", "subject", "style", "gender", "height", "speed",
                    "stride", "cadence", "steps", "rms_mm");
    for (const auto& s : db.subjects) {
        auto r = host::analyseSubject(*ctx, s);
        nlohmann::json e;
        e["id"] = s.id;
        e["file"] = s.file.string();
        e["style"] = orNull(s.style);
        e["age_group"] = orNull(s.ageGroup);
        e["gender"] = orNull(s.gender);
        e["height_m"] = s.height ? nlohmann::json(*s.height) : nlohmann::json();
        e["source"] = orNull(s.source);
        e["licence"] = orNull(s.licence);
        if (!r) {
            const int c = fail("subjects", r.error());
            worst = std::max(worst, c);
            e["error"] = r.error().message;
            j["subjects"].push_back(e);
            continue;
        }
        const auto& g = r->gait;
        e["speed_mps"] = g.speed;
        e["pelvis_speed_mps"] = g.pelvisSpeed;
        e["stride_m"] = g.strideLength;
        e["step_m"] = g.stepLength;
        e["cadence_spm"] = g.cadence;
        e["steps"] = g.steps.size();
        e["cycles"] = g.cycles.size();
        e["stance_fraction"] = orNull(g.stanceFraction);
        e["body_height_m"] = g.motion.body.height;
        const std::string unusable = host::gaitUnusableReason(g);
        e["usable"] = unusable.empty();
        e["unusable_reason"] = orNull(unusable);
        if (!unusable.empty() && !json)
            std::fprintf(stderr, "walkscan subjects: %s: %s\n", s.id.c_str(), unusable.c_str());
        e["retarget_rms_mm"] =
            r->retarget.pointsCompared ? nlohmann::json(r->retarget.rmsError * 1000) : nlohmann::json();
        if (out) {
            const fs::path bvh = *out / (s.id + ".bvh"), csv = *out / (s.id + "_angles.csv");
            if (auto st = host::writeMotionBvh(bvh, g.motion); !st)
                worst = std::max(worst, fail("subjects", st.error()));
            if (auto st = host::writeJointAnglesCsv(csv, g.motion, &g); !st)
                worst = std::max(worst, fail("subjects", st.error()));
            e["motion_bvh"] = bvh.string();
            e["angles_csv"] = csv.string();
        }
        j["subjects"].push_back(e);
        if (!json) {
            const double h = s.height ? *s.height : g.motion.body.height;
            std::printf("%-34s %-10s %-7s %6.2f %7.3f %8.3f %9.1f %6zu %8s%s\n", s.id.c_str(),
                        s.style.empty() ? "-" : s.style.c_str(), s.gender.empty() ? "-" : s.gender.c_str(), h, g.speed,
                        g.strideLength, g.cadence, g.steps.size(),
                        r->retarget.pointsCompared ? std::to_string(r->retarget.rmsError * 1000).substr(0, 5).c_str()
                                                   : "-",
                        unusable.empty() ? "" : "  UNUSABLE (too short)");
        }
    }
    if (json)
        std::cout << j.dump(2) << "\n";
    else
        std::printf("units: height m, speed m/s, stride m, cadence steps/min; rms_mm: DHM joint-position error\n");
    return worst;
}

} // namespace cli
