// `walkscan graph` as a user runs it: the summary of a model folder's graph, JSON on stdout, exit codes.
#include "building_scene.h"
#include "test_data.h"

#include "navgraph/graph_io.h"

#include <nlohmann/json.hpp>

#include "run_cli.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sys/wait.h>

namespace {

using Run = testsupport::CliRun;

Run run(const std::string& args) {
    return testsupport::runWalkscan(args);
}

std::filesystem::path graphFolder(const std::string& name) {
    const auto dir = testsupport::scratchDir(name);
    testsupport::BuildingScene scene(0.1);
    host::Context ctx;
    auto g = host::buildNavGraph(ctx, {}, scene.geometry.build());
    EXPECT_TRUE(g.ok());
    if (g.ok()) {
        EXPECT_TRUE(host::saveNavGraph(*g, dir).ok());
    }
    return dir;
}

} // namespace

TEST(CmdGraph, JsonSummaryCountsNodesEdgesComponentsAndBarriers) {
    const auto dir = graphFolder("cmd-graph");
    auto r = run("graph " + dir.string() + " --json");
    ASSERT_EQ(r.code, 0) << r.out;
    auto j = nlohmann::json::parse(r.out, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << "stdout is only JSON: " << r.out;
    auto g = host::loadNavGraph(dir);
    ASSERT_TRUE(g.ok());
    EXPECT_EQ(j["nodes"], g->nodes.size());
    EXPECT_EQ(j["edges"], g->edges.size());
    EXPECT_EQ(j["components"]["count"], g->componentCount);
    EXPECT_EQ(j["barriers"]["count"], g->barriers.size());
    EXPECT_EQ(j["barriers"]["by_kind"]["narrow_passage"], 1);
    auto text = run("graph " + dir.string());
    EXPECT_EQ(text.code, 0);
    EXPECT_NE(text.out.find("narrow_passage width"), std::string::npos) << text.out;
}

TEST(CmdGraph, BadInputExitsWithTwo) {
    EXPECT_EQ(run("graph /nonexistent/model").code, 2);
    const auto empty = testsupport::scratchDir("cmd-graph-empty");
    EXPECT_EQ(run("graph " + empty.string()).code, 2) << "a model folder without a graph";
    const auto dir = graphFolder("cmd-graph-version");
    std::fstream f(dir / "graph.bin", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(8);
    f.put(char(host::NavGraph::FORMAT_VERSION + 1));
    f.close();
    EXPECT_EQ(run("graph " + dir.string()).code, 2) << "a graph file from another version";
    EXPECT_EQ(run("graph").code, 2);
    EXPECT_EQ(run("graph --help").code, 0);
}
