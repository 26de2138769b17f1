// The graph in the model folder (graph.bin, graph.json) and the errors of bad input.
#include "building_scene.h"
#include "test_data.h"

#include "navgraph/graph_io.h"
#include "navgraph/navgraph.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

namespace {

host::NavGraph buildOffice(double voxel = 0.1) {
    testsupport::BuildingScene scene(voxel);
    host::Context ctx;
    auto g = host::buildNavGraph(ctx, host::NavGraphConfig{}, scene.geometry.build());
    EXPECT_TRUE(g.ok()) << (g.ok() ? "" : g.error().message);
    return g.ok() ? std::move(*g) : host::NavGraph{};
}

void expectSameGraph(const host::NavGraph& a, const host::NavGraph& b) {
    EXPECT_EQ(a.cellSize, b.cellSize);
    EXPECT_EQ(a.origin, b.origin);
    EXPECT_EQ(a.freeArea, b.freeArea);
    EXPECT_EQ(a.coveredArea, b.coveredArea);
    EXPECT_EQ(a.config.stepHeight, b.config.stepHeight);
    EXPECT_EQ(a.config.slopeLimit, b.config.slopeLimit);
    EXPECT_EQ(a.config.minPassageWidth, b.config.minPassageWidth);
    ASSERT_EQ(a.nodes.size(), b.nodes.size());
    for (size_t i = 0; i < a.nodes.size(); ++i) {
        EXPECT_EQ(a.nodes[i].position, b.nodes[i].position);
        EXPECT_EQ(a.nodes[i].radius, b.nodes[i].radius);
        EXPECT_EQ(a.nodes[i].height, b.nodes[i].height);
        EXPECT_EQ(a.nodes[i].surfaceId, b.nodes[i].surfaceId);
        EXPECT_EQ(a.nodes[i].layer, b.nodes[i].layer);
        EXPECT_EQ(a.nodes[i].component, b.nodes[i].component);
    }
    ASSERT_EQ(a.edges.size(), b.edges.size());
    for (size_t k = 0; k < a.edges.size(); ++k) {
        const auto &e = a.edges[k], &f = b.edges[k];
        EXPECT_EQ(e.a, f.a);
        EXPECT_EQ(e.b, f.b);
        EXPECT_EQ(e.length, f.length);
        EXPECT_EQ(e.minClearance, f.minClearance);
        EXPECT_EQ(e.stepUp, f.stepUp);
        EXPECT_EQ(e.stepDown, f.stepDown);
        EXPECT_EQ(e.slope, f.slope);
        EXPECT_EQ(e.isStair, f.isStair);
        EXPECT_EQ(e.barriers, f.barriers);
    }
    ASSERT_EQ(a.barriers.size(), b.barriers.size());
    for (size_t k = 0; k < a.barriers.size(); ++k) {
        EXPECT_EQ(a.barriers[k].kind, b.barriers[k].kind);
        EXPECT_EQ(a.barriers[k].position, b.barriers[k].position);
        EXPECT_EQ(a.barriers[k].value, b.barriers[k].value);
        EXPECT_EQ(a.barriers[k].extent, b.barriers[k].extent);
        EXPECT_EQ(a.barriers[k].edges, b.barriers[k].edges);
        EXPECT_EQ(a.barriers[k].nodes, b.barriers[k].nodes);
    }
    EXPECT_EQ(a.adjStart, b.adjStart);
    EXPECT_EQ(a.adjEdges, b.adjEdges);
    EXPECT_EQ(a.componentCount, b.componentCount);
}

TEST(NavGraphStorage, BinaryAndJsonLoadBackIdentically) {
    auto g = buildOffice();
    ASSERT_FALSE(g.nodes.empty());
    ASSERT_FALSE(g.barriers.empty());
    g.origin = {412345.125, 5412345.5, 87.25}; // survey coordinates must survive in double
    const auto dir = testsupport::scratchDir("navgraph-roundtrip");
    ASSERT_TRUE(host::saveNavGraph(g, dir).ok());
    auto bin = host::loadNavGraph(dir);
    ASSERT_TRUE(bin.ok()) << bin.error().message;
    expectSameGraph(g, *bin);
    auto json = host::loadNavGraphJson(dir);
    ASSERT_TRUE(json.ok()) << json.error().message;
    expectSameGraph(g, *json);
    // Compact: the binary file is several times smaller than the JSON.
    EXPECT_LT(std::filesystem::file_size(dir / "graph.bin") * 3, std::filesystem::file_size(dir / "graph.json"));
}

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::string s(std::filesystem::file_size(p), '\0');
    in.read(s.data(), std::streamsize(s.size()));
    return s;
}
void spit(const std::filesystem::path& p, const std::string& s) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out << s;
}

TEST(NavGraphStorage, AnotherVersionIsAClearError) {
    const auto dir = testsupport::scratchDir("navgraph-version");
    ASSERT_TRUE(host::saveNavGraph(buildOffice(), dir).ok());
    std::string bin = slurp(dir / "graph.bin");
    bin[8] = char(host::NavGraph::FORMAT_VERSION + 1); // the version follows the 8 magic bytes
    spit(dir / "graph.bin", bin);
    auto r = host::loadNavGraph(dir);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(r.error().message.find("graph.bin"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("version " + std::to_string(host::NavGraph::FORMAT_VERSION + 1)),
              std::string::npos)
        << r.error().message;

    auto j = nlohmann::json::parse(slurp(dir / "graph.json"));
    j["version"] = 7;
    spit(dir / "graph.json", j.dump());
    auto rj = host::loadNavGraphJson(dir);
    ASSERT_FALSE(rj.ok());
    EXPECT_EQ(rj.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(rj.error().message.find("version 7"), std::string::npos) << rj.error().message;
}

TEST(NavGraphStorage, TruncatedCorruptOrMissingFilesAreClearErrors) {
    const auto dir = testsupport::scratchDir("navgraph-corrupt");
    ASSERT_TRUE(host::saveNavGraph(buildOffice(), dir).ok());
    const std::string bin = slurp(dir / "graph.bin");
    for (size_t keep : {size_t(0), size_t(5), size_t(20), bin.size() / 2, bin.size() - 1}) {
        spit(dir / "graph.bin", bin.substr(0, keep));
        auto r = host::loadNavGraph(dir);
        ASSERT_FALSE(r.ok()) << keep;
        EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
        EXPECT_NE(r.error().message.find("graph.bin"), std::string::npos) << r.error().message;
    }
    spit(dir / "graph.bin", bin + "x");
    EXPECT_FALSE(host::loadNavGraph(dir).ok()) << "trailing bytes";
    // An edge pointing past the nodes: corrupt the first edge's end (after the header, config and nodes).
    spit(dir / "graph.json", "{\"format\": \"walkscan-navgraph\", \"version\": 1, \"cell_size_m\": 0.1}");
    auto rj = host::loadNavGraphJson(dir);
    ASSERT_FALSE(rj.ok());
    EXPECT_NE(rj.error().message.find("graph.json"), std::string::npos) << rj.error().message;
    spit(dir / "graph.json", "{ not json");
    EXPECT_FALSE(host::loadNavGraphJson(dir).ok());
    std::filesystem::remove(dir / "graph.bin");
    auto missing = host::loadNavGraph(dir);
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("graph.bin"), std::string::npos);
}

TEST(NavGraphStorage, IndicesOutOfRangeAreRefused) {
    auto g = buildOffice();
    auto j = host::navGraphToJson(g);
    j["edges"][0]["b"] = g.nodes.size() + 5;
    auto r = host::navGraphFromJson(j, "graph.json");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("edge 0"), std::string::npos) << r.error().message;
}

// ---- bad input to the builder ----

host::Error buildError(const host::NavGraphConfig& cfg, const host::EnvironmentModel& m) {
    host::Context ctx;
    auto r = host::buildNavGraph(ctx, cfg, m);
    EXPECT_FALSE(r.ok());
    return r.ok() ? host::Error{} : r.error();
}

TEST(NavGraphBadInput, ModelWithoutWalkSurfaces) {
    auto m = testsupport::BuildingScene(0.1).geometry.build();
    for (auto& w : m.isWalk) w = 0;
    auto e = buildError({}, m);
    EXPECT_EQ(e.code, host::ErrorCode::BadInput);
    EXPECT_NE(e.message.find("no walk surfaces"), std::string::npos) << e.message;
    host::EnvironmentModel empty;
    empty.voxelSize = 0.05;
    EXPECT_EQ(buildError({}, empty).code, host::ErrorCode::BadInput);
}

TEST(NavGraphBadInput, StepHeightNotPositiveOrTallerThanAStorey) {
    auto m = testsupport::BuildingScene(0.1).geometry.build();
    for (double step : {0.0, -0.1, double(NAN), 1.8, 3.5}) {
        host::NavGraphConfig cfg;
        cfg.stepHeight = step;
        auto e = buildError(cfg, m);
        EXPECT_EQ(e.code, host::ErrorCode::BadInput) << step;
        EXPECT_NE(e.message.find("step height"), std::string::npos) << e.message;
    }
}

TEST(NavGraphBadInput, InconsistentOrNonFiniteModel) {
    auto m = testsupport::BuildingScene(0.1).geometry.build();
    auto broken = m;
    broken.normals.pop_back();
    EXPECT_NE(buildError({}, broken).message.find("disagree"), std::string::npos);
    broken = m;
    broken.points[3].y = NAN;
    EXPECT_NE(buildError({}, broken).message.find("not finite"), std::string::npos);
    broken = m;
    broken.voxelSize = 0;
    EXPECT_NE(buildError({}, broken).message.find("voxel size"), std::string::npos);
    host::NavGraphConfig cfg;
    cfg.cellSize = 0.001;
    EXPECT_NE(buildError(cfg, m).message.find("cell size"), std::string::npos);
}

TEST(NavGraphBadInput, CancelledBuildReturnsAnError) {
    auto m = testsupport::BuildingScene(0.1).geometry.build();
    host::Context ctx;
    ctx.cancel();
    auto r = host::buildNavGraph(ctx, {}, m);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, host::ErrorCode::Cancelled);
}

} // namespace

// Finite but absurd values (a node at 3e38 m, a radius of 1e30 m) used to pass the loader and end in
// "cannot create std::vector larger than max_size()" in the route; a NaN cell size passed silently; a negative radius
// was reported as "not finite". Each is now refused naming the file and the value.
TEST(NavGraphStorage, AbsurdValuesAreRefusedNamingTheValue) {
    const auto dir = testsupport::scratchDir("navgraph-absurd");
    const auto good = buildOffice();
    ASSERT_FALSE(good.nodes.empty());
    struct Case {
        const char* name;
        void (*mutate)(host::NavGraph&);
        const char* expect;
    };
    const Case cases[] = {
        {"far node", [](host::NavGraph& g) { g.nodes[0].position.x = 3e38f; },
         "node 0 has x = 3.00000001e+38 m, outside ±100 km"},
        {"huge radius", [](host::NavGraph& g) { g.nodes[1].radius = 1e30f; },
         "node 1 has a radius of 1.00000002e+30 m (above 10 km)"},
        {"negative radius", [](host::NavGraph& g) { g.nodes[2].radius = -0.5f; }, "node 2 has a negative radius"},
        {"nan cell", [](host::NavGraph& g) { g.cellSize = std::nan(""); }, "cell size nan m"},
        {"nan edge", [](host::NavGraph& g) { g.edges[0].length = std::nanf(""); }, "edge 0 has a value nan"},
    };
    for (const auto& c : cases) {
        host::NavGraph g = good;
        c.mutate(g);
        ASSERT_TRUE(host::saveNavGraph(g, dir).ok()) << c.name;
        for (bool json : {false, true}) {
            auto r = json ? host::loadNavGraphJson(dir) : host::loadNavGraph(dir);
            ASSERT_FALSE(r.ok()) << c.name << (json ? " (json)" : "");
            EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
            EXPECT_NE(r.error().message.find(json ? "graph.json" : "graph.bin"), std::string::npos)
                << r.error().message;
            // JSON has no NaN (it is written as null): there the field's type is the error.
            if (!json || (std::string(c.name) != "nan cell" && std::string(c.name) != "nan edge")) {
                EXPECT_NE(r.error().message.find(c.expect), std::string::npos) << c.name << ": " << r.error().message;
            }
        }
    }
}

// A graph belongs to the model beside it: its model id must be the content id model.json records.
TEST(NavGraphStorage, AGraphOfAnotherModelIsRefused) {
    const auto dir = testsupport::scratchDir("navgraph-model-id");
    auto g = buildOffice();
    g.modelId = "fnv1a64:00000000000000aa";
    ASSERT_TRUE(host::saveNavGraph(g, dir).ok());
    ASSERT_TRUE(host::loadNavGraph(dir).ok()) << "no model.json: a graph on its own loads";
    spit(dir / "model.json",
         "{\"format\": \"walkscan-model\", \"format_version\": 1, \"content_id\": \"fnv1a64:00000000000000bb\"}");
    for (bool json : {false, true}) {
        auto r = json ? host::loadNavGraphJson(dir) : host::loadNavGraph(dir);
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
        EXPECT_NE(r.error().message.find("built on another model (model id fnv1a64:00000000000000aa, model.json has "
                                         "fnv1a64:00000000000000bb)"),
                  std::string::npos)
            << r.error().message;
    }
    ASSERT_TRUE(host::saveNavGraph(g, dir, "fnv1a64:00000000000000bb").ok());
    auto ok = host::loadNavGraph(dir);
    ASSERT_TRUE(ok.ok()) << ok.error().message;
    EXPECT_EQ(ok->modelId, "fnv1a64:00000000000000bb");
    ASSERT_TRUE(host::loadNavGraphJson(dir).ok());
}
