// Gait analysis: the built-in gait (known design), the Bandai and CMU clips, the gait-lab trials with their events.
#include "dhm/retarget.h"
#include "gait/database.h"
#include "gait/gait.h"
#include "io/bvh_reader.h"
#include "io/c3d_reader.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

namespace {

host::Result<host::GaitReference> analyseFile(const std::filesystem::path& p) {
    host::Context ctx;
    auto clip = host::readClip(p);
    if (!clip) return clip.error();
    auto rt = host::retargetClip(ctx, {}, *clip);
    if (!rt) return rt.error();
    return host::analyseGait(ctx, {}, rt->motion, rt->landmarks.floorHeight);
}

// Steps alternate feet and each starts where the previous ended.
void expectAlternatingWithoutGaps(const host::GaitReference& g, const std::string& what) {
    ASSERT_GE(g.steps.size(), 2u) << what;
    for (size_t i = 1; i < g.steps.size(); ++i) {
        EXPECT_NE(g.steps[i].leading, g.steps[i - 1].leading) << what << " step " << i;
        EXPECT_DOUBLE_EQ(g.steps[i].startTime, g.steps[i - 1].endTime) << what << " step " << i;
    }
}

} // namespace

TEST(GaitAnalysis, BuiltInGaitHasItsDesignedCadenceAndContacts) {
    host::Context ctx;
    auto g = host::defaultReferenceGait(ctx);
    ASSERT_TRUE(g.ok()) << g.error().message;
    expectAlternatingWithoutGaps(*g, "builtin");
    EXPECT_GE(g->steps.size(), 12u) << "eight cycles hold about 15 contacts";
    EXPECT_NEAR(g->cadence, 110.0, 0.5) << "designed at 110 steps/min";
    // Designed contacts at multiples of half a cycle (1.0909 s / 2); detection within 2 frames at 100 Hz.
    const double half = 60.0 / 110.0;
    for (const auto& e : g->events) {
        if (e.kind != host::GaitEventKind::InitialContact) continue;
        const double k = std::round(e.time / half);
        EXPECT_NEAR(e.time, k * half, 0.02) << "contact at " << e.time;
    }
    // A plausible adult walk: 1.0–1.5 m/s with strides of 1.1–1.6 m (normal adult ranges, Perry & Burnfield).
    EXPECT_GT(g->speed, 1.0);
    EXPECT_LT(g->speed, 1.5);
    EXPECT_GT(g->strideLength, 1.1);
    EXPECT_LT(g->strideLength, 1.6);
    EXPECT_NEAR(g->speed, g->pelvisSpeed, 0.03 * g->pelvisSpeed);
    // Phase per frame in [0, 1] and increasing within a step.
    for (size_t f = 1; f < g->phaseOfFrame.size(); ++f) {
        if (g->stepOfFrame[f] < 0 || g->stepOfFrame[f] != g->stepOfFrame[f - 1]) continue;
        EXPECT_GT(g->phaseOfFrame[f], g->phaseOfFrame[f - 1]);
        EXPECT_LE(g->phaseOfFrame[f], 1.0);
    }
    // θ(φ) of the knee: the swing peak (≈ 60° in the design) in the second half of the own cycle.
    const auto& knee = g->cycleCurves[size_t(host::DhmDof::KneeLFlexion)];
    ASSERT_EQ(knee.mean.size(), 101u);
    const auto peak = std::max_element(knee.mean.begin(), knee.mean.end()) - knee.mean.begin();
    EXPECT_GT(peak, 60);
    EXPECT_LT(peak, 85);
    EXPECT_NEAR(glm::degrees(knee.mean[size_t(peak)]), 62.0, 3.0);
    // Key frame at contact: the leading hip flexed (≈ 30° design), the trailing hip extended.
    const auto ic = g->keyFrameAtContact(host::Side::Left);
    EXPECT_NEAR(glm::degrees(ic[size_t(host::DhmDof::HipLFlexion)]), 30.0, 4.0);
    EXPECT_LT(ic[size_t(host::DhmDof::HipRFlexion)], 0.0);
}

TEST(GaitAnalysis, StandingStillOrTooShortIsABadInput) {
    host::DefaultGaitConfig cfg;
    cfg.cycles = 2;
    host::DhmMotion m = host::defaultGaitMotion(cfg);
    for (auto& q : m.frames) q = m.frames[0];  // frozen: no walking
    host::Context ctx;
    auto r = host::analyseGait(ctx, {}, m);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(r.error().message.find("no walking"), std::string::npos) << r.error().message;
    m.frames.resize(3);
    EXPECT_FALSE(host::analyseGait(ctx, {}, m).ok());
}

class BandaiDataset2 : public ::testing::TestWithParam<const char*> {};

TEST_P(BandaiDataset2, SpeedMatchesPelvisTravelAndStepsAlternate) {
    const auto path = testsupport::dataFile(std::string("mocap/bandai/dataset-2_walk_") + GetParam() + ".bvh");
    WS_REQUIRE_DATA(path);
    auto g = analyseFile(path);
    ASSERT_TRUE(g.ok()) << g.error().message;
    // Acceptance: speed from strides within 3 % of the pelvis's travel over the same steps.
    EXPECT_NEAR(g->speed, g->pelvisSpeed, 0.03 * g->pelvisSpeed) << GetParam();
    expectAlternatingWithoutGaps(*g, GetParam());
    // A 10 m walk: at least four steps.
    EXPECT_GE(g->steps.size(), 8u);
}

INSTANTIATE_TEST_SUITE_P(Clips, BandaiDataset2,
                         ::testing::Values("active_001", "elderly_001", "elderly_002", "elderly_003", "exhausted_001",
                                           "feminine_001", "feminine_002", "masculine_001", "masculine_002",
                                           "normal_001", "normal_002", "normal_003", "normal_004", "youthful_001",
                                           "youthful_002"));

TEST(GaitAnalysisData, ElderlyClipsAreSlowerWithShorterStridesThanYouthful) {
    double elderlySpeed = 0, elderlyStride = 0, youthSpeed = 1e9, youthStride = 1e9;
    for (const char* f : {"elderly_001", "elderly_002", "elderly_003", "youthful_001", "youthful_002"}) {
        const auto path = testsupport::dataFile(std::string("mocap/bandai/dataset-2_walk_") + f + ".bvh");
        WS_REQUIRE_DATA(path);
        auto g = analyseFile(path);
        ASSERT_TRUE(g.ok()) << g.error().message;
        if (std::string(f).rfind("elderly", 0) == 0) {
            elderlySpeed = std::max(elderlySpeed, g->speed);
            elderlyStride = std::max(elderlyStride, g->strideLength);
        } else {
            youthSpeed = std::min(youthSpeed, g->speed);
            youthStride = std::min(youthStride, g->strideLength);
        }
    }
    // Every elderly clip is slower and shorter-striding than every youthful one.
    EXPECT_LT(elderlySpeed, youthSpeed);
    EXPECT_LT(elderlyStride, youthStride);
}

TEST(GaitAnalysisData, CmuWalksAlternate) {
    for (const char* f : {"mocap/cmu/07_01.bvh", "mocap/cmu/35_01.bvh"}) {
        const auto path = testsupport::dataFile(f);
        WS_REQUIRE_DATA(path);
        auto g = analyseFile(path);
        ASSERT_TRUE(g.ok()) << g.error().message;
        expectAlternatingWithoutGaps(*g, f);
        EXPECT_NEAR(g->speed, g->pelvisSpeed, 0.03 * g->pelvisSpeed) << f;
    }
}

class GaitLabTrial : public ::testing::TestWithParam<const char*> {};

TEST_P(GaitLabTrial, ContactEventsMatchTheFileAndKneeRangeMatchesLKneeAngles) {
    const auto path = testsupport::dataFile(std::string("gaitlab/biomechzoo/") + GetParam() + "_straight.c3d");
    WS_REQUIRE_DATA(path);
    auto file = host::readC3d(path);
    ASSERT_TRUE(file.ok()) << file.error().message;
    const host::Clip& clip = file->clip;
    host::Context ctx;
    auto rt = host::retargetClip(ctx, {}, clip);
    ASSERT_TRUE(rt.ok()) << rt.error().message;
    auto g = host::analyseGait(ctx, {}, rt->motion, rt->landmarks.floorHeight);
    ASSERT_TRUE(g.ok()) << g.error().message;
    expectAlternatingWithoutGaps(*g, GetParam());
    // Acceptance: each of the file's own events inside the trial has a detected event of the same foot and kind
    // within 3 frames. Events in the file's first or last 0.1 s cannot be seen whole and are left out.
    int compared = 0;
    for (const auto& e : clip.events) {
        if (e.time < 0.1 || e.time > clip.duration() - 0.1) continue;
        const bool left = e.context == "Left";
        const bool contact = e.label == "Foot Strike";
        double best = 1e9;
        for (const auto& d : g->events)
            if ((d.foot == host::Side::Left) == left && (d.kind == host::GaitEventKind::InitialContact) == contact)
                best = std::min(best, std::abs(d.time - e.time));
        EXPECT_LE(best / clip.frameTime, 3.0) << GetParam() << " " << e.context << " " << e.label << " at " << e.time;
        ++compared;
    }
    if (!clip.events.empty()) {
        EXPECT_GE(compared, 3) << "a trial with events has at least three inside it";
    }
    // Knee flexion range: the DHM's (from joint centres) against the file's LKneeAngles (Plug-in-Gait). Both
    // measure the same knee, by different segment definitions; 5° allows for that difference.
    const auto& ka = clip.angleOutputs.at("LKneeAngles");
    double fileLo = 1e9, fileHi = -1e9, dhmLo = 1e9, dhmHi = -1e9;
    for (size_t f = 0; f < clip.frameCount; ++f) {
        if (std::isnan(ka[f].x)) continue;
        fileLo = std::min(fileLo, ka[f].x), fileHi = std::max(fileHi, ka[f].x);
        const double k = rt->motion.frames[f][size_t(host::DhmDof::KneeLFlexion)];
        dhmLo = std::min(dhmLo, k), dhmHi = std::max(dhmHi, k);
    }
    EXPECT_NEAR(glm::degrees(dhmLo), glm::degrees(fileLo), 5.0) << GetParam();
    EXPECT_NEAR(glm::degrees(dhmHi), glm::degrees(fileHi), 5.0) << GetParam();
    EXPECT_NEAR(glm::degrees(dhmHi - dhmLo), glm::degrees(fileHi - fileLo), 5.0) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Trials, GaitLabTrial,
                         ::testing::Values("HC002D", "HC032A", "HC038A", "HC040A", "HC044A", "HC055A"));
