// `walkscan model` as a user runs it: exit codes, the JSON summary, the model folder.
#include "test_data.h"

#include <nlohmann/json.hpp>

#include "run_cli.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <random>
#include <sys/wait.h>

namespace {

using Run = testsupport::CliRun;

Run run(const std::string& args) { return testsupport::runWalkscan(args); }

// A 2 × 2 m floor and a 2 m high wall, 2500 points/m², with two NaN rows.
std::filesystem::path writeScan(const std::filesystem::path& dir) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0, 2);
    std::ofstream f(dir / "scan.xyz");
    for (int i = 0; i < 10000; ++i) f << u(rng) << " " << u(rng) << " 0\n";
    for (int i = 0; i < 10000; ++i) f << u(rng) << " 0 " << u(rng) << "\n";
    f << "nan 1 1\n1 nan 1\n";
    return dir / "scan.xyz";
}

} // namespace

TEST(CmdModel, JsonSummaryAndModelFolder) {
    const auto dir = testsupport::scratchDir("cmd-model");
    const auto scan = writeScan(dir);
    auto r = run("model " + scan.string() + " -o " + (dir / "m").string() +
                 " --voxel 0.05 --origin scan.xyz=1,1,1 --device cpu --json");
    ASSERT_EQ(r.code, 0) << r.out;
    auto j = nlohmann::json::parse(r.out, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << "stdout is only JSON: " << r.out;
    EXPECT_EQ(j["points_in"], 20002);
    EXPECT_EQ(j["points_dropped"]["total"], 2);
    EXPECT_EQ(j["points_dropped"]["reasons"]["nan"], 2);
    EXPECT_GT(j["voxels"].get<int>(), 2000);
    EXPECT_GT(j["walk_points"].get<int>(), 1000);
    ASSERT_EQ(j["surfaces"]["count"], 1) << "the floor; the wall is no walk surface";
    EXPECT_NEAR(j["surfaces"]["list"][0]["area_m2"].get<double>(), 4.0, 0.4);
    for (const char* s : {"read", "grid", "downsample", "normals", "classify", "surfaces", "total"})
        EXPECT_TRUE(j["timings_s"].contains(s)) << s;
    EXPECT_EQ(j["device"], "cpu");
    for (const char* f : {"points.ply", "grid.vdb", "model.json"})
        EXPECT_TRUE(std::filesystem::exists(dir / "m" / f)) << f;

    auto table = run("model " + scan.string() + " -o " + (dir / "m2").string() + " --density 400");
    ASSERT_EQ(table.code, 0);
    EXPECT_NE(table.out.find("stage timings"), std::string::npos);
    EXPECT_NE(table.out.find("normals"), std::string::npos);
}

TEST(CmdModel, BadInputExitsWithTwo) {
    const auto dir = testsupport::scratchDir("cmd-model-bad");
    const auto scan = writeScan(dir);
    std::ofstream(dir / "scan.e57") << "x";
    const std::string out = " -o " + (dir / "m").string();
    EXPECT_EQ(run("model " + (dir / "scan.e57").string() + out).code, 2) << "unknown extension";
    EXPECT_EQ(run("model " + (dir / "absent.ply").string() + out).code, 2);
    EXPECT_EQ(run("model " + scan.string()).code, 2) << "no -o";
    EXPECT_EQ(run("model " + scan.string() + out + " --voxel 0.05 --density 100").code, 2);
    EXPECT_EQ(run("model " + scan.string() + out + " --voxel -1").code, 2);
    EXPECT_EQ(run("model " + scan.string() + out + " --max-slope 95").code, 2);
    EXPECT_EQ(run("model " + scan.string() + out + " --device tpu").code, 2);
    std::string err;
    EXPECT_EQ(testsupport::runWalkscan("model " + scan.string() + out + " --wide-normal-factor 0.5", &err).code, 2);
    EXPECT_NE(err.find("--wide-normal-factor must be at least 1"), std::string::npos) << err;
    EXPECT_EQ(run("model " + scan.string() + out + " --transform other.xyz=t.txt").code, 2);
    EXPECT_EQ(run("model " + scan.string() + out + " --origin scan.xyz=1,2").code, 2);
    std::ofstream(dir / "empty.xyz") << "";
    EXPECT_EQ(run("model " + (dir / "empty.xyz").string() + out).code, 2) << "an empty cloud";
    EXPECT_EQ(run("model --help").code, 0);
}
