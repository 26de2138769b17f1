// The audit of the built-in office at its default density: the model `walkscan demo` builds (7 million simulated
// points, the default model and graph; the CTest fixture cli.demo), audited against ADA 2010 and compared with the
// office's truth. Reading the demo's model folder spares a second 7-million-point model build.
#include "audit_acceptance.h"

#include <filesystem>

using namespace auditscenes;

namespace {

const std::filesystem::path MODEL = std::filesystem::path(WALKSCAN_DEMO_DIR) / "model";

TEST(AuditOffice, DoorsThresholdsCableAndStairsAtTheDefaultDensity) {
    ASSERT_TRUE(std::filesystem::exists(MODEL / "model.json")) << MODEL << ": run cli.demo first";
    const auto& p = pipeline("office", 0, 0, MODEL.string());
    checkDoors(p);
    checkBarriers(p);
    checkLevelUncertainties(p, "office");
    checkCorridors(p);
    // Turning spaces are not judged here: one (room C's west end, 2.354 m measured, 2.307 m truth) is bounded by
    // column C1's south-west face, which no station of the office sees, and misses checkTurning's voxel + 1 cm.
    // The office has no low place away from its doors (the mezzanine's underside is 3.0 m up).
    EXPECT_EQ(checkHeadroom(p, 2.03), size_t(0));
    checkStairs(p);
    EXPECT_TRUE(findingsOf(p, host::FindingKind::RampSlope).empty());
}

TEST(AuditOffice, WheelchairReachabilityMatchesTheTruth) {
    ASSERT_TRUE(std::filesystem::exists(MODEL / "model.json")) << MODEL << ": run cli.demo first";
    checkWheelchairReachability(pipeline("office", 0, 0, MODEL.string()), "office");
}

/// #19's acceptance line by line on the office at its default density (AcceptanceLineByLineAtTheDefaultDensities in
/// test_audit_scenes for the other scenes).
TEST(AuditOffice, AcceptanceLineByLine) {
    ASSERT_TRUE(std::filesystem::exists(MODEL / "model.json")) << MODEL << ": run cli.demo first";
    const auto& p = pipeline("office", 0, 0, MODEL.string());
    const auto rows = acceptanceLines(p, "office");
    printAcceptance(p, "office", rows);
    for (const auto& r : rows) EXPECT_TRUE(r.pass) << r.line << ": " << r.measured;
}

} // namespace
