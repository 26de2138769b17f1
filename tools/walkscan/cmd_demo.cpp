// The main job on the built-in default scene: device report and compute self-check, then the simulated scan of the
// office, the model, the graph, the route, the walk of the built-in reference gait and the report.
#include "cli.h"
#include "commands.h"
#include "gpu_report.h"
#include "stages.h"
#include "versions.h"

#include "core/parse.h"
#include "scenes/scenes.h"

#include "gpu/self_check.h"

#include <filesystem>
#include <fstream>
#include <iostream>

namespace cli {

namespace {

host::Status writeSummary(const std::filesystem::path& out, const nlohmann::json& summary) {
    std::ofstream f(out / "summary.json");
    f << summary.dump(2) << "\n";
    if (!f) return host::Error::runtime("cannot write '" + (out / "summary.json").string() + "'");
    return host::Ok{};
}

} // namespace

int cmdDemo(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "demo",
        "[-o DIR] [--scene NAME] [--device auto|gpu|cpu|NAME] [--start X,Y,Z --goal X,Y,Z] [--profile P]",
        "Run the main job on the built-in default scene and write its outputs, with DIR/report.html, to DIR.",
        "Steps: 1. choose the Vulkan device and report it; 2. a quick compute self-check (a prefix sum of 65,536 "
        "values on the device against the CPU; 'walkscan info --self-check' runs the full one of 10^7); 3. scan the "
        "built-in scene (default office, about 7 million points) with the "
        "simulated laser scanner; 4. the model and its navigation graph; 5. the route of the scene's demo pair (for "
        "the office: room A to room C, through two doors with thresholds and the corridor's corners); 6. the walk of "
        "the built-in reference gait, and a second walk up the scene's stairs and back (DIR/stairs-up, "
        "DIR/stairs-down); 7. the report. DIR/summary.json holds the versions, the device report and the "
        "self-check.",
        {{"output", "DIR", "output folder (default: walkscan-demo)", false, 'o'},
         {"scene", "NAME", "built-in scene (default office; 'walkscan scene list')"},
         {"start", "X,Y,Z", "start instead of the scene's demo pair"},
         {"goal", "X,Y,Z", "goal instead of the scene's demo pair"},
         {"profile", "NAME|FILE", "ability profile (default adult)"},
         {"self-check-only", "", "stop after the device report and the self-check"},
         {"device", "auto|gpu|cpu|NAME", "force a device by type or name substring (default: WALKSCAN_DEVICE, auto)"}},
        0,
        0};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    const std::filesystem::path out = parsed->getOr("output", "walkscan-demo");
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec)
        return fail("demo",
                    host::Error::runtime("cannot create output folder '" + out.string() + "': " + ec.message()));

    auto hctx = makeConsoleContext(false);
    nlohmann::json summary;
    summary["versions"] = libraryVersions();

    // 1. The device.
    host::ScopedTimer deviceTimer(*hctx, "vulkan device");
    auto gpu = gpu::Context::create(contextOptions(parsed->get("device")));
    deviceTimer.stop();
    if (!gpu) {
        summary["vulkan"] = {{"error", gpu.error().message}};
        (void)writeSummary(out, summary);
        return fail("demo", gpu.error());
    }
    summary["vulkan"] = deviceReportJson(**gpu);
    std::cout << "device: " << (*gpu)->chosen().name << " (" << gpu::deviceTypeName((*gpu)->chosen().type) << "); "
              << (*gpu)->selectionReason() << "\n";

    // 2. The compute self-check.
    auto check = gpu::runSelfCheck(*hctx, **gpu);
    if (!check) {
        summary["self_check"] = {{"error", check.error().message}};
        (void)writeSummary(out, summary);
        return fail("demo", check.error());
    }
    summary["self_check"] = selfCheckJson(*check);
    std::cout << selfCheckText(*check);

    const std::uint32_t messages = (*gpu)->validationMessageCount();
    if ((*gpu)->isValidationEnabled()) summary["validation_messages"] = messages;
    nlohmann::json timings = nlohmann::json::array();
    for (const auto& t : hctx->timings()) timings.push_back({{"stage", t.stage}, {"seconds", t.seconds}});
    summary["timings"] = timings;
    if (auto s = writeSummary(out, summary); !s) return fail("demo", s.error());

    if (!check->isMatch) {
        return fail("demo",
                    host::Error::runtime("the compute self-check failed: " + std::to_string(check->mismatches) +
                                         " values differ, the first at " + std::to_string(check->firstMismatch)));
    }
    if (messages > 0)
        return fail("demo", host::Error::runtime(std::to_string(messages) + " Vulkan validation messages (see above)"));
    gpu->reset(); // the model stage opens its own context
    if (parsed->has("self-check-only")) {
        std::cout << timingTable(hctx->timings());
        std::cout << "walkscan demo: outputs in " << std::filesystem::absolute(out).string() << "\n";
        return EXIT_OK;
    }

    // 3. The built-in scene, scanned.
    const std::string sceneName = parsed->getOr("scene", "office");
    auto scene = scenes::loadPreset(*hctx, sceneName);
    if (!scene) return fail("demo", scene.error());
    auto scan = scenes::scanScene(*hctx, scenes::ScanConfig{}, *scene); // times itself ("scan: ...")
    if (!scan) return fail("demo", scan.error());
    std::cout << "scene " << sceneName << ": " << scan->cloud.size() << " points from " << scene->stations.size()
              << " stations\n";

    // 4.–7. The main job.
    host::PipelineConfig cfg;
    host::MainJob job;
    job.out = out;
    job.cloud = &scan->cloud;
    job.sceneName = "built-in scene '" + sceneName + "' (simulated laser scan)";
    auto device = host::parseDevice(parsed->getOr("device", "auto"));
    cfg.model.device = device ? *device : host::Device::Auto;
    // The demo pair: the scene's first reachable start/goal pair that needs no stairs, or the one given.
    const scenes::PairSpec* pair = nullptr;
    for (const auto& p : scene->truth.pairs) {
        bool stairs = false;
        for (const auto& r : p.routes) stairs = stairs || r.stairs;
        if (p.reachable && !stairs) {
            pair = &p;
            break;
        }
    }
    glm::dvec3 start = pair ? pair->start : glm::dvec3(0), goal = pair ? pair->goal : glm::dvec3(0);
    if (auto s = parsed->get("start")) {
        auto v = host::parseVec3(*s, "--start");
        if (!v) return fail("demo", v.error());
        start = *v;
    }
    if (auto g = parsed->get("goal")) {
        auto v = host::parseVec3(*g, "--goal");
        if (!v) return fail("demo", v.error());
        goal = *v;
    }
    if (!pair && !(parsed->has("start") && parsed->has("goal")))
        return fail("demo",
                    host::Error::badInput("scene '" + sceneName + "' has no demo pair: give --start and --goal"));
    auto query = host::makeRouteQuery(start, goal, parsed->getOr("profile", "adult"), "shortest");
    if (!query) return fail("demo", query.error());
    job.walks.push_back({*query, "builtin", 0, {}, {}});
    if (pair) job.notes.push_back("Route: " + pair->name + ".");
    // A second walk takes the scene's first stair pair up, and back down (folders stairs-up and stairs-down).
    if (!parsed->has("start") && !parsed->has("goal"))
        for (const auto& p : scene->truth.pairs) {
            bool stairs = false;
            for (const auto& r : p.routes) stairs = stairs || r.stairs;
            if (!p.reachable || !stairs) continue;
            auto up = host::makeRouteQuery(p.start, p.goal, parsed->getOr("profile", "adult"), "shortest");
            auto down = host::makeRouteQuery(p.goal, p.start, parsed->getOr("profile", "adult"), "shortest");
            if (!up || !down) break;
            job.walks.push_back({*up, "builtin", 0, "stairs-up", p.name + " (up the stairs)"});
            job.walks.push_back({*down, "builtin", 0, "stairs-down", p.name + ", back (down the stairs)"});
            break;
        }
    job.notes.push_back("The built-in reference gait is made by walkscan from published normal-gait joint angles "
                        "(Perry & Burnfield 2010); see host/gait/README.md.");
    return runMainJob(*hctx, "demo", cfg, std::move(job));
}

} // namespace cli
