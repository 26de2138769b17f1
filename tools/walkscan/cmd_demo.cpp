// The main job on the built-in default scene. Each pipeline stage extends it as it lands.
#include "cli.h"
#include "commands.h"
#include "gpu_report.h"
#include "versions.h"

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
        "[-o DIR] [--device auto|gpu|cpu|NAME]",
        "Run the main job on the built-in default scene and write its outputs to DIR.",
        "Steps so far: 1. choose the Vulkan device and report it; 2. a compute self-check (a prefix sum of 10^7 "
        "values on the device against the CPU). DIR/summary.json holds the versions, the device report and the "
        "self-check with its timings.",
        {{"output", "DIR", "output folder (default: walkscan-demo)", false, 'o'},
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

    std::cout << timingTable(hctx->timings());
    std::cout << "walkscan demo: outputs in " << std::filesystem::absolute(out).string() << "\n";
    if (!check->isMatch) {
        return fail("demo",
                    host::Error::runtime("the compute self-check failed: " + std::to_string(check->mismatches) +
                                         " values differ, the first at " + std::to_string(check->firstMismatch)));
    }
    if (messages > 0)
        return fail("demo", host::Error::runtime(std::to_string(messages) + " Vulkan validation messages (see above)"));
    return EXIT_OK;
}

} // namespace cli
