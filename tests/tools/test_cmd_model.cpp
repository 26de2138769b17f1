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

Run run(const std::string& args) {
    return testsupport::runWalkscan(args);
}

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

// `walkscan model A -o S`, then `walkscan model B -o S` where B yields no navigation graph: S holds B's model and no
// graph; before, A's graph.bin stayed and `walkscan graph S` reported it as B's.
TEST(CmdModel, AReusedFolderNeverMixesTwoModels) {
    const auto dir = testsupport::scratchDir("cmd-model-reuse");
    const auto scan = writeScan(dir);
    const std::string out = (dir / "S").string();
    ASSERT_EQ(run("model " + scan.string() + " -o " + out + " --voxel 0.05 --device cpu").code, 0);
    ASSERT_TRUE(std::filesystem::exists(dir / "S" / "graph.bin")) << "A has a navigation graph";
    std::filesystem::copy_file(dir / "S" / "graph.bin", dir / "graph-of-A.bin");
    std::ofstream(dir / "one.xyz") << "1 1 0\n";
    std::string err;
    ASSERT_EQ(
        testsupport::runWalkscan("model " + (dir / "one.xyz").string() + " -o " + out + " --device cpu", &err).code, 0)
        << err;
    EXPECT_NE(err.find("no navigation graph"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "S" / "graph.bin")) << "A's graph does not survive in B's folder";
    EXPECT_FALSE(std::filesystem::exists(dir / "S" / "graph.json"));
    auto model = nlohmann::json::parse(std::ifstream(dir / "S" / "model.json"));
    EXPECT_EQ(model["counts"]["points"], 1);
    EXPECT_EQ(model["inputs"][0], (dir / "one.xyz").string());
    // A's graph put back by hand is refused: it was built on another model.
    std::filesystem::copy_file(dir / "graph-of-A.bin", dir / "S" / "graph.bin");
    std::string graphErr;
    EXPECT_EQ(testsupport::runWalkscan("graph " + out, &graphErr).code, 2);
    EXPECT_NE(graphErr.find("graph.bin: built on another model"), std::string::npos) << graphErr;
}

// The output folder is checked before the pipeline runs: below a file it cannot be created (exit 2, at once).
TEST(CmdModel, AnOutputFolderThatCannotBeCreatedIsRefusedFirst) {
    const auto dir = testsupport::scratchDir("cmd-model-out");
    const auto scan = writeScan(dir);
    std::ofstream(dir / "file") << "x";
    std::string err;
    auto r = testsupport::runWalkscan("model " + scan.string() + " -o " + (dir / "file" / "m").string(), &err);
    EXPECT_EQ(r.code, 2) << err;
    EXPECT_NE(err.find("cannot write the model folder: " + (dir / "file").string() + " is not a folder"),
              std::string::npos)
        << err;
    EXPECT_EQ(err.find("stage"), std::string::npos) << "no stage ran: " << err;
}
