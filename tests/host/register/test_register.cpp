// The registration's refusals on the office's station clouds: one scan, an empty scan (named by its file). The
// recovery of perturbed station poses and the PCL room pair are measured by tools/bench_register
// (docs/design/register.md).
#include "register/register.h"

#include "core/context.h"
#include "scenes/scenes.h"

#include <gtest/gtest.h>

namespace {

/// Station 0 of a small office scan as its own cloud, its scanner known.
host::PointCloud firstStation() {
    static const host::PointCloud c = [] {
        host::Context ctx;
        auto scene = scenes::loadPreset(ctx, "office-small");
        EXPECT_TRUE(scene.ok()) << scene.error().message;
        scenes::ScanConfig cfg;
        cfg.targetPoints = 60000;
        auto scan = scenes::scanScene(ctx, cfg, *scene);
        EXPECT_TRUE(scan.ok()) << scan.error().message;
        host::PointCloud out;
        out.source = "station_00.ply";
        out.origin = scan->cloud.origin;
        out.scannerOrigins = {scan->cloud.origin + scan->stations[0].position};
        for (size_t i = scan->stationBegin[0]; i < scan->stationBegin[1]; ++i)
            out.positions.push_back(scan->cloud.positions[i]);
        out.station.assign(out.positions.size(), 0);
        return out;
    }();
    return c;
}

} // namespace

TEST(Register, OneScanIsRefused) {
    host::Context ctx;
    auto reg = host::registerScans(ctx, {}, {firstStation()});
    ASSERT_FALSE(reg.ok());
    EXPECT_EQ(reg.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(reg.error().message.find("at least two scans, got 1"), std::string::npos) << reg.error().message;
}

TEST(Register, EmptyScanIsRefusedByName) {
    host::PointCloud empty;
    empty.source = "empty.ply";
    host::Context ctx;
    auto reg = host::registerScans(ctx, {}, {firstStation(), empty});
    ASSERT_FALSE(reg.ok());
    EXPECT_EQ(reg.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(reg.error().message.find("empty.ply: the scan holds no points"), std::string::npos)
        << reg.error().message;
}

TEST(Register, ConfigOutOfRangeIsRefusedByField) {
    host::RegisterConfig cfg;
    cfg.minOverlap = 0;
    auto st = host::checkRegisterConfig(cfg);
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.error().message.find("minimum overlap"), std::string::npos) << st.error().message;
}
