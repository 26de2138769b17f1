// `walkscan subjects` on the shared mocap folder with the repository's manifest (label `data`).
#include "test_data.h"

#include "run_cli.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

using Run = testsupport::CliRun;

Run walkscan(const std::string& args, std::string* err = nullptr) {
    return testsupport::runWalkscan(args, err);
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
