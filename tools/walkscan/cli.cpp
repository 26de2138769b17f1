#include "cli.h"

#include "core/parse.h"

#include <cstdio>
#include <iostream>
#include <mutex>
#include <sstream>
#include <unistd.h>

namespace cli {

std::optional<std::string> ParsedArgs::get(const std::string& name) const {
    auto it = m_values.find(name);
    if (it == m_values.end() || it->second.empty()) return std::nullopt;
    return it->second.back();
}

std::vector<std::string> ParsedArgs::all(const std::string& name) const {
    auto it = m_values.find(name);
    return it == m_values.end() ? std::vector<std::string>{} : it->second;
}

std::string ParsedArgs::getOr(const std::string& name, std::string fallback) const {
    auto v = get(name);
    return v ? *v : std::move(fallback);
}

host::Result<double> ParsedArgs::number(const std::string& name, double fallback) const {
    auto v = get(name);
    if (!v) return fallback;
    return host::parseDouble(*v, "--" + name);
}

host::Result<ParsedArgs> parseArgs(const CommandSpec& spec, std::span<const std::string> args) {
    ParsedArgs out;
    auto findLong = [&](const std::string& n) -> const Option* {
        for (const auto& o : spec.options)
            if (o.name == n) return &o;
        return nullptr;
    };
    auto findShort = [&](char c) -> const Option* {
        for (const auto& o : spec.options)
            if (o.shortName == c) return &o;
        return nullptr;
    };
    bool onlyPositional = false;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (onlyPositional || a.size() < 2 || a[0] != '-' || (a[1] >= '0' && a[1] <= '9') || a[1] == '.') {
            out.positional.push_back(a);
            continue;
        }
        if (a == "--") {
            onlyPositional = true;
            continue;
        }
        if (a == "--help" || a == "-h") {
            out.set("help", "1");
            continue;
        }
        const Option* opt = nullptr;
        std::string value;
        bool hasInlineValue = false;
        if (a.rfind("--", 0) == 0) {
            std::string name = a.substr(2);
            auto eq = name.find('=');
            if (eq != std::string::npos) {
                value = name.substr(eq + 1);
                name = name.substr(0, eq);
                hasInlineValue = true;
            }
            opt = findLong(name);
            if (!opt) return host::Error::badInput("unknown option '--" + name + "'");
        } else {
            if (a.size() != 2) return host::Error::badInput("unknown option '" + a + "'");
            opt = findShort(a[1]);
            if (!opt) return host::Error::badInput("unknown option '" + a + "'");
        }
        if (opt->valueName.empty()) {
            if (hasInlineValue) return host::Error::badInput("option '--" + opt->name + "' takes no value");
            value = "1";
        } else if (!hasInlineValue) {
            if (i + 1 >= args.size())
                return host::Error::badInput("option '--" + opt->name + "' needs a value " + opt->valueName);
            value = args[++i];
        }
        if (!opt->repeatable && out.has(opt->name))
            return host::Error::badInput("option '--" + opt->name + "' given more than once");
        out.set(opt->name, value);
    }
    if (!out.has("help")) {
        if (out.positional.size() < spec.minPositional)
            return host::Error::badInput("missing argument; usage: walkscan " + spec.name + " " + spec.usage);
        if (out.positional.size() > spec.maxPositional)
            return host::Error::badInput("unexpected argument '" + out.positional[spec.maxPositional] + "'");
    }
    return out;
}

std::string helpText(const CommandSpec& spec) {
    std::ostringstream s;
    s << "usage: walkscan " << spec.name << " " << spec.usage << "\n\n" << spec.summary << "\n";
    if (!spec.description.empty()) s << "\n" << spec.description << "\n";
    s << "\noptions:\n";
    auto line = [&](const std::string& left, const std::string& help) {
        s << "  " << left;
        if (left.size() < 26)
            s << std::string(26 - left.size(), ' ');
        else
            s << "\n" << std::string(28, ' ');
        s << help << "\n";
    };
    for (const auto& o : spec.options) {
        std::string left = o.shortName ? std::string("-") + o.shortName + ", " : std::string();
        left += "--" + o.name;
        if (!o.valueName.empty()) left += " " + o.valueName;
        line(left, o.help + (o.repeatable ? " (repeatable)" : ""));
    }
    line("-h, --help", "show this help");
    return s.str();
}

std::optional<ParsedArgs> parseOrExit(const CommandSpec& spec, std::span<const std::string> args, int& exitCode) {
    auto parsed = parseArgs(spec, args);
    if (!parsed) {
        std::cerr << "walkscan " << spec.name << ": error: " << parsed.error().message << "\n"
                  << "try 'walkscan " << spec.name << " --help'\n";
        exitCode = EXIT_USAGE;
        return std::nullopt;
    }
    if (parsed->has("help")) {
        std::cout << helpText(spec);
        exitCode = EXIT_OK;
        return std::nullopt;
    }
    return std::move(parsed).value();
}

int fail(const std::string& command, const host::Error& error) {
    // Control characters but newline and tab (an escape sequence echoed from a file, say) are printed escaped.
    std::string text;
    for (unsigned char c : error.message)
        text += ((c < 0x20 && c != '\n' && c != '\t') || c == 0x7f)
                    ? "\\x" + std::string(1, "0123456789abcdef"[c >> 4]) + "0123456789abcdef"[c & 15]
                    : std::string(1, char(c));
    std::cerr << "walkscan " << command << ": error: " << text << "\n";
    return error.code == host::ErrorCode::BadInput ? EXIT_USAGE : EXIT_RUNTIME;
}

namespace {
struct ConsoleState {
    std::mutex mutex;
    bool isTty = false;
    std::string currentStage;
    int lastPercent = -1;
    bool barOpen = false;
};
} // namespace

std::unique_ptr<host::Context> makeConsoleContext(bool quiet, bool verbose) {
    auto state = std::make_shared<ConsoleState>();
    state->isTty = isatty(STDERR_FILENO) != 0;
    auto log = [state, quiet, verbose](host::LogLevel level, std::string_view msg) {
        if (level == host::LogLevel::Debug && !verbose) return;
        if (quiet && level == host::LogLevel::Info) return;
        std::lock_guard lock(state->mutex);
        if (state->barOpen) {
            std::fputc('\n', stderr);
            state->barOpen = false;
        }
        const char* prefix = level == host::LogLevel::Warning ? "warning: "
                             : level == host::LogLevel::Error ? "error: "
                                                              : "";
        std::fprintf(stderr, "%s%.*s\n", prefix, static_cast<int>(msg.size()), msg.data());
    };
    auto progress = [state, quiet](std::string_view stage, double fraction) {
        if (quiet) return;
        std::lock_guard lock(state->mutex);
        int percent = static_cast<int>(fraction * 100.0);
        bool newStage = state->currentStage != stage;
        if (newStage) {
            if (state->barOpen) {
                std::fputc('\n', stderr);
                state->barOpen = false;
            }
            state->currentStage = std::string(stage);
            state->lastPercent = -1;
        }
        if (state->isTty) {
            if (percent == state->lastPercent) return;
            constexpr int WIDTH = 30;
            int filled = percent * WIDTH / 100;
            std::fprintf(stderr, "\r%-14.*s [%s%s] %3d%%", static_cast<int>(stage.size()), stage.data(),
                         std::string(static_cast<size_t>(filled), '#').c_str(),
                         std::string(static_cast<size_t>(WIDTH - filled), '.').c_str(), percent);
            state->barOpen = percent < 100;
            if (percent >= 100) std::fputc('\n', stderr);
            std::fflush(stderr);
        } else {
            // Plain lines at each quarter so logs stay short.
            int quarter = percent / 25;
            if (quarter == state->lastPercent) return;
            std::fprintf(stderr, "%.*s: %d%%\n", static_cast<int>(stage.size()), stage.data(), quarter * 25);
        }
        state->lastPercent = state->isTty ? percent : percent / 25;
    };
    return std::make_unique<host::Context>(log, progress);
}

std::string timingTable(const std::vector<host::StageTiming>& timings, const std::string& title) {
    double total = 0;
    size_t width = 5;
    for (const auto& t : timings) {
        if (!t.isPhase()) total += t.seconds; // a phase is inside its stage's time
        width = std::max(width, t.stage.size() + 2);
    }
    std::ostringstream s;
    char buf[256];
    s << title << "\n";
    std::snprintf(buf, sizeof buf, "  %-*s %10s %7s\n", static_cast<int>(width), "stage", "seconds", "share");
    s << buf;
    for (const auto& t : timings) {
        const std::string name = t.isPhase() ? "  " + t.stage : t.stage;
        std::snprintf(buf, sizeof buf, "  %-*s %10.4f %6.1f%%\n", static_cast<int>(width), name.c_str(), t.seconds,
                      total > 0 ? 100.0 * t.seconds / total : 0.0);
        s << buf;
    }
    std::snprintf(buf, sizeof buf, "  %-*s %10.4f\n", static_cast<int>(width), "total", total);
    s << buf;
    return s.str();
}

} // namespace cli
