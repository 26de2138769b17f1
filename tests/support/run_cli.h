#pragma once
// Runs the walkscan binary (WALKSCAN_BIN, defined by the test's CMake target) as a user would: stdout captured,
// stderr optionally captured through a file of its own per process and call (ctest runs tests in parallel).

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace testsupport {

struct CliRun {
    int code = -1;   ///< exit code, -1 when the program did not exit normally
    std::string out; ///< stdout
};

/// `args` is passed to the shell as written (quote paths yourself).
inline CliRun runWalkscan(const std::string& args, std::string* err = nullptr) {
    static int calls = 0;
    const std::filesystem::path errFile =
        std::filesystem::temp_directory_path() /
        ("walkscan-test-" + std::to_string(getpid()) + "-" + std::to_string(++calls) + ".err");
    const std::string cmd = std::string("'") + WALKSCAN_BIN + "' " + args + " 2>'" + errFile.string() + "'";
    CliRun r;
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return r;
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
    const int status = pclose(p);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (err) {
        std::ifstream in(errFile);
        std::ostringstream ss;
        ss << in.rdbuf();
        *err = ss.str();
    }
    std::filesystem::remove(errFile);
    return r;
}

} // namespace testsupport
