#pragma once
// Shared plumbing of the walkscan subcommands: option parsing, help text, exit codes, a console build context with
// progress bars, and the per-stage timing table. Subcommands stay thin: parse, call a stage, print.

#include "core/context.h"
#include "core/result.h"

#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace cli {

/// Exit codes of every subcommand.
constexpr int EXIT_OK = 0;
constexpr int EXIT_RUNTIME = 1;
constexpr int EXIT_USAGE = 2;

struct Option {
    std::string name;      ///< long name without dashes, e.g. "voxel"
    std::string valueName; ///< empty for a flag, else shown in help, e.g. "M"
    std::string help;
    bool repeatable = false;
    char shortName = 0; ///< e.g. 'o' for -o
};

struct CommandSpec {
    std::string name;        ///< "model"
    std::string usage;       ///< "SCAN... -o MODEL [options]"
    std::string summary;     ///< one line
    std::string description; ///< a paragraph, may be empty
    std::vector<Option> options;
    size_t minPositional = 0;
    size_t maxPositional = 0; ///< SIZE_MAX for any number
};

class ParsedArgs {
  public:
    std::vector<std::string> positional;
    bool has(const std::string& name) const { return m_values.count(name) != 0; }
    std::optional<std::string> get(const std::string& name) const;
    std::vector<std::string> all(const std::string& name) const;
    std::string getOr(const std::string& name, std::string fallback) const;
    /// Finite double option, or `fallback` when absent; errors name the option.
    host::Result<double> number(const std::string& name, double fallback) const;
    void set(const std::string& name, std::string value) { m_values[name].push_back(std::move(value)); }

  private:
    std::map<std::string, std::vector<std::string>> m_values;
};

/// Parses args (after the subcommand name). `--help` and `-h` set the "help" flag; every spec gets it implicitly.
host::Result<ParsedArgs> parseArgs(const CommandSpec& spec, std::span<const std::string> args);
std::string helpText(const CommandSpec& spec);

/// Parses, and on --help prints help and returns EXIT_OK through `exitCode`; on a usage error prints it with a hint.
/// Returns nullopt when the command should return `exitCode` right away.
std::optional<ParsedArgs> parseOrExit(const CommandSpec& spec, std::span<const std::string> args, int& exitCode);

/// Prints "walkscan <cmd>: error: ..." to stderr and returns the exit code for the error's kind.
int fail(const std::string& command, const host::Error& error);

/// A context that logs to stderr and draws a progress bar per stage on a terminal, plain lines otherwise.
/// `quiet` keeps info logs and progress off stderr (used with --json so stdout stays machine-readable).
std::unique_ptr<host::Context> makeConsoleContext(bool quiet, bool verbose = false);

/// The per-stage timing table (stage, seconds, share), like the method paper's Table 1.
std::string timingTable(const std::vector<host::StageTiming>& timings, const std::string& title = "stage timings");

} // namespace cli
