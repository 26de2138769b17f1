// Retargeting the shared CMU and Bandai clips onto the DHM (label `data`).
#include "dhm/retarget.h"
#include "io/bvh_reader.h"

#include "test_data.h"

#include <gtest/gtest.h>

class RetargetData : public ::testing::TestWithParam<const char*> {};

// Acceptance: ≤ 1 cm RMS joint-position error over all compared joints (legs, spine, neck, head, arms).
TEST_P(RetargetData, JointPositionErrorIsBelowOneCentimetre) {
    const auto path = testsupport::dataFile(std::string("mocap/") + GetParam());
    WS_REQUIRE_DATA(path);
    auto clip = host::readBvh(path);
    ASSERT_TRUE(clip.ok()) << clip.error().message;
    host::Context ctx;
    auto r = host::retargetClip(ctx, {}, *clip);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_LT(r->report.rmsError, 0.01) << GetParam();
    EXPECT_GE(r->report.pointsCompared, 19) << "legs, trunk, head and arms are all compared";
    // The legs are exact up to text precision: hips, knees and ankles are placed, not fitted.
    for (auto p : {host::DhmPoint::HipL, host::DhmPoint::KneeL, host::DhmPoint::AnkleL, host::DhmPoint::ToeR})
        EXPECT_LT(r->report.rmsPerPoint[size_t(p)], 0.004) << host::dhmPointInfo(p).name;
    // Segment lengths come from the clip: a standing height between 1.4 and 2.0 m.
    EXPECT_GT(r->motion.body.height, 1.4);
    EXPECT_LT(r->motion.body.height, 2.0);
}

INSTANTIATE_TEST_SUITE_P(Clips, RetargetData,
                         ::testing::Values("cmu/07_01.bvh", "cmu/35_01.bvh", "bandai/dataset-2_walk_normal_001.bvh",
                                           "bandai/dataset-2_walk_elderly_001.bvh",
                                           "bandai/dataset-2_walk_active_001.bvh",
                                           "bandai/dataset-1_walk_old_001.bvh"));
