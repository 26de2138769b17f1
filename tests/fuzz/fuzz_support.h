#pragma once
// Shared by the libFuzzer harnesses: a private scratch folder for readers that take a path, and the split of one
// fuzz input into several files. The harnesses call only the readers' public functions; a reader that returns an
// error is fine, a crash, a sanitizer report or an uncaught exception is a finding.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace fuzzsupport {

/// A folder of this process's own under $TMPDIR (or /tmp), made on first use and removed at exit.
inline const std::filesystem::path& scratchDir() {
    static const std::filesystem::path dir = [] {
        const char* tmp = std::getenv("TMPDIR");
        std::filesystem::path d =
            std::filesystem::path(tmp && *tmp ? tmp : "/tmp") / ("walkscan-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(d);
        std::atexit([] {
            std::error_code ec;
            std::filesystem::remove_all(scratchDir(), ec);
        });
        return d;
    }();
    return dir;
}

/// Writes `size` bytes to `name` in the scratch folder (replacing it) and returns its path.
inline std::filesystem::path writeScratch(const std::string& name, const uint8_t* data, size_t size) {
    const auto path = scratchDir() / name;
    std::ofstream(path, std::ios::binary | std::ios::trunc)
        .write(reinterpret_cast<const char*>(data), std::streamsize(size));
    return path;
}

/// Separates the files of one fuzz input (tools/ci_checks.sh joins seed files with it).
inline constexpr std::string_view FILE_SEPARATOR = "\n--walkscan-fuzz-next-file--\n";

/// Splits the input at FILE_SEPARATOR into exactly `parts` pieces (the missing ones empty, the last takes the rest).
inline std::vector<std::string_view> splitInput(const uint8_t* data, size_t size, size_t parts) {
    std::string_view rest(reinterpret_cast<const char*>(data), size);
    std::vector<std::string_view> out;
    while (out.size() + 1 < parts) {
        const size_t at = rest.find(FILE_SEPARATOR);
        if (at == std::string_view::npos) break;
        out.push_back(rest.substr(0, at));
        rest.remove_prefix(at + FILE_SEPARATOR.size());
    }
    out.push_back(rest);
    out.resize(parts);
    return out;
}

} // namespace fuzzsupport
