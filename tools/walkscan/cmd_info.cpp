#include "cli.h"
#include "commands.h"
#include "gpu_report.h"
#include "versions.h"

#include "gpu/self_check.h"

#include <iostream>
#include <optional>

namespace cli {

int cmdInfo(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "info",
        "[--json] [--device auto|gpu|cpu|NAME] [--self-check]",
        "Print the Vulkan devices, the one walkscan chooses and why, its limits, and the library versions.",
        "Device choice prefers discrete > integrated > CPU (lavapipe); --device or the environment variable "
        "WALKSCAN_DEVICE forces one by type (gpu, discrete, integrated, virtual, cpu) or by a name substring. "
        "Exits with 1 when no usable Vulkan driver or device is found, saying what was tried.",
        {{"json", "", "print JSON instead of text"},
         {"self-check", "",
          "also run the full compute self-check: a prefix sum of 10^7 values on the device against the CPU "
          "(exit 1 when they differ; 'walkscan demo' runs a quick one of 65,536)"},
         {"device", "auto|gpu|cpu|NAME", "force a device by type or name substring (default: WALKSCAN_DEVICE, auto)"}},
        0,
        0};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    const bool isJson = parsed->has("json");

    nlohmann::json j;
    j["versions"] = libraryVersions();
    auto ctx = gpu::Context::create(contextOptions(parsed->get("device")));
    if (ctx)
        j["vulkan"] = deviceReportJson(**ctx);
    else
        j["vulkan"] = {{"error", ctx.error().message}};

    std::optional<gpu::SelfCheck> check;
    if (ctx && parsed->has("self-check")) {
        host::Context quiet;
        auto run = gpu::runSelfCheck(quiet, **ctx, {gpu::SELF_CHECK_FULL_VALUES});
        if (!run) return fail("info", run.error());
        check = *run;
        j["self_check"] = selfCheckJson(*check);
    }

    if (isJson) {
        std::cout << j.dump(2) << "\n";
    } else {
        if (ctx) std::cout << deviceReportText(**ctx);
        std::cout << "libraries:\n";
        for (auto& [k, v] : j["versions"].items()) std::cout << "  " << k << ": " << v.get<std::string>() << "\n";
        if (check) std::cout << selfCheckText(*check);
    }
    if (!ctx) return fail("info", ctx.error());
    if (check && !check->isMatch)
        return fail("info",
                    host::Error::runtime("the compute self-check failed: " + std::to_string(check->mismatches) +
                                         " values differ, the first at " + std::to_string(check->firstMismatch)));
    if (std::uint32_t n = (*ctx)->validationMessageCount(); n > 0)
        return fail("info", host::Error::runtime(std::to_string(n) + " Vulkan validation messages (see above)"));
    return EXIT_OK;
}

} // namespace cli
