// BVH reader and writer: hierarchies, rotation orders, units, axes, line endings, bad input, the shared clips.
#include "io/bvh_reader.h"
#include "io/bvh_writer.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace {

// A two-joint chain in centimetres, Y up: root at 100 cm height, child 50 cm along +Y, rotation order X then Z.
std::string chainBvh(const std::string& frames, int count, const std::string& eol = "\n") {
    std::string s = "HIERARCHY" + eol + "ROOT Hips" + eol + "{" + eol + "\tOFFSET 0 0 0" + eol +
                    "\tCHANNELS 6 Xposition Yposition Zposition Xrotation Zrotation Yrotation" + eol + "\tJOINT Spine" +
                    eol + "\t{" + eol + "\t\tOFFSET 0 50 0" + eol + "\t\tCHANNELS 3 Xrotation Zrotation Yrotation" +
                    eol + "\t\tEnd Site" + eol + "\t\t{" + eol + "\t\t\tOFFSET 0 60 0" + eol + "\t\t}" + eol + "\t}" +
                    eol + "}" + eol + "MOTION" + eol + "Frames: " + std::to_string(count) + eol + "Frame Time: 0.1" +
                    eol;
    return s + frames;
}

host::BvhReadConfig noCalibration() {
    host::BvhReadConfig c;
    c.dropCalibrationFrame = false;
    return c;
}

glm::dvec3 endSite(const host::Clip& c, size_t frame) {
    std::vector<glm::dvec3> p;
    std::vector<glm::dquat> r;
    c.globalPose(frame, p, r);
    return p.back();
}

} // namespace

TEST(BvhReader, ConvertsCentimetresYUpToMetresZUp) {
    auto c = host::parseBvh(chainBvh("0 100 0 0 0 0 0 0 0\n", 1), "chain.bvh", noCalibration());
    ASSERT_TRUE(c.ok()) << c.error().message;
    EXPECT_NEAR(c->unitScale, 0.01, 1e-12) << "a chain 110 file units tall is read as 1.1 m (centimetres)";
    EXPECT_TRUE(c->convertedFromYUp);
    // The end site sits 100 + 50 + 60 cm above the floor: 2.1 m along +Z.
    const glm::dvec3 top = endSite(*c, 0);
    EXPECT_NEAR(top.z, 2.1, 1e-9);
    EXPECT_NEAR(top.x, 0.0, 1e-9);
    EXPECT_NEAR(top.y, 0.0, 1e-9);
}

TEST(BvhReader, AppliesRotationChannelsInTheirFileOrder) {
    // Spine: X 90° then Z 90° (intrinsic, in channel order). The child offset (0, 50, 0) in Y-up file axes:
    // Rz·(0,1,0) = (−1,0,0); Rx·(−1,0,0) = (−1,0,0). The end site goes to file (−60, 150, 0) → Z-up (−0.6, 0, 1.5).
    host::BvhReadConfig cfg = noCalibration();
    cfg.unitScale = 0.01; // a bent two-bone chain is no human to guess the unit from
    auto c = host::parseBvh(chainBvh("0 100 0 0 0 0 90 90 0\n", 1), "chain.bvh", cfg);
    ASSERT_TRUE(c.ok()) << c.error().message;
    const glm::dvec3 top = endSite(*c, 0);
    EXPECT_NEAR(top.x, -0.6, 1e-9);
    EXPECT_NEAR(top.y, 0.0, 1e-9);
    EXPECT_NEAR(top.z, 1.5, 1e-9);
}

TEST(BvhReader, AcceptsMixedLineEndings) {
    const std::string text = chainBvh("0 100 0 0 0 0 0 0 0\r\n0 100 0 0 0 0 0 0 0\n0 100 5 0 0 0 0 0 0\r\n", 3, "\r\n");
    auto c = host::parseBvh(text, "mixed.bvh", noCalibration());
    ASSERT_TRUE(c.ok()) << c.error().message;
    EXPECT_EQ(c->frameCount, 3u);
}

TEST(BvhReader, DropsALeadingTPoseFrame) {
    // Frame 0 has the spine turned 90°, the rest move smoothly: frame 0 is a calibration pose.
    const std::string frames = "0 100 0 0 0 0 90 0 0\n0 100 0 0 0 0 0 0 0\n0 100 1 0 0 0 1 0 0\n0 100 2 0 0 0 2 0 0\n";
    auto c = host::parseBvh(chainBvh(frames, 4), "tpose.bvh");
    ASSERT_TRUE(c.ok()) << c.error().message;
    EXPECT_EQ(c->frameCount, 3u);
    EXPECT_EQ(c->droppedLeadingFrames, 1u);
    auto keep = host::parseBvh(chainBvh(frames, 4), "tpose.bvh", noCalibration());
    EXPECT_EQ(keep->frameCount, 4u);
}

TEST(BvhReader, BadInputNamesTheFileAndTheProblem) {
    struct Case {
        std::string text, expect;
    };
    const std::string good = chainBvh("0 100 0 0 0 0 0 0 0\n0 100 0 0 0 0 0 0 0\n", 2);
    const std::vector<Case> cases = {
        {good.substr(0, good.find("MOTION") - 10), "truncated"},
        {chainBvh("0 100 0 0 0 0 0 0 0\n0 100 0 0 0\n0 100 0 0 0 0 0 0 0\n", 3), "channel count mismatch"},
        {chainBvh("0 100 0 0 0 0 0 0 0 7\n", 1), "channel count mismatch"},
        {chainBvh("0 100 0 0 0 0 0 0 0\n", 2), "truncated motion"},
        {chainBvh("", 0), "zero frames"},
        {chainBvh("0 100 0 0 zero 0 0 0 0\n", 1), "not a number"},
        {"HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 4 Xposition Yposition Zposition\n}\nMOTION\n", "channel"},
        {"hello", "not a BVH file"},
    };
    for (const auto& c : cases) {
        auto r = host::parseBvh(c.text, "bad.bvh", noCalibration());
        ASSERT_FALSE(r.ok()) << c.expect;
        EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
        EXPECT_NE(r.error().message.find("bad.bvh"), std::string::npos) << r.error().message;
        EXPECT_NE(r.error().message.find(c.expect), std::string::npos) << r.error().message;
    }
    auto missing = host::readBvh("/nonexistent/clip.bvh");
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("/nonexistent/clip.bvh"), std::string::npos);
}

TEST(BvhWriter, WriteThenReadGivesTheSameLocalTransforms) {
    const std::string frames = "1 100 2 10 20 30 -40 50 60\n3 101 4 -5 15 -25 35 -45 55\n";
    auto c = host::parseBvh(chainBvh(frames, 2), "chain.bvh", noCalibration());
    ASSERT_TRUE(c.ok());
    std::ostringstream out;
    ASSERT_TRUE(host::writeBvh(out, *c).ok());
    auto back = host::parseBvh(out.str(), "written.bvh", noCalibration());
    ASSERT_TRUE(back.ok()) << back.error().message;
    ASSERT_EQ(back->frameCount, c->frameCount);
    for (size_t f = 0; f < c->frameCount; ++f) {
        // Printed with 6 decimals (µm, µdeg); 1e-5 leaves room for the rounding of both.
        EXPECT_NEAR(glm::length(endSite(*back, f) - endSite(*c, f)), 0.0, 1e-5);
        for (size_t j = 0; j < c->joints.size(); ++j) {
            const double d = std::abs(glm::dot(back->localRotation[f * 3 + j], c->localRotation[f * 3 + j]));
            EXPECT_NEAR(d, 1.0, 1e-10);
        }
    }
}
