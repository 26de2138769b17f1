// The model folder: save then load gives the same model; damaged folders give errors that name the file.
#include "model/model_io.h"

#include "core/context.h"
#include "model/model_build.h"
#include "synthetic_room.h"
#include "test_data.h"

#include <gtest/gtest.h>

#include <fstream>

namespace {

host::EnvironmentModel smallModel() {
    auto room = synth::makeRoom(600, {1e6, 2e6, 300});
    host::Context ctx;
    host::ModelConfig cfg;
    cfg.grid.voxelSize = 0.08;
    auto r = host::buildEnvironmentModel(ctx, cfg, room.cloud);
    EXPECT_TRUE(r.ok()) << r.error().message;
    return std::move(r)->model;
}

} // namespace

TEST(ModelIo, LoadingGivesTheSameModel) {
    const auto dir = testsupport::scratchDir("model-io");
    const auto m = smallModel();
    ASSERT_GT(m.surfaces.size(), 1u);
    auto saved = host::saveModel(m, dir / "model", {{"timings_s", {{"grid", 0.5}}}});
    ASSERT_TRUE(saved.ok()) << saved.error().message;
    for (const char* f : {"points.ply", "grid.vdb", "model.json"}) EXPECT_TRUE(std::filesystem::exists(dir / "model" / f)) << f;
    auto l = host::loadModel(dir / "model");
    ASSERT_TRUE(l.ok()) << l.error().message;
    EXPECT_EQ(l->origin, m.origin);
    EXPECT_EQ(l->voxelSize, m.voxelSize);
    EXPECT_EQ(l->gridOrigin, m.gridOrigin);
    EXPECT_EQ(l->points, m.points);
    EXPECT_EQ(l->voxels, m.voxels);
    EXPECT_EQ(l->normals, m.normals);
    EXPECT_EQ(l->isWalk, m.isWalk);
    EXPECT_EQ(l->surfaceId, m.surfaceId);
    EXPECT_EQ(l->scannerOrigins, m.scannerOrigins);
    EXPECT_EQ(l->maxSlopeDeg, m.maxSlopeDeg);
    EXPECT_EQ(l->normalRadius, m.normalRadius);
    EXPECT_EQ(l->device, m.device);
    ASSERT_EQ(l->surfaces.size(), m.surfaces.size());
    for (size_t i = 0; i < m.surfaces.size(); ++i) {
        EXPECT_EQ(l->surfaces[i].id, m.surfaces[i].id);
        EXPECT_EQ(l->surfaces[i].area, m.surfaces[i].area);
        EXPECT_EQ(l->surfaces[i].zMin, m.surfaces[i].zMin);
        EXPECT_EQ(l->surfaces[i].zMax, m.surfaces[i].zMax);
        EXPECT_EQ(l->surfaces[i].pointCount, m.surfaces[i].pointCount);
        EXPECT_EQ(l->surfaces[i].centroid, m.surfaces[i].centroid);
    }
    auto j = host::loadModelJson(dir / "model");
    ASSERT_TRUE(j.ok());
    EXPECT_EQ((*j)["timings_s"]["grid"], 0.5) << "extra fields are merged into model.json";
    EXPECT_EQ((*j)["counts"]["points"], m.size());
}

TEST(ModelIo, DamagedFoldersAreClearErrors) {
    const auto dir = testsupport::scratchDir("model-io-bad");
    const auto m = smallModel();
    ASSERT_TRUE(host::saveModel(m, dir / "m").ok());
    auto expectError = [&](const std::string& what, const std::string& needle) {
        auto l = host::loadModel(dir / "m");
        ASSERT_FALSE(l.ok()) << what;
        EXPECT_EQ(l.error().code, host::ErrorCode::BadInput) << what;
        EXPECT_NE(l.error().message.find(needle), std::string::npos) << what << ": " << l.error().message;
    };
    EXPECT_FALSE(host::loadModel(dir / "absent").ok());

    // Truncated points.ply.
    const auto ply = dir / "m" / "points.ply";
    const auto size = std::filesystem::file_size(ply);
    std::filesystem::resize_file(ply, size - 7);
    expectError("truncated ply", "points.ply");
    ASSERT_TRUE(host::saveModel(m, dir / "m").ok());

    // A model from another format version.
    auto j = *host::loadModelJson(dir / "m");
    j["format_version"] = 99;
    std::ofstream(dir / "m" / "model.json") << j.dump();
    expectError("version", "different version");
    std::ofstream(dir / "m" / "model.json") << "{ not json";
    expectError("json", "model.json");
    ASSERT_TRUE(host::saveModel(m, dir / "m").ok());

    // A grid file that is not a .vdb.
    std::ofstream(dir / "m" / "grid.vdb") << "garbage";
    expectError("vdb", "grid.vdb");
}
