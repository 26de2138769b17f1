#pragma once
// The walkscan subcommands. Each lives in its own cmd_<name>.cpp and is listed once in main.cpp.

#include <span>
#include <string>

namespace cli {

using CommandFn = int (*)(std::span<const std::string> args);

struct CommandEntry {
    const char* name;
    const char* summary;
    CommandFn run;
};

int cmdInfo(std::span<const std::string> args);
int cmdDemo(std::span<const std::string> args);
int cmdRun(std::span<const std::string> args);
int cmdScene(std::span<const std::string> args);
int cmdSubjects(std::span<const std::string> args);
int cmdModel(std::span<const std::string> args);
int cmdGraph(std::span<const std::string> args);
int cmdRoute(std::span<const std::string> args);
int cmdValidate(std::span<const std::string> args);
int cmdWalk(std::span<const std::string> args);
int cmdBatch(std::span<const std::string> args);
int cmdAudit(std::span<const std::string> args);
int cmdRegister(std::span<const std::string> args);

} // namespace cli
