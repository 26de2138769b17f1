// Retargeting the shared CMU and Bandai clips and the gait-lab trials onto the DHM (label `data`).
#include "dhm/retarget.h"
#include "io/bvh_reader.h"
#include "io/c3d_reader.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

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

// Marker clips: with the knee too straight for its hinge plane to tell the thigh's twist, the retarget takes it from
// the lab model's femur axes (Plug-in-Gait's LFEO/LFEL). The hip rotation then follows the file's own LHipAngles and
// RHipAngles (Plug-in-Gait, third component). With the pelvis's lateral axis instead, the correlation over these six
// trials was -0.38 to 0.33 and the hip rotation sat at 0 through each stance.
TEST(RetargetMarkerData, HipRotationFollowsTheLabsHipAngles) {
    int legs = 0, following = 0;
    double sumR = 0;
    for (const char* trial : {"HC002D", "HC032A", "HC038A", "HC040A", "HC044A", "HC055A"}) {
        const auto path = testsupport::dataFile(std::string("gaitlab/biomechzoo/") + trial + "_straight.c3d");
        WS_REQUIRE_DATA(path);
        auto file = host::readC3d(path);
        ASSERT_TRUE(file.ok()) << file.error().message;
        host::Context ctx;
        auto r = host::retargetClip(ctx, {}, file->clip);
        ASSERT_TRUE(r.ok()) << r.error().message;
        for (bool left : {true, false}) {
            const auto& lab = file->clip.angleOutputs.at(left ? "LHipAngles" : "RHipAngles");
            const size_t dof = size_t(left ? host::DhmDof::HipLRotation : host::DhmDof::HipRRotation);
            double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
            for (size_t f = 0; f < file->clip.frameCount; ++f) {
                if (std::isnan(lab[f].z)) continue;
                const double x = lab[f].z, y = r->motion.frames[f][dof];
                n += 1, sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y;
            }
            ASSERT_GT(n, 50) << trial;
            const double cov = sxy / n - sx * sy / (n * n), vx = sxx / n - sx * sx / (n * n),
                         vy = syy / n - sy * sy / (n * n);
            const double rho = cov / std::sqrt(vx * vy);
            std::printf("%s %s hip rotation against the lab's: r = %.2f\n", trial, left ? "left" : "right", rho);
            ++legs, sumR += rho, following += rho >= 0.7;
        }
    }
    // 8 of the 12 legs follow closely (r 0.73-0.92); HC040A, the left legs of HC044A and HC055A less (0.09-0.45).
    EXPECT_GE(following, 7) << "of " << legs << " legs";
    EXPECT_GE(sumR / legs, 0.55);
}
