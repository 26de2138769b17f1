// Gait analysis: the built-in gait (known design), the Bandai and CMU clips, the gait-lab trials with their events.
#include "dhm/retarget.h"
#include "gait/database.h"
#include "gait/gait.h"
#include "io/bvh_reader.h"
#include "io/c3d_reader.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

namespace {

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

TEST(GaitAnalysis, AStraightWalksStepsAllHeadAlongItByTheirStrides) {
    // The built-in gait walks straight along +X, its pelvis swaying towards each stance foot. With strideHeading a
    // step's heading is the pelvis's travel over the stride centred on it, where the sway cancels: every step within
    // 0.5° of +X (measured 0.1°). The 0.5 s smoothed velocity at mid-step (the default), one step's travel, leans
    // towards the stance side: +6.2° and -6.2° from step to step, and the curves relative to those headings (the
    // pelvis's rotation +2° to +10° for a left-led step where it swings -4° to +4°) carry the zigzag.
    host::Context ctx;
    host::GaitConfig cfg;
    cfg.strideHeading = true;
    auto g = host::analyseGait(ctx, cfg, host::defaultGaitMotion(), 0.0);
    ASSERT_TRUE(g.ok()) << g.error().message;
    for (size_t i = 0; i < g->steps.size(); ++i) EXPECT_NEAR(glm::degrees(g->steps[i].heading), 0.0, 0.5) << i;
    for (int li = 0; li < 2; ++li) {
        const auto& rot = g->stepCurves[size_t(li)][size_t(host::DhmDof::PelvisRotation)];
        const auto [lo, hi] = std::minmax_element(rot.mean.begin(), rot.mean.end());
        EXPECT_NEAR(glm::degrees(*lo + *hi), 0.0, 1.0) << "the pelvis swings about the heading, lead " << li;
    }
}

TEST(GaitAnalysis, AOneStepRunIsHeadedOverTheStrideAroundItWhereTheMotionHoldsIt) {
    // A short walk with one detected step (validate's DHM walk on a three-step clip: its first and last contacts at
    // the walk's ends, where no event is found) still moves through the stride centred on that step: the motion holds
    // half a step before its first contact and after its last. Its heading is the pelvis's travel over that stride,
    // where the sway cancels: the built-in gait's step cut out with that much around it heads within 0.5° of +X (its
    // walking direction). The 0.5 s smoothed velocity at mid-step, taken where a stride of detected contacts is
    // lacking, leans 6.2° towards the stance side (on CMU 07_01 the DHM's one step would head -95.5° against the
    // clip's -89.7°, its stride heading -90.4°).
    host::Context ctx;
    host::GaitConfig cfg;
    cfg.strideHeading = true;
    const host::DhmMotion full = host::defaultGaitMotion();
    auto g = host::analyseGait(ctx, cfg, full, 0.0);
    ASSERT_TRUE(g.ok()) << g.error().message;
    ASSERT_GE(g->steps.size(), 6u);
    const host::GaitStep& s = g->steps[3];
    const double dt = full.frameTime, half = 0.5 * (s.endTime - s.startTime) + 0.05;
    const long first = std::lround((s.startTime - half) / dt), last = std::lround((s.endTime + half) / dt);
    host::DhmMotion cut = full;
    cut.frames.assign(full.frames.begin() + first, full.frames.begin() + last + 1);
    auto one = host::analyseGait(ctx, cfg, cut, 0.0);
    ASSERT_TRUE(one.ok()) << one.error().message;
    ASSERT_EQ(one->steps.size(), 1u) << "the cut holds one detected step";
    EXPECT_EQ(one->steps[0].leading, s.leading);
    EXPECT_NEAR(glm::degrees(one->steps[0].heading), 0.0, 0.5);
}

TEST(GaitAnalysis, StandingStillOrTooShortIsABadInput) {
    host::DefaultGaitConfig cfg;
    cfg.cycles = 2;
    host::DhmMotion m = host::defaultGaitMotion(cfg);
    for (auto& q : m.frames) q = m.frames[0]; // frozen: no walking
    host::Context ctx;
    auto r = host::analyseGait(ctx, {}, m);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(r.error().message.find("no walking"), std::string::npos) << r.error().message;
    m.frames.resize(3);
    EXPECT_FALSE(host::analyseGait(ctx, {}, m).ok());
}

TEST(GaitAnalysis, EventsAreFoundByOneMethodThatMovesWithTheMotion) {
    // validate compares the DHM's detected events with the target's, so analyseGait must take its events from
    // detectGaitEvents itself, and an event must move with the motion: the same walk started 20 frames later has
    // every event (away from the cut edge) 20 frames earlier, to within the sub-frame refinement's rounding.
    host::Context ctx;
    auto g = host::defaultReferenceGait(ctx);
    ASSERT_TRUE(g.ok()) << g.error().message;
    auto events = host::detectGaitEvents(host::GaitConfig{}, g->motion);
    ASSERT_TRUE(events.ok()) << events.error().message;
    ASSERT_EQ(events->size(), g->events.size());
    for (size_t i = 0; i < events->size(); ++i) {
        EXPECT_EQ((*events)[i].time, g->events[i].time) << i;
        EXPECT_EQ((*events)[i].kind, g->events[i].kind) << i;
        EXPECT_EQ((*events)[i].foot, g->events[i].foot) << i;
    }
    const size_t cut = 20;
    host::DhmMotion later = g->motion;
    later.frames.erase(later.frames.begin(), later.frames.begin() + long(cut));
    auto shifted = host::detectGaitEvents(host::GaitConfig{}, later);
    ASSERT_TRUE(shifted.ok()) << shifted.error().message;
    const double dt = g->motion.frameTime, shift = double(cut) * dt;
    int compared = 0;
    for (const auto& e : g->events) {
        if (e.time < shift + 0.6 || e.time > double(g->motion.frames.size()) * dt - 0.6) continue; // edges
        const host::GaitEvent* best = nullptr;
        for (const auto& s : *shifted)
            if (s.kind == e.kind && s.foot == e.foot &&
                (!best || std::abs(s.time + shift - e.time) < std::abs(best->time + shift - e.time)))
                best = &s;
        ASSERT_TRUE(best) << "event at " << e.time;
        EXPECT_NEAR(best->time + shift, e.time, 1e-9) << "event at " << e.time;
        ++compared;
    }
    EXPECT_GE(compared, 20);
    // Too few frames: a bad input that names the motion.
    later.frames.resize(5);
    later.source = "short-walk.bvh";
    auto bad = host::detectGaitEvents(host::GaitConfig{}, later);
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(bad.error().message.find("short-walk"), std::string::npos) << bad.error().message;
}
