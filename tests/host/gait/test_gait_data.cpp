// Gait analysis and the database on the shared clips and gait-lab trials (label `data`).
#include "dhm/retarget.h"
#include "gait/database.h"
#include "gait/gait.h"
#include "gait/speed_norms.h"
#include "io/bvh_reader.h"
#include "io/c3d_reader.h"
#include "walk/validate.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace fs = std::filesystem;

namespace {

host::Result<host::GaitReference> analyseFile(const std::filesystem::path& p, const host::GaitConfig& cfg = {}) {
    host::Context ctx;
    auto clip = host::readClip(p);
    if (!clip) return clip.error();
    auto rt = host::retargetClip(ctx, {}, *clip);
    if (!rt) return rt.error();
    return host::analyseGait(ctx, cfg, rt->motion, rt->landmarks.floorHeight);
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

TEST_P(BandaiDataset2, StepsHeadAlongTheWalkByTheirStrides) {
    // Straight walks: with GaitConfig::strideHeading the mean heading of the left-led steps and of the right-led ones
    // within 1° of each other (each over its stride, where the pelvis's sway cancels; the 0.5 s smoothed velocity at
    // mid-step sets them 2-5° apart).
    const auto path = testsupport::dataFile(std::string("mocap/bandai/dataset-2_walk_") + GetParam() + ".bvh");
    WS_REQUIRE_DATA(path);
    host::GaitConfig cfg;
    cfg.strideHeading = true;
    auto g = analyseFile(path, cfg);
    ASSERT_TRUE(g.ok()) << g.error().message;
    double sum[2] = {0, 0};
    int n[2] = {0, 0};
    for (const auto& s : g->steps) {
        const int li = s.leading == host::Side::Left ? 0 : 1;
        sum[li] += std::remainder(s.heading - g->steps.front().heading, 2 * 3.14159265358979323846), ++n[li];
    }
    ASSERT_TRUE(n[0] > 0 && n[1] > 0);
    EXPECT_LE(std::abs(glm::degrees(sum[0] / n[0] - sum[1] / n[1])), 1.0) << GetParam();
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

// Reference = target on a clip whose mid-step pelvis direction zigzags from foot to foot (dataset-1 childish_001: the
// step headings change by 8.8° from one step to the next, mean over its steps, on a walk that turns 0.7° in all): its
// curves relative to those headings turned the DHM's pelvis off its path, alternating by foot, and the key-frame
// posture at contact landed the swing heel short of the clip's step; the DHM's stride (by its detected heel strikes)
// was 3.0 % short of the clip's. Validate's analysis takes each step's heading over its stride (ValidateConfig::gait):
// the headings change by 0.97° a step, and the stride is within the acceptance's 1 % (+0.04 %).
TEST(GaitAnalysisData, ValidateTakesTheStepHeadingsOverTheStrideAndTheStrideIsTheClips) {
    const auto path = testsupport::dataFile("mocap/bandai/dataset-1_walk_childish_001.bvh");
    WS_REQUIRE_DATA(path);
    const host::ValidateConfig cfg;
    ASSERT_TRUE(cfg.gait.strideHeading);
    auto g = analyseFile(path, cfg.gait);
    ASSERT_TRUE(g.ok()) << g.error().message;
    double turn = 0;
    for (size_t i = 1; i < g->steps.size(); ++i)
        turn += std::abs(std::remainder(g->steps[i].heading - g->steps[i - 1].heading, 2 * M_PI));
    EXPECT_LT(turn / double(g->steps.size() - 1), 2.0 * M_PI / 180);
    host::Context ctx;
    auto r = host::validateWalk(ctx, cfg, *g, *g);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_NEAR(r->byEvents.dhmStride / r->byEvents.targetStride, 1.0, 0.01);
    // With the mid-step headings (the walk's default) the same walk is more than 2 % short.
    host::ValidateConfig midStep = cfg;
    midStep.gait.strideHeading = false;
    auto m = analyseFile(path, midStep.gait);
    ASSERT_TRUE(m.ok()) << m.error().message;
    auto held = host::validateWalk(ctx, midStep, *m, *m);
    ASSERT_TRUE(held.ok()) << held.error().message;
    EXPECT_LT(held->byEvents.dhmStride, 0.98 * held->byEvents.targetStride);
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
    // within 3 frames: the frame the detector reports (its sub-frame time rounded) against the file's frame. Events in
    // the file's first or last 0.1 s cannot be seen whole and are left out. The worst, HC040A's right foot strike at
    // 1.32 s, is found 3.02 frames late in sub-frame time (2.99 before the thigh twist came from the femur axes).
    int compared = 0;
    for (const auto& e : clip.events) {
        if (e.time < 0.1 || e.time > clip.duration() - 0.1) continue;
        const bool left = e.context == "Left";
        const bool contact = e.label == "Foot Strike";
        const long fileFrame = std::lround(e.time / clip.frameTime);
        long best = 1L << 30;
        double bestTime = 1e9;
        for (const auto& d : g->events)
            if ((d.foot == host::Side::Left) == left && (d.kind == host::GaitEventKind::InitialContact) == contact) {
                best = std::min(best, std::labs(long(d.frame) - fileFrame));
                bestTime = std::min(bestTime, std::abs(d.time - e.time));
            }
        EXPECT_LE(best, 3) << GetParam() << " " << e.context << " " << e.label << " at " << e.time;
        // In sub-frame time no event is more than 3.5 frames off.
        EXPECT_LE(bestTime / clip.frameTime, 3.5) << GetParam() << " " << e.context << " " << e.label;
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

TEST(GaitDatabaseData, TheMocapManifestDescribesEveryClip) {
    const fs::path mocap = testsupport::dataFile("mocap");
    WS_REQUIRE_DATA(mocap / "cmu/07_01.bvh");
    const fs::path manifest = fs::path(WALKSCAN_TEST_SOURCE_DIR) / "data/mocap_manifest.json";
    auto db = host::openGaitDatabase(mocap, manifest);
    ASSERT_TRUE(db.ok()) << db.error().message;
    EXPECT_EQ(db->subjects.size(), 22u) << "20 Bandai clips and 2 CMU clips";
    size_t styled = 0;
    for (const auto& s : db->subjects) {
        EXPECT_FALSE(s.source.empty()) << s.id;
        EXPECT_FALSE(s.licence.empty()) << s.id;
        if (!s.style.empty()) ++styled;
    }
    EXPECT_EQ(styled, db->subjects.size());
    const auto* e = db->find("bandai_d2_elderly_001");
    ASSERT_NE(e, nullptr);
    EXPECT_EQ(e->style, "elderly");
    EXPECT_EQ(e->licence, "CC BY-NC 4.0");
}

// The built-in speed slopes are the fit of the shared Schwartz 2008 files (to the table's 0.001 degree per unit of v*);
// on a mismatch the test prints the table to put into host/gait/speed_norms_table.inc.
TEST(SpeedNorms, BuiltInSlopesAreTheFitOfTheSharedNorms) {
    const fs::path dir = testsupport::dataFile("norms/schwartz2008");
    WS_REQUIRE_DATA(dir / "AKnee_FlexExt.txt");
    auto fit = host::fitSpeedNorms(dir);
    ASSERT_TRUE(fit.ok()) << fit.error().message;
    const host::SpeedNorms& built = host::builtinSpeedNorms();
    double worst = 0;
    for (int j = 0; j < host::NORM_JOINTS; ++j)
        for (int i = 0; i < host::NORM_SAMPLES; ++i)
            worst =
                std::max(worst, std::abs(fit->slopeDeg[size_t(j)][size_t(i)] - built.slopeDeg[size_t(j)][size_t(i)]));
    EXPECT_LE(worst, 0.0005 + 1e-9);
    if (worst > 0.0005 + 1e-9)
        for (int j = 0; j < host::NORM_JOINTS; ++j) {
            std::printf("    {");
            for (int i = 0; i < host::NORM_SAMPLES; ++i)
                std::printf("%s%.3f", i ? ", " : "", fit->slopeDeg[size_t(j)][size_t(i)]);
            std::printf("},\n");
        }
    EXPECT_DOUBLE_EQ(fit->footOffSlope, built.footOffSlope);
}
