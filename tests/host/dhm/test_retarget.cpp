// Retargeting clips onto the DHM: a clip made from known DHM angles comes back; real clips within 1 cm; bad skeletons.
#include "dhm/retarget.h"
#include "gait/database.h"
#include "gait/export.h"
#include "io/bvh_reader.h"
#include "io/bvh_writer.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

namespace {

// The built-in gait renamed into a CMU-style skeleton (LeftUpLeg, LeftLeg, ...) and written as a centimetre BVH:
// a foreign clip whose true DHM angles are known.
host::Clip cmuStyleClip(const host::DhmMotion& m) {
    host::Clip c = host::dhmMotionToClip(m);
    const std::map<std::string, std::string> names = {
        {"pelvis", "Hips"},         {"lumbar", "Spine"},         {"thorax", "Spine1"},       {"neck", "Neck"},
        {"neck_End", "Head"},       {"shoulder_l", "LeftArm"},   {"elbow_l", "LeftForeArm"}, {"wrist_l", "LeftHand"},
        {"shoulder_r", "RightArm"}, {"elbow_r", "RightForeArm"}, {"wrist_r", "RightHand"},   {"hip_l", "LeftUpLeg"},
        {"knee_l", "LeftLeg"},      {"ankle_l", "LeftFoot"},     {"toe_l", "LeftToeBase"},   {"hip_r", "RightUpLeg"},
        {"knee_r", "RightLeg"},     {"ankle_r", "RightFoot"},    {"toe_r", "RightToeBase"}};
    for (auto& j : c.joints) {
        auto it = names.find(j.name);
        if (it != names.end()) {
            j.name = it->second;
            if (j.name == "Head") j.isEndSite = true;
        }
    }
    return c;
}

} // namespace

TEST(Retarget, RecoversKnownJointAnglesFromAForeignSkeleton) {
    host::DefaultGaitConfig cfg;
    cfg.cycles = 2;
    const host::DhmMotion truth = host::defaultGaitMotion(cfg);
    std::ostringstream bvh;
    host::BvhWriteConfig wc;
    wc.unitScale = 0.01; // centimetres, Y up: the reader has to convert both
    ASSERT_TRUE(host::writeBvh(bvh, cmuStyleClip(truth), wc).ok());
    host::BvhReadConfig rc;
    rc.dropCalibrationFrame = false;
    auto clip = host::parseBvh(bvh.str(), "cmu_style.bvh", rc);
    ASSERT_TRUE(clip.ok()) << clip.error().message;
    host::Context ctx;
    auto r = host::retargetClip(ctx, {}, *clip);
    ASSERT_TRUE(r.ok()) << r.error().message;
    // The DHM rebuilt from the clip reproduces its joints to under a millimetre: the clip is the DHM's own kind of
    // skeleton, so only the near-straight-knee blending of the hinge plane (≤ 5°) leaves sub-millimetre residues.
    EXPECT_LT(r->report.rmsError, 1e-3);
    // The sagittal leg angles come back. The knee is a hinge in both, so exact. Joint centres cannot tell the
    // pelvis's tilt, which the retargeting sets to the clip's mean (the truth walks with 10° anterior tilt), so the
    // thigh's angle to the vertical (hip flexion − anterior pelvis tilt) is what must agree; 1.5° allows for the Cardan
    // coupling with the pelvis's ±4° rotation and obliquity.
    double kneeErr = 0, hipErr = 0;
    for (size_t f = 0; f < truth.frames.size(); ++f) {
        auto thigh = [&](const host::DhmPosture& q) {
            return q[size_t(host::DhmDof::HipRFlexion)] - q[size_t(host::DhmDof::PelvisTilt)];
        };
        kneeErr = std::max(kneeErr, std::abs(r->motion.frames[f][size_t(host::DhmDof::KneeLFlexion)] -
                                             truth.frames[f][size_t(host::DhmDof::KneeLFlexion)]));
        hipErr = std::max(hipErr, std::abs(thigh(r->motion.frames[f]) - thigh(truth.frames[f])));
    }
    EXPECT_LT(glm::degrees(kneeErr), 0.01);
    EXPECT_LT(glm::degrees(hipErr), 1.5);
}

TEST(Retarget, SkeletonWithoutLegsIsABadInputNamingTheFile) {
    const std::string text =
        "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
        "Yrotation\n\tJOINT Spine\n\t{\n\t\tOFFSET 0 20 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\t\tJOINT "
        "Head\n\t\t{\n\t\t\tOFFSET 0 60 0\n\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\t\t\tEnd Site\n\t\t\t{\n"
        "\t\t\t\tOFFSET 0 20 0\n\t\t\t}\n\t\t}\n\t}\n}\nMOTION\nFrames: 2\nFrame Time: 0.033\n"
        "0 90 0 0 0 0 0 0 0 0 0 0\n0 90 1 0 0 0 0 0 0 0 0 0\n";
    auto clip = host::parseBvh(text, "torso.bvh");
    ASSERT_TRUE(clip.ok()) << clip.error().message;
    host::Context ctx;
    auto r = host::retargetClip(ctx, {}, *clip);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(r.error().message.find("torso.bvh"), std::string::npos);
    EXPECT_NE(r.error().message.find("no recognisable legs"), std::string::npos) << r.error().message;
}
