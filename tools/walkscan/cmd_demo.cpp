// The main job on the built-in default scene. Each pipeline stage extends it as it lands.
#include "cli.h"
#include "commands.h"
#include "versions.h"

#include <filesystem>
#include <fstream>
#include <iostream>

namespace cli {

int cmdDemo(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "demo", "[-o DIR]", "Run the main job on the built-in default scene and write its outputs to DIR.", "",
        {{"output", "DIR", "output folder (default: walkscan-demo)", false, 'o'}}, 0, 0};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    const std::filesystem::path out = parsed->getOr("output", "walkscan-demo");
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec) return fail("demo", host::Error::runtime("cannot create output folder '" + out.string() + "': " + ec.message()));

    nlohmann::json summary;
    summary["versions"] = libraryVersions();
    std::ofstream(out / "summary.json") << summary.dump(2) << "\n";
    std::cout << "walkscan demo: outputs in " << std::filesystem::absolute(out).string() << "\n";
    return EXIT_OK;
}

} // namespace cli
