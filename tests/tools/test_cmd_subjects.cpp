// `walkscan subjects` as a user runs it: exit codes for bad clips and the JSON listing.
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

const char* HEADER = "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation "
                     "Xrotation Yrotation\n\tJOINT Spine\n\t{\n\t\tOFFSET 0 20 0\n\t\tCHANNELS 3 Zrotation Xrotation "
                     "Yrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 60 0\n\t\t}\n\t}\n}\nMOTION\n";

} // namespace

TEST(CmdSubjects, BuiltInGaitListsAsJson) {
    auto r = walkscan("subjects --json");
    ASSERT_EQ(r.code, 0);
    auto j = nlohmann::json::parse(r.out); // stdout holds the JSON and nothing else
    ASSERT_EQ(j["subjects"].size(), 1u);
    EXPECT_EQ(j["subjects"][0]["id"], "builtin");
    EXPECT_NEAR(j["subjects"][0]["cadence_spm"].get<double>(), 110.0, 1.0);
    EXPECT_GT(j["subjects"][0]["speed_mps"].get<double>(), 0.8);
    EXPECT_GT(j["subjects"][0]["stride_m"].get<double>(), 1.0);
}

TEST(CmdSubjects, BadClipsExitWithCodeTwoAndNameTheFile) {
    const fs::path dir = testsupport::scratchDir("cmd-subjects-bad");
    struct Case {
        std::string file, content, expect;
    };
    std::string c3d(1024, '\0');
    c3d[0] = 2, c3d[1] = 0x50, c3d[512 + 1] = 0x50, c3d[512 + 2] = 1, c3d[512 + 3] = 99; // unknown processor
    const std::vector<Case> cases = {
        {"truncated.bvh", std::string(HEADER).substr(0, 60), "truncated"},
        {"mismatch.bvh",
         std::string(HEADER) + "Frames: 2\nFrame Time: 0.1\n0 90 0 0 0 0 0 0 0\n0 90 0 0 0 0 0\n0 0 0\n",
         "channel count mismatch"},
        {"empty.bvh", std::string(HEADER) + "Frames: 0\nFrame Time: 0.1\n", "zero frames"},
        {"noleg.bvh", std::string(HEADER) + "Frames: 2\nFrame Time: 0.1\n0 90 0 0 0 0 0 0 0\n0 90 1 0 0 0 0 0 0\n",
         "no recognisable legs"},
        {"params.c3d", c3d, "wrong parameter block"},
    };
    for (const auto& c : cases) {
        std::ofstream(dir / c.file, std::ios::binary) << c.content;
        std::string err;
        auto r = walkscan("subjects '" + (dir / c.file).string() + "'", &err);
        EXPECT_EQ(r.code, 2) << c.file << ": " << err;
        EXPECT_NE(err.find(c.file), std::string::npos) << err;
        EXPECT_NE(err.find(c.expect), std::string::npos) << err;
    }
    // A folder with one bad and no good clip still lists and reports the bad one with exit code 2.
    auto r = walkscan("subjects '" + dir.string() + "' --json");
    EXPECT_EQ(r.code, 2);
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["subjects"].size(), cases.size());
    // Usage errors are exit code 2 as well.
    EXPECT_EQ(walkscan("subjects /no/such/folder").code, 2);
    EXPECT_EQ(walkscan("subjects --bogus").code, 2);
}
