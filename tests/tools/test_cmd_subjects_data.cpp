// `walkscan subjects` on the shared mocap folder with the repository's manifest (label `data`).
#include "test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

struct Run {
    int code = -1;
    std::string out;
};

// Runs the walkscan binary with arguments; stdout is captured, stderr goes to a file returned in `err`.
Run walkscan(const std::string& args, std::string* err = nullptr) {
    // One stderr file per process and call: ctest runs the tests of this file in parallel processes.
    static int calls = 0;
    const fs::path errFile = fs::temp_directory_path() / ("walkscan-test-subjects-" + std::to_string(getpid()) + "-" +
                                                          std::to_string(++calls) + ".err");
    const std::string cmd = std::string("'") + WALKSCAN_BIN + "' " + args + " 2>'" + errFile.string() + "'";
    Run r;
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
    fs::remove(errFile);
    return r;
}

} // namespace

TEST(CmdSubjectsData, ListsTheMocapDatabaseFromItsManifest) {
    const fs::path mocap = testsupport::dataFile("mocap");
    WS_REQUIRE_DATA(mocap / "bandai/dataset-2_walk_normal_001.bvh");
    const fs::path out = testsupport::scratchDir("cmd-subjects-out");
    auto r = walkscan("subjects '" + mocap.string() + "' --manifest '" + WALKSCAN_TEST_SOURCE_DIR +
                      "/data/mocap_manifest.json' --json -o '" + out.string() + "'");
    ASSERT_EQ(r.code, 0);
    auto j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j["subjects"].size(), 22u);
    for (const auto& s : j["subjects"]) {
        EXPECT_TRUE(s["speed_mps"].is_number()) << s["id"];
        EXPECT_LT(s["retarget_rms_mm"].get<double>(), 10.0) << s["id"];
        EXPECT_TRUE(fs::exists(s["motion_bvh"].get<std::string>()));
        EXPECT_TRUE(fs::exists(s["angles_csv"].get<std::string>()));
    }
}
