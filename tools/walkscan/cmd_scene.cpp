// walkscan scene: simulated laser scans of the built-in scenes, of scene JSON files and of OBJ meshes.
#include "cli.h"
#include "commands.h"

#include "core/parse.h"
#include "scenes/scenes.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace cli {

namespace {

const CommandSpec& sceneSpec() {
    static const CommandSpec SPEC{
        "scene",
        "list | NAME|FILE.json -o scan.ply [options] | --mesh FILE.obj [--y-up] -o scan.ply",
        "Simulate a terrestrial laser scan of a built-in scene, a scene file or a mesh, with ground truth.",
        "Writes a binary PLY (float xyz, or double xyz with --offset) with per-point truth (scalar_label, "
        "scalar_instance, scalar_station, normals, intensity) and a truth sidecar SCAN.truth.json beside it. "
        "'walkscan scene list' names the presets; the scene format is described in scenes/README.md.",
        {{"output", "FILE", "output PLY file", false, 'o'},
         {"points", "N", "about N points in all (scales the angular steps)"},
         {"noise", "M", "range noise sigma in metres (default 0.003)"},
         {"seed", "S", "random seed (default 1); the same seed gives the same file"},
         {"offset", "X,Y,Z", "global offset added to every point, e.g. 500000,5000000,100 (double coordinates)"},
         {"stations-out", "DIR", "also write each station's cloud in its own frame with its pose"},
         {"e57", "FILE",
          "also write the stations as one E57 file: a data3D per station in its scanner frame with its pose "
          "(reads back with walkscan model FILE.e57, opens in CloudCompare)"},
         {"mesh", "FILE", "scan an OBJ mesh instead of a scene"},
         {"y-up", "", "the mesh is Y-up (converted to Z-up)"},
         {"station", "X,Y,Z", "a scanner station for --mesh (default: placed on its floors)", true},
         {"max-stations", "N",
          "--mesh: at most N stations placed on its floors, besides those on its stairs (default 12)"},
         {"packet", "N", "rays per Embree call: 1, 8 or 16 (default 16)"},
         {"lattice", "M",
          "snap the scan to the centres of an M-metre lattice, one point per occupied cell, without normals or "
          "intensity (as occupancy maps export them); the scanner positions are kept"},
         {"no-intensity", "", "leave the intensity property out"},
         {"write-scene", "FILE", "also write the scene description as JSON (a start for your own scenes)"},
         {"json", "", "print a summary as JSON on stdout"}},
        0,
        1};
    return SPEC;
}

/// `walkscan scene list`: the presets, as a table or JSON.
void printPresets(bool json) {
    if (json) {
        nlohmann::json j = nlohmann::json::array();
        for (const auto& p : scenes::listPresets())
            j.push_back({{"name", p.name}, {"summary", p.summary}, {"approx_points", p.approxPoints}});
        std::cout << j.dump(2) << "\n";
    } else {
        for (const auto& p : scenes::listPresets()) {
            char buf[256];
            std::snprintf(buf, sizeof buf, "%-14s ~%9zu points  %s\n", p.name.c_str(), p.approxPoints,
                          p.summary.c_str());
            std::cout << buf;
        }
    }
}

/// The scan options of the command line; errors name the option.
host::Result<scenes::ScanConfig> scanConfigFromArgs(const ParsedArgs& args) {
    scenes::ScanConfig cfg;
    if (auto v = args.get("points")) {
        auto n = host::parseInteger(*v, "--points", 1, 2000000000LL);
        if (!n) return n.error();
        cfg.targetPoints = size_t(*n);
    }
    if (auto v = args.get("noise")) {
        auto n = host::parseDouble(*v, "--noise");
        if (!n) return n.error();
        if (*n < 0 || *n >= 1) return host::Error::badInput("--noise must be in 0..1 m");
        cfg.noiseSigma = *n;
    }
    if (auto v = args.get("seed")) {
        auto n = host::parseInteger(*v, "--seed", 0, (1LL << 62));
        if (!n) return n.error();
        cfg.seed = uint64_t(*n);
    }
    if (auto v = args.get("offset")) {
        auto o = host::parseVec3(*v, "--offset");
        if (!o) return o.error();
        cfg.offset = *o;
    }
    if (auto v = args.get("packet")) {
        auto n = host::parseInteger(*v, "--packet", 1, 16);
        if (!n) return n.error();
        cfg.packetWidth = int(*n);
    }
    return cfg;
}

/// --mesh: the OBJ scene with the stations given or placed on its floors.
host::Result<scenes::BuiltScene> loadMesh(host::Context& ctx, const ParsedArgs& args) {
    scenes::MeshSceneConfig mc;
    mc.yUp = args.has("y-up");
    if (auto v = args.get("max-stations")) {
        auto n = host::parseInteger(*v, "--max-stations", 1, 1000);
        if (!n) return n.error();
        mc.maxStations = int(*n);
    }
    for (const auto& s : args.all("station")) {
        auto p = host::parseVec3(s, "--station");
        if (!p) return p.error();
        mc.stations.push_back(*p);
    }
    return scenes::loadMeshScene(ctx, mc, *args.get("mesh"));
}

/// What was scanned: a JSON summary (--json) or a line, after the timing table.
void printScan(const std::string& out, const scenes::BuiltScene& scene, const scenes::ScanResult& scan,
               const host::Context& ctx, bool json, double lattice) {
    const auto& s = scan.stats;
    if (json) {
        nlohmann::json j{{"scene", scene.name},
                         {"output", out},
                         {"truth", scenes::truthPathFor(out).string()},
                         {"points", scan.cloud.size()},
                         {"points_scanned", s.points},
                         {"rays", s.rays},
                         {"stations", scan.stations.size()},
                         {"lattice_m", lattice > 0 ? nlohmann::json(lattice) : nlohmann::json(nullptr)},
                         {"triangles", scene.mesh.triangleCount()},
                         {"az_step_deg", s.azStepDeg},
                         {"el_step_deg", s.elStepDeg},
                         {"rays_per_s", s.seconds > 0 ? double(s.rays) / s.seconds : 0.0},
                         {"timings_s", {{"build_bvh", s.buildSeconds}, {"cast", s.seconds}}}};
        std::cout << j.dump(2) << "\n";
    } else {
        std::cerr << timingTable(ctx.timings(), "walkscan scene " + scene.name);
        char buf[300];
        std::snprintf(buf, sizeof buf,
                      "walkscan scene: %s: %llu points from %zu stations (%llu rays, %.2f M rays/s, steps %.3f/%.3f "
                      "deg) -> %s\n",
                      scene.name.c_str(), (unsigned long long)s.points, scan.stations.size(),
                      (unsigned long long)s.rays, s.seconds > 0 ? double(s.rays) / s.seconds / 1e6 : 0.0, s.azStepDeg,
                      s.elStepDeg, out.c_str());
        std::cout << buf;
        if (lattice > 0)
            std::cout << "walkscan scene: snapped to a " << lattice << " m lattice: " << scan.cloud.size()
                      << " points, one per occupied cell\n";
    }
}

} // namespace

int cmdScene(std::span<const std::string> args) {
    int code = EXIT_OK;
    auto parsed = parseOrExit(sceneSpec(), args, code);
    if (!parsed) return code;
    const bool json = parsed->has("json");

    if (!parsed->positional.empty() && parsed->positional[0] == "list") {
        printPresets(json);
        return EXIT_OK;
    }
    const bool isMesh = parsed->has("mesh");
    if (isMesh == !parsed->positional.empty())
        return fail("scene",
                    host::Error::badInput(isMesh ? "give either a scene NAME or --mesh, not both"
                                                 : "missing scene NAME (see 'walkscan scene list') or --mesh"));
    if (!parsed->has("output")) return fail("scene", host::Error::badInput("missing -o scan.ply"));
    if (!isMesh && (parsed->has("y-up") || parsed->has("station") || parsed->has("max-stations")))
        return fail("scene", host::Error::badInput("--y-up, --station and --max-stations apply to --mesh only"));

    auto config = scanConfigFromArgs(*parsed);
    if (!config) return fail("scene", config.error());
    scenes::ScanConfig cfg = *config;

    double lattice = 0;
    if (auto v = parsed->get("lattice")) {
        auto n = host::parseDouble(*v, "--lattice");
        if (!n) return fail("scene", n.error());
        if (!(*n >= 0.001 && *n <= 10)) return fail("scene", host::Error::badInput("--lattice must be in 0.001..10 m"));
        if (parsed->has("stations-out") || parsed->has("e57"))
            return fail("scene", host::Error::badInput("--lattice excludes --stations-out and --e57: a lattice has "
                                                       "no stations"));
        lattice = *n;
    }

    cfg.intensity = !parsed->has("no-intensity");
    if (isMesh && parsed->has("write-scene"))
        return fail("scene", host::Error::badInput("--write-scene applies to scene names and files, not --mesh"));

    auto ctx = makeConsoleContext(json);
    host::Result<scenes::BuiltScene> scene = host::Error::runtime("unset");
    if (isMesh) {
        scene = loadMesh(*ctx, *parsed);
        if (scene && cfg.targetPoints == 0) cfg.targetPoints = 2000000;
    } else {
        scene = scenes::loadScene(*ctx, parsed->positional[0]);
        if (scene && parsed->has("write-scene")) {
            const std::string& name = parsed->positional[0];
            auto d = std::filesystem::exists(name) ? scenes::loadSceneFile(name) : scenes::presetDescription(name);
            if (!d) return fail("scene", d.error());
            const std::string path = *parsed->get("write-scene");
            std::ofstream f(path, std::ios::trunc);
            f << scenes::sceneToJson(*d);
            if (!f) return fail("scene", host::Error::runtime(path + ": cannot write"));
        }
    }
    if (!scene) return fail("scene", scene.error());
    auto scan = scenes::scanScene(*ctx, cfg, *scene);
    if (!scan) return fail("scene", scan.error());
    if (lattice > 0) {
        auto snapped = scenes::snapToLattice(scan->cloud, lattice);
        if (!snapped) return fail("scene", snapped.error());
        scan->cloud = std::move(*snapped);
        scan->stations.clear();
        scan->stationBegin = {0, scan->cloud.size()};
    }
    const std::string out = *parsed->get("output");
    {
        host::ScopedTimer t(*ctx, "write");
        auto st = scenes::writeScan(out, *scan, *scene, parsed->getOr("stations-out", ""));
        if (!st) return fail("scene", st.error());
        if (auto e57 = parsed->get("e57")) {
            auto se = scenes::writeStationsE57(*e57, *scan, *scene);
            if (!se) return fail("scene", se.error());
        }
    }
    printScan(out, *scene, *scan, *ctx, json, lattice);
    return EXIT_OK;
}

} // namespace cli
