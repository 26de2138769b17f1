// walkscan model: scans → environment model folder (points.ply, grid.vdb, model.json), with a per-stage timing table.
#include "cli.h"
#include "commands.h"
#include "model/model_io.h"
#include "stages.h"
#include "versions.h"

#include "gpu/context.h"
#include "gpu/kernels/voxel_model.h"

#include "core/parse.h"
#include "io/scan_reader.h"
#include "navgraph/graph_io.h"
#include "pipeline/out_of_core_stage.h"
#include "pipeline/pipeline.h"

#include <cmath>
#include <iostream>
#include <optional>

namespace cli {

namespace {

// "SCAN=VALUE" → the scan it names (as given, or by file name) and the value.
host::Result<std::pair<size_t, std::string>> scanAssignment(const std::string& opt, const std::string& text,
                                                            const std::vector<std::string>& scans) {
    const auto eq = text.rfind('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
        return host::Error::badInput("--" + opt + " '" + text + "': expected SCAN=VALUE");
    const std::string name = text.substr(0, eq);
    for (size_t i = 0; i < scans.size(); ++i)
        if (scans[i] == name || std::filesystem::path(scans[i]).filename() == name)
            return std::pair{i, text.substr(eq + 1)};
    return host::Error::badInput("--" + opt + " '" + text + "': '" + name + "' is not one of the scans given");
}

const CommandSpec& modelSpec() {
    static const CommandSpec SPEC{
        "model",
        "SCAN... -o MODEL [--voxel M | --density N] [--max-slope DEG] [--normal-radius M] [--device auto|gpu|cpu] "
        "[--transform SCAN=FILE] [--origin SCAN=X,Y,Z] [--register [--approximate-poses]] [--step-height M] "
        "[--max-memory GB "
        "[--tile-bricks N] [--temp-dir DIR]] [--json]",
        "Build the environment model (down-sampled points, oriented normals, walk surfaces) and its navigation graph "
        "from "
        "laser scans.",
        "Scans: .ply .pcd .xyz .pts .txt .las (LAS 1.2-1.4) .e57 (every data3D with its pose) .ptx (every scan with\n"
        "its transform). Several scans are merged; each may get a 4x4 transform\n"
        "(text file, row-major, into the common frame) and a scanner position (in the scan's own frame; a PCD\n"
        "VIEWPOINT is used when none is given). MODEL is a folder: points.ply, grid.vdb, model.json, and the\n"
        "navigation graph graph.bin/graph.json (see walkscan graph).",
        {{"output", "MODEL", "model folder to write (required)", false, 'o'},
         {"voxel", "M",
          "voxel size in metres (default: the larger of 1/sqrt(--density) and the scan's own point spacing)"},
         {"density", "N", "target density in points/m^2 (default 1000: voxel 1/sqrt(N) m, or the scan's spacing)"},
         {"max-slope", "DEG", "walk surfaces: normal within DEG of +Z (default 20)"},
         {"normal-radius", "M", "PCA neighbourhood radius in metres (default 3 voxels)"},
         {"refined-edges", "",
          "two-scale normals and distance-first edge repair (the default; sharper at wall feet and stairs)"},
         {"single-scale-normals", "",
          "the single-scale normals and flattest-first edge repair instead of --refined-edges"},
         {"wide-normal-factor", "F",
          "where the PCA sphere fits no plane (sparse scan rings), fit again on one F times as wide, at most 8 voxels "
          "(default 2; 1 = off)"},
         {"device", "D", "auto, gpu or cpu (default auto)"},
         {"transform", "SCAN=FILE", "4x4 transform file for a scan", true},
         {"approximate-poses", "",
          "with --register: the scans' own poses are approximate (within 10 deg of yaw and 1 m) and are refined "
          "together from there (as 'walkscan register --approximate-poses')"},
         {"register", "",
          "align the scans first (as 'walkscan register'; the first scan is the reference) and record the poses in "
          "model.json"},
         {"origin", "SCAN=X,Y,Z", "scanner position of a scan", true},
         {"step-height", "M", "navigation graph: walkable step height in metres (default 0.2)"},
         {"max-memory", "GB",
          "out of core: stream the scans and build the model tile by tile in about GB gigabytes, whatever the "
          "scans' size (the same model; exit 2 when the model itself needs more)"},
         {"tile-bricks", "N", "out of core: tiles of N x N bricks of 8 voxels (default: the largest that fits)"},
         {"temp-dir", "DIR", "out of core: folder for the temporary spill files (default: the system's, e.g. /tmp)"},
         {"json", "", "print a JSON summary on stdout instead of the table"},
         {"verbose", "", "more log lines on stderr"}},
        1,
        SIZE_MAX};
    return SPEC;
}

/// The pipeline config of the command line's values; usage errors name the option.
host::Result<host::PipelineConfig> modelConfigFromArgs(const ParsedArgs& args) {
    host::PipelineConfig cfg;
    auto voxel = args.number("voxel", 0);
    auto density = args.number("density", 1000);
    auto slope = args.number("max-slope", 20);
    auto radius = args.number("normal-radius", 0);
    auto wideFactor = args.number("wide-normal-factor", cfg.model.normals.wideRadiusFactor);
    auto stepHeight = args.number("step-height", cfg.graph.stepHeight);
    for (auto* r : {&voxel, &density, &slope, &radius, &wideFactor, &stepHeight})
        if (!r->ok()) return r->error();
    if (args.has("voxel") && !(*voxel > 0)) return host::Error::badInput("--voxel must be positive");
    if (args.has("normal-radius") && !(*radius > 0)) return host::Error::badInput("--normal-radius must be positive");
    cfg.model.grid.voxelSize = *voxel;
    cfg.model.grid.density = *density;
    cfg.model.classify.maxSlopeDeg = *slope;
    cfg.model.normals.radius = *radius;
    if (!(*wideFactor >= 1)) return host::Error::badInput("--wide-normal-factor must be at least 1");
    cfg.model.normals.wideRadiusFactor = *wideFactor;
    if (args.has("refined-edges") && args.has("single-scale-normals"))
        return host::Error::badInput("--refined-edges and --single-scale-normals exclude each other");
    cfg.model.normals.refinedEdges = !args.has("single-scale-normals");
    auto device = host::parseDevice(args.getOr("device", "auto"));
    if (!device) return device.error();
    cfg.model.device = *device;
    cfg.graph.stepHeight = *stepHeight;
    // Refused before the scans are read (host/pipeline checks it again before the model stage).
    if (auto s = host::checkGraphConfig(cfg.graph); !s) return s.error();
    return cfg;
}

/// The scans of the command line with their --transform and --origin.
host::Result<std::vector<host::ScanInput>> scanInputsFromArgs(const ParsedArgs& args) {
    std::vector<host::ScanInput> scans;
    for (const auto& s : args.positional) scans.push_back({s, {}, {}});
    for (const auto& t : args.all("transform")) {
        auto a = scanAssignment("transform", t, args.positional);
        if (!a) return a.error();
        auto m = host::readTransformFile(a->second);
        if (!m) return m.error();
        scans[a->first].transform = *m;
    }
    for (const auto& t : args.all("origin")) {
        auto a = scanAssignment("origin", t, args.positional);
        if (!a) return a.error();
        auto v = host::parseVec3(a->second, "--origin " + args.positional[a->first]);
        if (!v) return v.error();
        scans[a->first].scannerOrigin = *v;
    }
    return scans;
}

/// What was built: a JSON summary (--json) or the table.
void printModel(const std::filesystem::path& out, const host::BuiltModel& built, const host::ReadReport& report,
                const nlohmann::json& graphJson, nlohmann::json timings, const host::Context& ctx, bool json) {
    const host::EnvironmentModel& m = *built.model;
    size_t walk = 0;
    for (auto w : m.isWalk) walk += w;
    nlohmann::json surfaces = nlohmann::json::array();
    for (const auto& s : m.surfaces)
        surfaces.push_back({{"id", s.id},
                            {"area_m2", s.area},
                            {"z_min", double(s.zMin) + m.origin.z},
                            {"z_max", double(s.zMax) + m.origin.z},
                            {"point_count", s.pointCount}});
    if (json) {
        nlohmann::json j;
        j["model"] = out.string();
        j["points_in"] = report.pointsRead;
        nlohmann::json reasons = nlohmann::json::object();
        for (const auto& [r, c] : report.dropped) reasons[r] = c;
        j["points_dropped"] = {{"total", report.droppedTotal()}, {"reasons", reasons}};
        j["voxel_size_m"] = m.voxelSize;
        j["voxel_from"] = m.voxelFrom;
        j["point_spacing_m"] = m.pointSpacing > 0 ? nlohmann::json(m.pointSpacing) : nlohmann::json(nullptr);
        j["voxels"] = m.points.size();
        j["walk_points"] = walk;
        j["surfaces"] = {{"count", m.surfaces.size()}, {"list", surfaces}};
        j["surfaces_dropped_as_fragments"] = built.droppedFragments;
        timings["write"] = ctx.timings().back().seconds;
        j["timings_s"] = timings;
        j["device"] = m.device;
        j["origin"] = {m.origin.x, m.origin.y, m.origin.z};
        j["graph"] = graphJson;
        std::cout << j.dump(2) << "\n";
        return;
    }
    std::cout << "model: " << out.string() << "\n"
              << "  points in " << report.pointsRead << ", dropped " << report.droppedTotal() << ", voxels "
              << m.points.size() << " (" << m.voxelSize << " m from " << m.voxelFrom << "), walk points " << walk
              << ", walk surfaces " << m.surfaces.size() << ", device " << m.device << "\n";
    for (size_t i = 0; i < std::min<size_t>(m.surfaces.size(), 10); ++i) {
        const auto& s = m.surfaces[i];
        std::printf("  surface %d: %.2f m^2, z %.3f..%.3f m, %u points\n", s.id, s.area, double(s.zMin) + m.origin.z,
                    double(s.zMax) + m.origin.z, s.pointCount);
    }
    if (m.surfaces.size() > 10) std::cout << "  ... " << m.surfaces.size() - 10 << " more\n";
    if (built.graph)
        std::cout << "  navigation graph: " << graphJson["nodes"] << " nodes, " << graphJson["edges"] << " edges, "
                  << graphJson["components"] << " components, " << built.graph->barriers.size() << " barriers\n";
    std::cout << timingTable(ctx.timings()) << std::flush;
}

} // namespace

int cmdModel(std::span<const std::string> args) {
    int code = EXIT_OK;
    auto parsed = parseOrExit(modelSpec(), args, code);
    if (!parsed) return code;
    const bool json = parsed->has("json");
    auto usage = [&](const host::Error& e) { return fail("model", e); };
    if (!parsed->has("output")) return usage(host::Error::badInput("missing -o MODEL"));
    if (parsed->has("voxel") && parsed->has("density"))
        return usage(host::Error::badInput("give --voxel or --density, not both"));
    auto config = modelConfigFromArgs(*parsed);
    if (!config) return usage(config.error());
    const host::PipelineConfig& cfg = *config;
    auto scanInputs = scanInputsFromArgs(*parsed);
    if (!scanInputs) return usage(scanInputs.error());
    std::vector<host::ScanInput>& scans = *scanInputs;
    if (parsed->has("register") && parsed->has("transform"))
        return usage(host::Error::badInput("--register and --transform exclude each other: the registration finds "
                                           "every scan's pose"));

    if (parsed->has("approximate-poses") && !parsed->has("register"))
        return usage(host::Error::badInput("--approximate-poses needs --register"));
    if (auto st = host::checkModelFolder(*parsed->get("output")); !st) return usage(st.error()); // before the work
    auto ctx = makeConsoleContext(json, parsed->has("verbose"));
    // The GPU kernels: demanded by --device gpu, chosen by auto on a hardware GPU (stages.h).
    auto modelDevice = openModelDevice(*ctx, cfg.model.device);
    if (!modelDevice) return fail("model", modelDevice.error());
    // With --register, each scan's pose comes from the registration (stage "register"), which refuses to guess.
    nlohmann::json registration;
    if (parsed->has("register")) {
        std::vector<std::filesystem::path> paths;
        for (const auto& s : scans) paths.push_back(s.path);
        host::RegisterConfig rcfg;
        rcfg.approximatePoses = parsed->has("approximate-poses");
        auto reg = host::runRegisterStage(*ctx, rcfg, paths);
        if (!reg) return fail("model", reg.error());
        if (!reg->allRegistered())
            return fail("model", host::Error::badInput("--register: not every scan registered: " + reg->failures()));
        for (size_t i = 0; i < scans.size(); ++i) scans[i].transform = reg->scans[i].pose;
        registration = host::registrationJson(*reg);
    }
    host::ReadReport report;
    // The model and its navigation graph (stage "graph"); a model the graph cannot be built on is still written,
    // without a graph (host/pipeline). With --max-memory the scans are streamed and modelled tile by tile.
    auto oocCfg = outOfCoreFromArgs(*parsed);
    if (!oocCfg) return usage(oocCfg.error());
    // The model folder's points.ply and grid.vdb are written in the background while the graph is built;
    // model.json (with every stage's timing) and the graph's files follow ("write"; host::buildModelFolder).
    const std::filesystem::path out = *parsed->get("output");
    host::ModelFolderJob folder;
    folder.dir = out;
    folder.accelerator = modelDevice->kernels.get();
    folder.writeStage = "write";
    host::PointCloud cloud;
    if (*oocCfg) {
        folder.scans = &scans, folder.outOfCore = &**oocCfg, folder.report = &report;
    } else {
        auto read = host::readScanStage(*ctx, scans, &report);
        if (!read) return fail("model", read.error());
        cloud = std::move(*read);
        folder.cloud = &cloud;
    }
    // model.json's additions, made once the graph is built: every stage's timing so far.
    nlohmann::json timings = nlohmann::json::object();
    folder.extra = [&] {
        for (const auto& t : ctx->timings()) timings[t.stage] = t.seconds;
        timings["total"] = ctx->totalSeconds();
        nlohmann::json extra;
        extra["versions"] = libraryVersions();
        extra["timings_s"] = timings;
        extra["parameters"] = {{"density_per_m2", cfg.model.grid.voxelSize > 0
                                                      ? nlohmann::json(nullptr)
                                                      : nlohmann::json(cfg.model.grid.density)},
                               {"device_requested", host::deviceName(cfg.model.device)}};
        extra["inputs"] = parsed->positional;
        if (!registration.is_null()) extra["registration"] = registration;
        return extra;
    };
    auto built = host::buildModelFolder(*ctx, cfg, folder);
    if (!built) return fail("model", built.error());
    nlohmann::json graphJson;
    if (built->graph) {
        const auto s = host::navGraphSummary(*built->graph);
        graphJson = {{"nodes", s["nodes"]},
                     {"edges", s["edges"]},
                     {"components", s["components"]["count"]},
                     {"barriers", s["barriers"]["by_kind"]}};
    } else {
        graphJson = {{"error", built->graphError ? built->graphError->message : "no graph"}};
    }
    printModel(out, *built, report, graphJson, timings, *ctx, json);
    return EXIT_OK;
}

} // namespace cli
