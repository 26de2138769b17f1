// The motion readers on the shared clips (label `data`: skips visibly when ../shared/data is absent).
#include "io/bvh_reader.h"
#include "io/c3d_reader.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <cmath>

TEST(BvhReaderData, ReadsTheCmuAndBandaiSkeletons) {
    const auto cmu = testsupport::dataFile("mocap/cmu/07_01.bvh");
    const auto bandai = testsupport::dataFile("mocap/bandai/dataset-2_walk_normal_001.bvh");
    WS_REQUIRE_DATA(cmu);
    WS_REQUIRE_DATA(bandai);
    auto c = host::readBvh(cmu);
    ASSERT_TRUE(c.ok()) << c.error().message;
    EXPECT_EQ(c->droppedLeadingFrames, 1u) << "CMU clips start with a T-pose";
    EXPECT_EQ(c->frameCount, 316u);
    EXPECT_NEAR(1.0 / c->frameTime, 120.0, 0.1);
    EXPECT_NEAR(c->unitScale, 0.0254 / 0.45, 1e-9) << "CMU units are inches/0.45";
    auto b = host::readBvh(bandai);
    ASSERT_TRUE(b.ok()) << b.error().message;
    EXPECT_EQ(b->droppedLeadingFrames, 0u);
    EXPECT_EQ(b->frameCount, 273u);
    EXPECT_NEAR(1.0 / b->frameTime, 30.0, 0.01);
    EXPECT_NEAR(b->unitScale, 0.01, 1e-12);
    // Z up after conversion: the head joint (skull base) stands more than a metre above the feet.
    std::vector<glm::dvec3> p;
    std::vector<glm::dquat> r;
    b->globalPose(100, p, r);
    const int head = b->findJoint("Head"), foot = b->findJoint("Foot_L");
    ASSERT_GE(head, 0);
    ASSERT_GE(foot, 0);
    EXPECT_GT(p[size_t(head)].z - p[size_t(foot)].z, 1.0);
}

TEST(C3dReaderData, ReadsTheGaitLabTrial) {
    const auto path = testsupport::dataFile("gaitlab/biomechzoo/HC002D_straight.c3d");
    WS_REQUIRE_DATA(path);
    auto r = host::readC3d(path);
    ASSERT_TRUE(r.ok()) << r.error().message;
    const auto& c = r->clip;
    EXPECT_EQ(r->processor, host::C3dProcessor::Intel);
    EXPECT_NEAR(1.0 / c.frameTime, 100.0, 1e-6);
    for (const char* m : {"LASI", "RASI", "SACR", "LKNE", "LANK", "LHEE", "LTOE"}) EXPECT_GE(c.findMarker(m), 0) << m;
    for (const char* a : {"LHipAngles", "LKneeAngles", "LAnkleAngles", "LPelvisAngles"})
        EXPECT_EQ(c.angleOutputs.count(a), 1u) << a;
    ASSERT_TRUE(c.subject.height && c.subject.legLengthL);
    EXPECT_GT(*c.subject.height, 1.2);
    EXPECT_LT(*c.subject.height, 1.8);
    EXPECT_EQ(c.events.size(), 4u) << "two foot strikes and two foot offs";
    // The data README: for HC002D the left knee angle runs from about −5° to 54°.
    double lo = 1e9, hi = -1e9;
    for (const auto& v : c.angleOutputs.at("LKneeAngles"))
        if (!std::isnan(v.x)) lo = std::min(lo, v.x), hi = std::max(hi, v.x);
    EXPECT_NEAR(glm::degrees(lo), -5.0, 1.0);
    EXPECT_NEAR(glm::degrees(hi), 54.0, 1.0);
    // Markers are metres, +Z up: the heel stays within a few centimetres of the floor's level.
    const int heel = c.findMarker("LHEE");
    double zmin = 1e9;
    for (size_t f = 0; f < c.frameCount; ++f)
        if (!std::isnan(c.marker(f, size_t(heel)).z)) zmin = std::min(zmin, c.marker(f, size_t(heel)).z);
    EXPECT_GT(zmin, -0.02);
    EXPECT_LT(zmin, 0.06);
}
