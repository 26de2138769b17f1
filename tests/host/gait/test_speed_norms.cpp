// The speed model from the Schwartz 2008 speed groups (gait/speed_norms.h): its reader's refusals, and the built-in
// slopes' shape.
#include "gait/speed_norms.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

namespace fs = std::filesystem;

namespace {

// A norms folder whose five files hold `rows` rows of one group pattern, the knee's rising with the groups' speed.
void writeNorms(const fs::path& dir, int rows, const std::string& extraLine = {}) {
    for (const char* name :
         {"AHip_FlexExt.txt", "AHip_AddAbd.txt", "AHip_IntExt.txt", "AKnee_FlexExt.txt", "AAnkle_DfPf.txt"}) {
        std::ofstream out(dir / name);
        for (int r = 0; r < rows; ++r) {
            out << 2 * r;
            for (int g = 0; g < 5; ++g)
                out << '\t' << -1.0 << '\t' << 10.0 * host::SCHWARTZ_GROUP_SPEED[size_t(g)] << '\t' << 1.0;
            out << '\n';
        }
        out << extraLine;
    }
}

} // namespace

TEST(SpeedNorms, ALineThroughTheGroupsGivesItsSlopeAndFilesAreChecked) {
    const fs::path dir = testsupport::scratchDir("speed-norms");
    writeNorms(dir, 51);
    auto n = host::fitSpeedNorms(dir);
    ASSERT_TRUE(n.ok()) << n.error().message;
    // 10 degrees per unit of v* in every file; the abduction file's adduction is turned to abduction.
    EXPECT_NEAR(n->slopeAt(host::NormJoint::KneeFlexion, 0.37), 10.0, 1e-9);
    EXPECT_NEAR(n->slopeAt(host::NormJoint::HipAbduction, 0.5), -10.0, 1e-9);
    // Faster groups stand shorter.
    EXPECT_LT(n->footOffSlope, 0.0);

    writeNorms(dir, 50);
    auto few = host::fitSpeedNorms(dir);
    ASSERT_FALSE(few.ok());
    EXPECT_NE(few.error().message.find("AHip_FlexExt.txt"), std::string::npos) << few.error().message;
    EXPECT_NE(few.error().message.find("51"), std::string::npos) << few.error().message;

    writeNorms(dir, 51, "102\t1\t2\n");
    auto bad = host::fitSpeedNorms(dir);
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.error().message.find("AHip_FlexExt.txt:52"), std::string::npos) << bad.error().message;

    auto none = host::fitSpeedNorms(dir / "absent");
    ASSERT_FALSE(none.ok());
    EXPECT_NE(none.error().message.find("absent"), std::string::npos) << none.error().message;
}

// What Schwartz et al. report, in the built-in slopes: faster walking flexes the hip more at contact, bends the
// loading knee and the swing knee more, and plantarflexes the ankle more at push-off.
TEST(SpeedNorms, TheBuiltInSlopesShowTheGroupsChanges) {
    const host::SpeedNorms& n = host::builtinSpeedNorms();
    EXPECT_GT(n.slopeAt(host::NormJoint::HipFlexion, 0.0), 10.0);
    EXPECT_GT(n.slopeAt(host::NormJoint::KneeFlexion, 0.12), 10.0);
    EXPECT_GT(n.slopeAt(host::NormJoint::KneeFlexion, 0.72), 10.0);
    EXPECT_LT(n.slopeAt(host::NormJoint::AnkleDorsiflexion, 0.62), -20.0);
    EXPECT_NEAR(n.footOffSlope, -0.23, 0.01);
    EXPECT_NEAR(host::dimensionlessSpeed(std::sqrt(9.81 * 0.9) * 0.4, 0.9), 0.4, 1e-12);
}
