// The out-of-core model (host/model/out_of_core.cpp) against the in-memory one on a simulated scan of the small office
// written to disk: with tiles forced down to one or three bricks across and small read chunks, the same voxels and
// centroids, normals within 1e-6, the same walk labels and surfaces; with and without scanner stations (the second
// orients its normals by free space, across tiles); and the memory bound refusing a model that cannot fit.
#include "model/out_of_core.h"

#include "core/context.h"
#include "io/ply_writer.h"
#include "io/scan_reader.h"
#include "scenes/scenes.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

namespace {

namespace fs = std::filesystem;

struct Files {
    fs::path dir, stations, plain, xyz, e57;
};

/// office-small scanned at 160k points, written with its stations (PLY), without them (PLY), as text (XYZ) and as
/// one E57 file of a data3D per station.
const Files& files() {
    static const Files f = [] {
        Files out;
        out.dir = fs::temp_directory_path() / ("walkscan-test-ooc-" + std::to_string(getpid()));
        fs::create_directories(out.dir);
        host::Context ctx;
        auto scene = scenes::loadPreset(ctx, "office-small");
        EXPECT_TRUE(scene.ok()) << scene.error().message;
        scenes::ScanConfig sc;
        sc.targetPoints = 160'000;
        sc.offset = {1000.25, -2000.5, 10.0}; // far from 0, not on whole metres
        auto scan = scenes::scanScene(ctx, sc, *scene);
        EXPECT_TRUE(scan.ok()) << scan.error().message;
        out.stations = out.dir / "office.ply";
        EXPECT_TRUE(scenes::writeScan(out.stations, *scan, *scene).ok());
        out.plain = out.dir / "office-plain.ply";
        host::PlyWriteOptions opt;
        opt.station = false;
        EXPECT_TRUE(host::writePly(out.plain, scan->cloud, opt).ok());
        out.e57 = out.dir / "office.e57";
        EXPECT_TRUE(scenes::writeStationsE57(out.e57, *scan, *scene).ok());
        out.xyz = out.dir / "office.xyz";
        std::ofstream x(out.xyz);
        x.precision(10);
        const auto& c = scan->cloud;
        for (size_t i = 0; i < c.size(); i += 2) // every second point: a smaller file
            x << c.origin.x + double(c.positions[i].x) << " " << c.origin.y + double(c.positions[i].y) << " "
              << c.origin.z + double(c.positions[i].z) << "\n";
        return out;
    }();
    return f;
}

struct TempCleanup : ::testing::Environment {
    void TearDown() override {
        std::error_code ec;
        fs::remove_all(fs::temp_directory_path() / ("walkscan-test-ooc-" + std::to_string(getpid())), ec);
    }
};
const auto* const CLEANUP = ::testing::AddGlobalTestEnvironment(new TempCleanup);

host::ModelConfig modelConfig() {
    host::ModelConfig cfg;
    cfg.device = host::Device::Cpu; // the default voxel: from the density or the scan's spacing
    return cfg;
}

/// The in-memory model of a scan file, built once per file.
const host::ModelBuild& inMemory(const fs::path& scan) {
    static std::map<fs::path, host::ModelBuild> built;
    if (auto it = built.find(scan); it != built.end()) return it->second;
    host::Context ctx;
    auto cloud = host::readScans(ctx, {}, {host::ScanInput{scan, {}, {}}});
    EXPECT_TRUE(cloud.ok()) << cloud.error().message;
    auto model = host::buildEnvironmentModel(ctx, modelConfig(), *cloud);
    EXPECT_TRUE(model.ok()) << model.error().message;
    return built.emplace(scan, std::move(model).value()).first->second;
}

host::ModelBuild outOfCore(const fs::path& scan, int tileBricks, host::OutOfCoreStats& stats) {
    host::Context ctx;
    host::OutOfCoreConfig ooc;
    ooc.tileBricks = tileBricks;
    ooc.chunkPoints = 5000;
    host::ReadReport report;
    auto built =
        host::buildEnvironmentModelOutOfCore(ctx, modelConfig(), ooc, {host::ScanInput{scan, {}, {}}}, &report, &stats);
    EXPECT_TRUE(built.ok()) << built.error().message;
    EXPECT_EQ(report.pointsKept, stats.points);
    return std::move(built).value();
}

void expectSameModel(const host::EnvironmentModel& a, const host::EnvironmentModel& b) {
    ASSERT_EQ(a.voxelSize, b.voxelSize);
    ASSERT_EQ(a.origin, b.origin);
    EXPECT_EQ(a.voxelFrom, b.voxelFrom);
    EXPECT_EQ(a.pointSpacing, b.pointSpacing);
    EXPECT_EQ(a.scannerOrigins, b.scannerOrigins);
    ASSERT_EQ(a.voxels.size(), b.voxels.size());
    size_t voxels = 0, points = 0, walk = 0, ids = 0, normals = 0;
    float worst = 0;
    for (size_t v = 0; v < a.voxels.size(); ++v) {
        voxels += a.voxels[v] != b.voxels[v];
        points += a.points[v] != b.points[v];
        walk += a.isWalk[v] != b.isWalk[v];
        ids += a.surfaceId[v] != b.surfaceId[v];
        const float d = glm::length(a.normals[v] - b.normals[v]);
        worst = std::max(worst, d);
        normals += !(d <= 1e-6f);
    }
    EXPECT_EQ(voxels, 0u) << "voxels that differ";
    EXPECT_EQ(points, 0u) << "centroids that differ";
    EXPECT_EQ(normals, 0u) << "normals more than 1e-6 apart (worst " << worst << ")";
    EXPECT_EQ(walk, 0u) << "walk labels that differ";
    EXPECT_EQ(ids, 0u) << "surface ids that differ";
    ASSERT_EQ(a.surfaces.size(), b.surfaces.size());
    for (size_t s = 0; s < a.surfaces.size(); ++s) {
        EXPECT_EQ(a.surfaces[s].area, b.surfaces[s].area);
        EXPECT_EQ(a.surfaces[s].pointCount, b.surfaces[s].pointCount);
    }
}

TEST(OutOfCore, SameModelAsInMemoryWithStations) {
    const host::ModelBuild& mem = inMemory(files().stations);
    ASSERT_FALSE(mem.model.scannerOrigins.empty());
    for (const int tb : {1, 3}) {
        host::OutOfCoreStats stats;
        const host::ModelBuild ooc = outOfCore(files().stations, tb, stats);
        EXPECT_EQ(stats.tileBricks, size_t(tb));
        EXPECT_GT(stats.tiles, 20u) << "tiles of " << tb << " bricks";
        std::cout << "tiles of " << tb << " bricks: " << stats.tiles << " tiles, largest " << stats.maxTilePoints
                  << " of " << stats.points << " points, " << mem.model.size() << " voxels\n";
        expectSameModel(mem.model, ooc.model);
    }
}

TEST(OutOfCore, SameModelWithoutStationsOrientedByFreeSpace) {
    const host::ModelBuild& mem = inMemory(files().plain);
    ASSERT_TRUE(mem.model.scannerOrigins.empty());
    host::OutOfCoreStats stats;
    const host::ModelBuild ooc = outOfCore(files().plain, 2, stats);
    EXPECT_GT(stats.tiles, 20u);
    expectSameModel(mem.model, ooc.model);
}

TEST(OutOfCore, SameModelFromStreamedText) {
    const host::ModelBuild& mem = inMemory(files().xyz);
    host::OutOfCoreStats stats;
    const host::ModelBuild ooc = outOfCore(files().xyz, 4, stats);
    EXPECT_GT(stats.tiles, 4u);
    expectSameModel(mem.model, ooc.model);
}

TEST(OutOfCore, SameModelFromStreamedE57) {
    const host::ModelBuild& mem = inMemory(files().e57);
    ASSERT_FALSE(mem.model.scannerOrigins.empty());
    host::OutOfCoreStats stats;
    const host::ModelBuild ooc = outOfCore(files().e57, 2, stats);
    EXPECT_GT(stats.tiles, 20u);
    expectSameModel(mem.model, ooc.model);
}

TEST(OutOfCore, TheBoundChoosesOneTileWhenEverythingFits) {
    host::OutOfCoreStats stats;
    const host::ModelBuild ooc = outOfCore(files().stations, 0, stats);
    EXPECT_EQ(stats.tiles, 1u);
    expectSameModel(inMemory(files().stations).model, ooc.model);
}

TEST(OutOfCore, RefusesAModelLargerThanTheBound) {
    host::Context ctx;
    host::OutOfCoreConfig ooc;
    ooc.maxMemory = 0.21e9; // 10 MB over what the process takes itself: not the office's voxels
    ooc.tileBricks = 1;
    auto built =
        host::buildEnvironmentModelOutOfCore(ctx, modelConfig(), ooc, {host::ScanInput{files().stations, {}, {}}});
    ASSERT_FALSE(built.ok());
    EXPECT_EQ(built.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(built.error().message.find("too small for the model itself"), std::string::npos) << built.error().message;
    // And a bound whose tiles could not hold one column of bricks.
    ooc.tileBricks = 0;
    ooc.maxMemory = 0.2001e9;
    built = host::buildEnvironmentModelOutOfCore(ctx, modelConfig(), ooc, {host::ScanInput{files().stations, {}, {}}});
    ASSERT_FALSE(built.ok());
    EXPECT_EQ(built.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(built.error().message.find("--max-memory"), std::string::npos) << built.error().message;
}

TEST(OutOfCore, BadInputNamesTheFile) {
    host::Context ctx;
    const fs::path bad = files().dir / "truncated.ply";
    {
        std::ofstream f(bad);
        f << "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n0123456789";
    }
    auto built = host::buildEnvironmentModelOutOfCore(ctx, modelConfig(), {}, {host::ScanInput{bad, {}, {}}});
    ASSERT_FALSE(built.ok());
    EXPECT_EQ(built.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(built.error().message.find("truncated.ply"), std::string::npos) << built.error().message;
    host::OutOfCoreConfig ooc;
    ooc.tempDir = files().dir / "no-such-folder";
    built = host::buildEnvironmentModelOutOfCore(ctx, modelConfig(), ooc, {host::ScanInput{files().stations, {}, {}}});
    ASSERT_FALSE(built.ok());
    EXPECT_NE(built.error().message.find("no-such-folder"), std::string::npos) << built.error().message;
}

} // namespace
