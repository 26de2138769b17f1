// A built-in scene's stations written as one E57 file and read back: the same points and scanner stations as the
// per-station PLY files with their pose files (the --stations-out path), and as the merged scan.
#include "scenes/scenes.h"

#include "core/context.h"
#include "io/e57.h"
#include "io/scan_reader.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <cstdio>

TEST(StationsE57, RoundTripGivesThePointsOfThePlyStations) {
    host::Context ctx;
    auto scene = scenes::loadPreset(ctx, "office-small");
    ASSERT_TRUE(scene.ok()) << scene.error().message;
    scenes::ScanConfig cfg;
    cfg.targetPoints = 40000;
    cfg.offset = {500000.0, 5000000.0, 100.0}; // georeferenced: the poses carry the offset, the points stay small
    auto scan = scenes::scanScene(ctx, cfg, *scene);
    ASSERT_TRUE(scan.ok()) << scan.error().message;
    const auto dir = testsupport::scratchDir("stations-e57");
    ASSERT_TRUE(scenes::writeScan(dir / "scan.ply", *scan, *scene, dir / "stations").ok());
    const auto e57 = dir / "stations.e57";
    ASSERT_TRUE(scenes::writeStationsE57(e57, *scan, *scene).ok());

    auto info = host::readE57Info(e57);
    ASSERT_TRUE(info.ok()) << info.error().message;
    ASSERT_EQ(info->size(), scan->stations.size());
    for (size_t s = 0; s < info->size(); ++s) {
        EXPECT_EQ((*info)[s].recordCount, scan->stationBegin[s + 1] - scan->stationBegin[s]);
        ASSERT_TRUE((*info)[s].pose);
    }

    // The PLY path: each station's file with its pose as the transform and its scanner at the origin of its frame.
    std::vector<host::ScanInput> plys;
    for (size_t s = 0; s < scan->stations.size(); ++s) {
        char base[32];
        std::snprintf(base, sizeof base, "station_%02zu", s);
        auto pose = host::readTransformFile(dir / "stations" / (std::string(base) + ".pose.txt"));
        ASSERT_TRUE(pose.ok()) << pose.error().message;
        plys.push_back({dir / "stations" / (std::string(base) + ".ply"), *pose, glm::dvec3(0.0)});
    }
    auto fromPly = host::readScans(ctx, {}, plys);
    ASSERT_TRUE(fromPly.ok()) << fromPly.error().message;
    host::ReadReport rep;
    auto fromE57 = host::readScans(ctx, {}, {{e57, {}, {}}}, &rep);
    ASSERT_TRUE(fromE57.ok()) << fromE57.error().message;
    EXPECT_EQ(rep.droppedTotal(), 0u);

    ASSERT_EQ(fromE57->size(), fromPly->size());
    ASSERT_EQ(fromE57->size(), scan->cloud.size());
    EXPECT_EQ(fromE57->origin, fromPly->origin);
    ASSERT_EQ(fromE57->scannerOrigins.size(), scan->stations.size());
    ASSERT_EQ(fromE57->intensity.size(), fromE57->size());
    ASSERT_EQ(fromE57->station.size(), fromE57->size());
    ASSERT_EQ(fromPly->station.size(), fromE57->size());
    double worstPly = 0, worstMerged = 0;
    for (size_t i = 0; i < fromE57->size(); ++i) {
        const glm::dvec3 p = fromE57->origin + glm::dvec3(fromE57->positions[i]);
        worstPly = std::max(worstPly, glm::length(p - (fromPly->origin + glm::dvec3(fromPly->positions[i]))));
        worstMerged =
            std::max(worstMerged, glm::length(p - (scan->cloud.origin + glm::dvec3(scan->cloud.positions[i]))));
        EXPECT_EQ(fromE57->station[i], fromPly->station[i]);
        EXPECT_EQ(fromE57->intensity[i], scan->cloud.intensity[i]);
    }
    // The station PLYs hold float scanner-frame points (1e-6 m at 20 m) and poses printed to 9 decimals; the E57
    // holds doubles, so it matches the merged scan to the float rounding of the local positions alone.
    EXPECT_LT(worstPly, 1e-5);
    EXPECT_LT(worstMerged, 1e-6);
    for (size_t s = 0; s < scan->stations.size(); ++s)
        EXPECT_LT(glm::length(fromE57->scannerOrigins[s] - fromPly->scannerOrigins[s]), 1e-6);
}
