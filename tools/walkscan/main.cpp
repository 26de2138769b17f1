// walkscan: scans of buildings to walkable models, and digital humans walking through them.
#include "cli.h"
#include "commands.h"

#include "walkscan/version.h"

#include <cstring>
#include <iostream>
#include <string>
#include <vector>

namespace {

const cli::CommandEntry COMMANDS[] = {
    {"info", "devices, limits and library versions", cli::cmdInfo},
    {"demo", "the main job on the built-in default scene", cli::cmdDemo},
    {"run", "every stage in order: scans to a walk and its report", cli::cmdRun},
    {"scene", "simulated laser scans of built-in scenes and meshes, with truth", cli::cmdScene},
    {"subjects", "gait database subjects with speed, stride and cadence", cli::cmdSubjects},
    {"register", "scans without poses aligned: a pose, overlap and residual per scan", cli::cmdRegister},
    {"model", "scans to an environment model (points, normals, walk surfaces)", cli::cmdModel},
    {"graph", "summary of a model's navigation graph: nodes, edges, components, barriers", cli::cmdGraph},
    {"route", "candidate paths, the chosen one and its pelvis trajectory", cli::cmdRoute},
    {"walk", "a digital human walks from start to goal through a model", cli::cmdWalk},
    {"batch", "many walks from a CSV manifest, resumable, with a summary", cli::cmdBatch},
    {"audit", "a model measured against an accessibility standard (ADA, DIN, Japan)", cli::cmdAudit},
    {"validate", "the micro level on flat ground against a target clip", cli::cmdValidate},
};

void printUsage(std::ostream& os) {
    os << "usage: walkscan [--version] [--help] <command> [options]\n\ncommands:\n";
    for (const auto& c : COMMANDS) {
        os << "  " << c.name << std::string(12 - std::strlen(c.name), ' ') << c.summary << "\n";
    }
    os << "\n'walkscan <command> --help' describes a command.\n"
          "exit codes: 0 success, 1 runtime failure, 2 bad usage or bad input\n";
}

} // namespace

int main(int argc, char** argv) {
    std::vector<std::string> args(argv + 1, argv + argc);
    if (args.empty()) {
        printUsage(std::cerr);
        return cli::EXIT_USAGE;
    }
    if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
        printUsage(std::cout);
        return cli::EXIT_OK;
    }
    if (args[0] == "--version") {
        std::cout << "walkscan " << WALKSCAN_VERSION << "\n";
        return cli::EXIT_OK;
    }
    for (const auto& c : COMMANDS) {
        if (args[0] == c.name) {
            try {
                return c.run(std::span<const std::string>(args).subspan(1));
            } catch (const std::exception& e) {
                // A last line of defence: module boundaries should already turn exceptions into errors.
                std::cerr << "walkscan " << c.name << ": error: " << e.what() << "\n";
                return cli::EXIT_RUNTIME;
            }
        }
    }
    std::cerr << "walkscan: error: unknown command '" << args[0] << "'\n";
    printUsage(std::cerr);
    return cli::EXIT_USAGE;
}
