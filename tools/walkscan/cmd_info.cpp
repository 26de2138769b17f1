#include "cli.h"
#include "commands.h"
#include "versions.h"

#include <iostream>

namespace cli {

int cmdInfo(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "info", "[--json]", "Print the library versions walkscan was built with.", "",
        {{"json", "", "print JSON instead of text"}}, 0, 0};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;

    nlohmann::json j;
    j["versions"] = libraryVersions();
    if (parsed->has("json")) {
        std::cout << j.dump(2) << "\n";
        return EXIT_OK;
    }
    std::cout << "libraries:\n";
    for (auto& [k, v] : j["versions"].items()) std::cout << "  " << k << ": " << v.get<std::string>() << "\n";
    return EXIT_OK;
}

} // namespace cli
