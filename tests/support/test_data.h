#pragma once
// Where tests find ../shared/data, and a visible skip when it is absent. Tests that use it carry the CTest label
// `data`.

#include "walkscan/version.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <unistd.h>

namespace testsupport {

/// The shared data folder: $WALKSCAN_DATA if set, else ../shared/data beside the source tree.
inline std::filesystem::path dataDir() {
    if (const char* env = std::getenv("WALKSCAN_DATA"); env && *env) return env;
    return WALKSCAN_DATA_DIR_DEFAULT;
}

/// Path of a file under the data folder.
inline std::filesystem::path dataFile(const std::string& relative) {
    return dataDir() / relative;
}

/// A scratch folder for one test, emptied first. Its name carries the process id: CTest runs each test case as its
/// own process, in parallel, and cases of one file that shared a folder emptied it under each other.
inline std::filesystem::path scratchDir(const std::string& name) {
    auto dir = std::filesystem::temp_directory_path() / ("walkscan-test-" + name + "-" + std::to_string(getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

} // namespace testsupport

/// Skips the current test with a visible message when a shared-data file is missing.
#define WS_REQUIRE_DATA(path)                                                                                          \
    do {                                                                                                               \
        if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared data absent, skipping: " << (path).string();       \
    } while (0)
