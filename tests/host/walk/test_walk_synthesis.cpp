// The micro level A6–A9 on real reference clips (label `data`): flat-ground
// fidelity, stride adaptation against the Schwartz 2008 normative speed groups,
// a door threshold, a corner, and bad input.
#include "test_data.h"

#include "walk/reference.h"
#include "walk/validate.h"
#include "walk/walk.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

using namespace host;

namespace {

constexpr double PI = 3.14159265358979323846;
const char* NORMAL = "mocap/bandai/dataset-2_walk_normal_001.bvh";

const GaitReference* reference(const std::string& rel) {
    static std::map<std::string, std::unique_ptr<GaitReference>> cache;
    auto& r = cache[rel];
    if (!r) {
        Context ctx;
        auto g = gaitFromClipFile(ctx, testsupport::dataFile(rel));
        if (!g) {
            ADD_FAILURE() << g.error().message;
            return nullptr;
        }
        r = std::make_unique<GaitReference>(std::move(g).value());
    }
    return r.get();
}

// The acceptance values on a validation walk: hip flexion within 3° and knee within 5° at every phase, both
// within 2° RMS (the method paper reports about 10° and 5°); feet that do not slide (1 mm within the contact band of
// 1 mm), the sole on the plane: neither below it nor the stance foot above it by more than 5 mm; the swing clearance
// kept is 11 mm, or the target's own where it passes lower (never below the floor).
void expectFidelityAndContact(const ValidationResult& r) {
    for (const auto& e : r.errors) {
        if (e.dof.rfind("hip_", 0) != 0 || e.dof.find("_flexion") == std::string::npos) continue;
        EXPECT_LE(e.maxDeg, 3.0) << e.dof;
        EXPECT_LE(e.rmsDeg, 2.0) << e.dof;
    }
    EXPECT_LE(r.kneeMaxDeg, 5.0);
    EXPECT_LE(r.kneeRmsDeg, 2.0);
    EXPECT_LE(r.walk.metrics.footSlipMm, 1.0);
    EXPECT_LE(r.walk.metrics.penetrationMm, 5.0);
    EXPECT_LE(r.walk.metrics.floatMm, 5.0);
    EXPECT_NEAR(r.walkMinClearance, std::clamp(r.targetMinClearance, 0.0, WalkConfig{}.minClearance), 1e-12);
    EXPECT_GE(r.walk.metrics.minSwingClearanceMm, r.walkMinClearance * 1e3 - 1.5);
}

// The clip's validation walk with the clip as reference and target (the method paper's evaluation), into `out`.
void validateAgainstItself(const char* clip, std::optional<ValidationResult>& out) {
    const GaitReference* ref = reference(clip);
    ASSERT_TRUE(ref);
    Context ctx;
    auto r = validateWalk(ctx, ValidateConfig{}, *ref, *ref);
    ASSERT_TRUE(r) << r.error().message;
    out = std::move(r).value();
}

Trajectory straightPath(double length, double pelvisZ) {
    Trajectory t;
    for (double x = 0; x <= length + 1e-9; x += 0.1) t.points.emplace_back(x, 0.0, pelvisZ);
    t.length = length;
    return t;
}

double maxOf(const PhaseCurve& c) {
    return *std::max_element(c.mean.begin(), c.mean.end());
}
double minOf(const PhaseCurve& c) {
    return *std::min_element(c.mean.begin(), c.mean.end());
}

// Left hip flexion over a whole cycle (left stance then left swing) and the
// left knee's swing peak, degrees.
struct Sagittal {
    double hipRange = 0, kneePeak = 0;
};
Sagittal sagittal(const WalkResult& w) {
    const auto c = walkStepCurves(w);
    const int hip = int(DhmDof::HipLFlexion), knee = int(DhmDof::KneeLFlexion);
    Sagittal s;
    s.hipRange =
        (std::max(maxOf(c[0][hip]), maxOf(c[1][hip])) - std::min(minOf(c[0][hip]), minOf(c[1][hip]))) * 180 / PI;
    s.kneePeak = maxOf(c[1][knee]) * 180 / PI; // the left knee swings in right-led steps
    return s;
}

// Schwartz et al. 2008: per speed group (0 very slow … 4 very fast) the mean
// curve of a file, degrees.
std::vector<std::vector<double>> schwartzMeans(const std::string& file) {
    std::ifstream in(testsupport::dataFile("norms/schwartz2008/" + file));
    std::vector<std::vector<double>> groups(5);
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream ss(line);
        std::vector<double> v;
        double x;
        while (ss >> x) v.push_back(x);
        if (v.size() < 16) continue;
        for (int g = 0; g < 5; ++g) groups[size_t(g)].push_back(v[size_t(2 + 3 * g)]);
    }
    return groups;
}

} // namespace

TEST(WalkSynthesis, ReferenceEqualsTargetOnFlatGround) {
    // The active clip is the fast one whose trailing knee the pin straightened before toe-off (8.7° off the clip).
    for (const char* clip :
         {NORMAL, "mocap/bandai/dataset-2_walk_elderly_001.bvh", "mocap/bandai/dataset-2_walk_active_001.bvh"}) {
        WS_REQUIRE_DATA(testsupport::dataFile(clip));
        std::optional<ValidationResult> r;
        validateAgainstItself(clip, r);
        ASSERT_TRUE(r);
        SCOPED_TRACE(clip);
        // What remains of the joint-angle differences sits in double support, where the clip's own heel slides
        // after contact and the DHM's planted feet cannot.
        expectFidelityAndContact(*r);
        // The walk itself: the target's cadence, its stride within 4 % (the clip's feet slide on its floor).
        EXPECT_NEAR(r->dhmCadence, r->targetCadence, 0.5);
        EXPECT_NEAR(r->dhmStride, r->targetStride, 0.04 * r->targetStride);
        // The step the DHM falls short by is within what the target's own stance feet travel over its floor.
        const ClipFootTravel& travel = r->targetFootTravel;
        ASSERT_TRUE(std::isfinite(travel.heelSlide) && std::isfinite(travel.forefoot));
        EXPECT_GT(travel.heelSlide + travel.forefoot, 0.0);
        EXPECT_LE(0.5 * (r->targetStride - r->dhmStride), travel.heelSlide + travel.forefoot);
        EXPECT_TRUE(r->walk.reachedGoal);
        // 100 frames per step; only the final step, to the goal, is marked last (the stride leaves it out).
        for (const auto& s : r->walk.steps) {
            EXPECT_EQ(s.endFrame - s.startFrame, 100u);
            EXPECT_EQ(s.last, &s == &r->walk.steps.back());
        }
    }
}

TEST(WalkSynthesis, ClipsThatSwingLowKeepTheirOwnClearanceAndTheirHipAndKnee) {
    // These clips swing their own foot lower over their floor than the walk's 11 mm. Lifting it to 11 mm bent the
    // hip flexion 3.6-4.7° and the knee up to 5.6° away from the clip. The DHM reproduces the person, so it keeps
    // the target's clearance instead (ValidateConfig::targetClearance), never below the floor.
    for (const char* clip : {"mocap/bandai/dataset-2_walk_elderly_002.bvh", "gaitlab/biomechzoo/HC055A_straight.c3d",
                             "gaitlab/biomechzoo/HC040A_straight.c3d", "gaitlab/biomechzoo/HC002D_straight.c3d"}) {
        WS_REQUIRE_DATA(testsupport::dataFile(clip));
        std::optional<ValidationResult> r;
        validateAgainstItself(clip, r);
        ASSERT_TRUE(r);
        SCOPED_TRACE(clip);
        EXPECT_LT(r->targetMinClearance, WalkConfig{}.minClearance);
        expectFidelityAndContact(*r);
        // With --walk-clearance the same clip keeps 11 mm, its stance foot held or twisting (twisting, HC040A kept
        // 8.8 mm while the clearance vault gave a room of a few microradians its full weight: nearly all of the lift
        // step, none of the rise).
        for (const bool twist : {false, true}) {
            ValidateConfig keep;
            keep.targetClearance = false;
            keep.walk.stanceFootTwist = twist;
            Context ctx;
            const GaitReference* ref = reference(clip);
            auto k = validateWalk(ctx, keep, *ref, *ref);
            ASSERT_TRUE(k) << k.error().message;
            EXPECT_EQ(k->walkMinClearance, WalkConfig{}.minClearance);
            EXPECT_GE(k->walk.metrics.minSwingClearanceMm, 9.5) << "twist " << twist;
        }
    }
}

TEST(WalkSynthesis, TheStanceFootPivotsOverItsForefootAsTheClipsDoes) {
    // These clips turn their stance foot outwards by up to 15° as the heel rises. Held at its flat yaw, the foot bent
    // the stance hip's rotation 6.1-8.3° (RMS 2.6-3.7°) away from the clip's; pivoting about the forefoot point that
    // carries, it follows the clip, and no sole point slides.
    for (const char* clip :
         {"mocap/bandai/dataset-2_walk_active_001.bvh", "mocap/bandai/dataset-2_walk_masculine_001.bvh",
          "mocap/bandai/dataset-2_walk_masculine_002.bvh"}) {
        WS_REQUIRE_DATA(testsupport::dataFile(clip));
        std::optional<ValidationResult> r;
        validateAgainstItself(clip, r);
        ASSERT_TRUE(r);
        SCOPED_TRACE(clip);
        expectFidelityAndContact(*r);
        for (const auto& e : r->errors) {
            if (e.dof.find("hip_") != 0 || e.dof.find("_internal_rotation") == std::string::npos) continue;
            EXPECT_LE(e.maxDeg, 4.5) << e.dof;
            EXPECT_LE(e.rmsDeg, 2.0) << e.dof;
        }
    }
}

TEST(WalkSynthesis, StrideAdaptationFollowsTheSpeedGroupsOfSchwartz2008) {
    WS_REQUIRE_DATA(testsupport::dataFile(NORMAL));
    WS_REQUIRE_DATA(testsupport::dataFile("norms/schwartz2008/AKnee_FlexExt.txt"));
    const GaitReference* ref = reference(NORMAL);
    ASSERT_TRUE(ref);
    const auto plane = flatWalkPlane(-2, 12, -2, 2, 0.0, 0.02);
    std::map<double, Sagittal> at;
    for (double f : {0.8, 1.0, 1.2}) {
        Context ctx;
        WalkConfig cfg;
        cfg.stride = f * ref->strideLength;
        auto w = synthesiseWalk(ctx, cfg, plane, straightPath(9.0, 0.9), *ref, ref->motion.body);
        ASSERT_TRUE(w) << w.error().message;
        at[f] = sagittal(*w);

        EXPECT_GE(w->metrics.minSwingClearanceMm, 9.5) << "stride x" << f;
        EXPECT_LE(w->metrics.footSlipMm, 1.0) << "stride x" << f;
        EXPECT_LE(w->metrics.floatMm, 5.0) << "stride x" << f;
    }
    const auto hip = schwartzMeans("AHip_FlexExt.txt"), knee = schwartzMeans("AKnee_FlexExt.txt");
    auto range = [](const std::vector<double>& v) {
        return *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end());
    };
    auto peak = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
    // Free speed (group 2) against its neighbours: slow (1) for the shorter
    // stride, fast (3) for the longer one.
    const double hipUp = range(hip[3]) - range(hip[2]), hipDown = range(hip[2]) - range(hip[1]);
    const double kneeUp = peak(knee[3]) - peak(knee[2]), kneeDown = peak(knee[2]) - peak(knee[1]);
    ASSERT_GT(hipUp, 0);
    ASSERT_GT(kneeUp, 0);
    const double dHipUp = at[1.2].hipRange - at[1.0].hipRange, dHipDown = at[1.0].hipRange - at[0.8].hipRange;
    const double dKneeUp = at[1.2].kneePeak - at[1.0].kneePeak, dKneeDown = at[1.0].kneePeak - at[0.8].kneePeak;
    EXPECT_GT(dHipUp, 0);
    EXPECT_LE(dHipUp, 2 * hipUp);
    EXPECT_GT(dHipDown, 0);
    EXPECT_LE(dHipDown, 2 * hipDown);
    EXPECT_GT(dKneeUp, 0);
    EXPECT_LE(dKneeUp, 2 * kneeUp);
    EXPECT_GT(dKneeDown, 0);
    EXPECT_LE(dKneeDown, 2 * kneeDown);
    std::printf("hip range %.1f / %.1f / %.1f deg, knee peak %.1f / %.1f / %.1f "
                "deg (strides x0.8, x1, x1.2); "
                "Schwartz hip range slow/free/fast %.1f/%.1f/%.1f, knee peak "
                "%.1f/%.1f/%.1f\n",
                at[0.8].hipRange, at[1.0].hipRange, at[1.2].hipRange, at[0.8].kneePeak, at[1.0].kneePeak,
                at[1.2].kneePeak, range(hip[1]), range(hip[2]), range(hip[3]), peak(knee[1]), peak(knee[2]),
                peak(knee[3]));
}

TEST(WalkSynthesis, TheSpeedAdaptedKneeMovesTowardTheFasterOrSlowerTrial) {
    // The Bandai dataset-2 trial pairs of one style whose speeds differ by 5 % or more: the reference's curves changed
    // for the target's speed (the knee by the Schwartz 2008 slope in the loading response only) are no further from
    // the target's by events than the reference's own. With the slope over the whole cycle (the swing included,
    // where these trials' knee changes the other way) the adapted replay was worse on 8 of the 10 pairs (normal_001 ->
    // normal_004: 1.19 against 1.15 deg, elderly_002 -> elderly_001: 0.80 against 0.77).
    const char* PAIRS[][2] = {{"normal_001", "normal_002"},   {"normal_001", "normal_003"},
                              {"normal_001", "normal_004"},   {"normal_002", "normal_001"},
                              {"normal_003", "normal_001"},   {"normal_004", "normal_001"},
                              {"elderly_001", "elderly_002"}, {"elderly_002", "elderly_001"},
                              {"elderly_002", "elderly_003"}, {"elderly_003", "elderly_002"}};
    auto clip = [](const char* n) { return std::string("mocap/bandai/dataset-2_walk_") + n + ".bvh"; };
    Context ctx;
    double replay = 0, adapted = 0;
    for (const auto& p : PAIRS) {
        WS_REQUIRE_DATA(testsupport::dataFile(clip(p[0])));
        WS_REQUIRE_DATA(testsupport::dataFile(clip(p[1])));
        const GaitReference *a = reference(clip(p[0])), *b = reference(clip(p[1]));
        ASSERT_TRUE(a && b);
        ASSERT_GE(std::abs(b->speed / a->speed - 1), 0.05) << p[0] << " -> " << p[1];
        auto r = validateWalk(ctx, ValidateConfig{}, *a, *b);
        ASSERT_TRUE(r) << r.error().message;
        const double rep = r->byEvents.replaySummary.meanLegRmsDeg, ad = r->byEvents.adaptedReplaySummary.meanLegRmsDeg;
        EXPECT_LE(ad, rep + 0.005) << p[0] << " -> " << p[1];
        replay += rep / 10, adapted += ad / 10;
    }
    EXPECT_LE(adapted, replay);
    std::printf("pairs 5 %% apart or more: replay %.3f, speed-adapted replay %.3f deg\n", replay, adapted);
    // The knee changes in the loading response only: its swing (from 25 % of the leg's cycle on) is the clip's.
    const GaitReference* ref = reference(clip("normal_001"));
    WalkConfig cfg;
    const auto own = walkdetail::prepareReference(cfg, *ref, ref->motion.body, ref->strideLength, ref->cadence);
    const auto fast = walkdetail::prepareReference(cfg, *ref, ref->motion.body, ref->strideLength, 1.15 * ref->cadence);
    ASSERT_GT(fast.speedChange, 0);
    const int knee = int(DhmDof::KneeLFlexion);
    // Left-led steps: the left knee's cycle is 0.5·φ, so φ 0.2 is 10 % (loading response), φ 0.6 is 30 % (mid-stance).
    EXPECT_GT(fast.curves[0][size_t(knee)].at(0.2), own.curves[0][size_t(knee)].at(0.2) + 0.1 * 3.14159 / 180);
    EXPECT_EQ(fast.curves[0][size_t(knee)].at(0.6), own.curves[0][size_t(knee)].at(0.6));
    // Right-led steps: the left knee's cycle is 0.5 + 0.5·φ, its swing.
    EXPECT_EQ(fast.curves[1][size_t(knee)].mean, own.curves[1][size_t(knee)].mean);
}

TEST(WalkSynthesis, ValidationByDetectedEventsCarriesTheReplayBaseline) {
    // The gait lab's comparison: the DHM's walk analysed as the target was, each normalised by its own detected
    // events, beside the replay of the reference. Replaying the target itself scores exactly 0; another trial of the
    // same style does not.
    const char* OTHER = "mocap/bandai/dataset-2_walk_normal_002.bvh";
    WS_REQUIRE_DATA(testsupport::dataFile(NORMAL));
    WS_REQUIRE_DATA(testsupport::dataFile(OTHER));
    std::optional<ValidationResult> same;
    validateAgainstItself(NORMAL, same);
    ASSERT_TRUE(same);
    const EventValidation& ev = same->byEvents;
    ASSERT_EQ(ev.errors.size(), ev.replayErrors.size());
    ASSERT_FALSE(ev.errors.empty());
    for (size_t i = 0; i < ev.errors.size(); ++i) {
        EXPECT_EQ(ev.errors[i].dof, ev.replayErrors[i].dof);
        EXPECT_EQ(ev.replayErrors[i].maxDeg, 0.0) << ev.replayErrors[i].dof;
    }
    EXPECT_EQ(ev.replaySummary.meanLegRmsDeg, 0.0);
    EXPECT_GT(ev.summary.meanLegRmsDeg, 0.0);
    // Every kind of event is found on the DHM's walk and paired with the target's, about one per step of that foot.
    for (const EventOffset& o : ev.offsets) {
        EXPECT_GE(o.matched, 2);
        EXPECT_TRUE(std::isfinite(o.meanMs) && std::isfinite(o.maxAbsMs));
        EXPECT_LE(std::abs(o.meanMs), o.maxAbsMs + 1e-9);
    }
    EXPECT_NEAR(ev.targetFrameMs, 1e3 * reference(NORMAL)->motion.frameTime, 1e-9);
    EXPECT_GT(ev.dhmStride, 0.0);
    // The DHM's heel strikes come within half of one of the target's frames (33 ms) of the target's (measured: 8 ms;
    // analysed at its own 5 ms frames instead of the target's rate they came 9-17 ms early); its toe-offs within two
    // frames (measured: 39 ms at most; the acceptance of one frame is not met yet). Its stride from the detected heel
    // strikes is within 4 % of the target's, as the footprints' is (the clip's own feet slide on its floor).
    for (const EventOffset& o : ev.offsets)
        EXPECT_LE(o.maxAbsMs, (o.kind == GaitEventKind::InitialContact ? 0.5 : 2.0) * ev.targetFrameMs)
            << (o.foot == Side::Left ? "left " : "right ") << int(o.kind);
    EXPECT_NEAR(ev.dhmStride, same->targetStride, 0.04 * same->targetStride);
    EXPECT_NEAR(ev.dhmStride, same->dhmStride, 0.01 * same->targetStride);
    // Another trial: the replay baseline is no longer 0, and both sides are reported for the same DOF.
    Context ctx;
    auto pair = validateWalk(ctx, ValidateConfig{}, *reference(OTHER), *reference(NORMAL));
    ASSERT_TRUE(pair) << pair.error().message;
    EXPECT_GT(pair->byEvents.replaySummary.meanLegRmsDeg, 0.5);
    std::printf("by events: same clip DHM mean leg rms %.2f deg, events within %.1f ms (frame %.1f ms), stride "
                "%.3f m of %.3f; pair DHM %.2f replay %.2f deg\n",
                ev.summary.meanLegRmsDeg, ev.maxAbsOffsetMs, ev.targetFrameMs, ev.dhmStride, same->targetStride,
                pair->byEvents.summary.meanLegRmsDeg, pair->byEvents.replaySummary.meanLegRmsDeg);
}

TEST(WalkSynthesis, AWalkThatRepeatsTheTargetsFramesScoresZeroByEvents) {
    // The DHM's walk runs from the target's first detected contact to its last, so no event is found at its ends and
    // its curves hold the target's steps but the first and the last. A walk that repeats the target's own frames over
    // that span scores 0 by events against the target's contact span (ValidateConfig::contactSpan), and against the
    // whole clip's curves 0.43° mean leg RMS on normal_001 (knee 0.53°) from the two missing steps alone.
    WS_REQUIRE_DATA(testsupport::dataFile(NORMAL));
    const GaitReference* target = reference(NORMAL);
    ASSERT_TRUE(target);
    const size_t f0 = target->steps.front().startFrame,
                 f1 = std::min(target->steps.back().endFrame, target->motion.frames.size() - 1);
    WalkResult walk;
    walk.motion = target->motion;
    walk.motion.frames.assign(target->motion.frames.begin() + long(f0), target->motion.frames.begin() + long(f1) + 1);
    for (const GaitStep& s : target->steps) {
        WalkStep w;
        w.leading = s.leading;
        w.startFrame = s.startFrame - f0, w.endFrame = std::min(s.endFrame, f1) - f0;
        walk.steps.push_back(w);
    }
    Context ctx;
    auto whole = validateByEvents(ctx, GaitConfig{}, walk, *target, *target);
    ASSERT_TRUE(whole) << whole.error().message;
    EXPECT_GT(whole->summary.meanLegRmsDeg, 0.2);
    auto ev = validateByEvents(ctx, GaitConfig{}, walk, *target, *target, nullptr, true);
    ASSERT_TRUE(ev) << ev.error().message;
    ASSERT_FALSE(ev->errors.empty());
    for (const JointDifference& e : ev->errors) EXPECT_LT(e.maxDeg, 1e-6) << e.dof;
    EXPECT_EQ(ev->replaySummary.meanLegRmsDeg, 0.0);
    EXPECT_NEAR(ev->dhmStride, ev->targetStride, 1e-9);
    // The span drops exactly the clip's first and last steps.
    auto span = contactSpanGait(ctx, GaitConfig{}, *target);
    ASSERT_TRUE(span) << span.error().message;
    EXPECT_EQ(span->steps.size() + 2, target->steps.size());
}

TEST(WalkSynthesis, TheFlatStanceFootTwistsAboutItsContactPointAsTheClipsDoes) {
    // The clip's flat stance foot turns on the floor (6.2° outwards on normal_001's left foot between φ 0.4 and 0.8);
    // held at its yaw, the turn lands in the stance hip's rotation (6.05° max by events). Twisting about the loaded
    // contact point (WalkConfig::stanceFootTwist, the default) follows the clip: measured MEASURED_ROT max. The slip at
    // the loaded point stays within 1 mm either way, while the other sole points turn over the floor with the
    // twisting foot (solePointSlipMm, MEASURED_SOLE mm) and stay put with the held one.
    WS_REQUIRE_DATA(testsupport::dataFile(NORMAL));
    const GaitReference* ref = reference(NORMAL);
    ASSERT_TRUE(ref);
    double rotation[2] = {0, 0}, soleSlip[2] = {0, 0};
    for (int twist = 0; twist < 2; ++twist) {
        ValidateConfig cfg;
        cfg.walk.stanceFootTwist = twist == 1;
        Context ctx;
        auto r = validateWalk(ctx, cfg, *ref, *ref);
        ASSERT_TRUE(r) << r.error().message;
        for (const auto& e : r->byEvents.errors)
            if (e.dof.find("_internal_rotation") != std::string::npos && e.dof.rfind("hip_", 0) == 0)
                rotation[twist] = std::max(rotation[twist], e.maxDeg);
        EXPECT_LE(r->walk.metrics.footSlipMm, 1.0) << "twist " << twist;
        EXPECT_LE(r->walk.metrics.penetrationMm, 5.0) << "twist " << twist;
        EXPECT_LE(r->walk.metrics.floatMm, 5.0) << "twist " << twist;
        soleSlip[twist] = r->walk.metrics.solePointSlipMm;
        std::printf("twist %d: hip rotation max %.2f deg, slip %.2f mm at the loaded point, %.2f mm any sole point\n",
                    twist, rotation[twist], r->walk.metrics.footSlipMm, soleSlip[twist]);
    }
    EXPECT_GT(rotation[0], 5.0) << "held foot";
    EXPECT_LE(rotation[1], 3.0) << "twisting foot";
    EXPECT_LE(soleSlip[0], 1.0) << "held foot: no sole point moves";
    EXPECT_GT(soleSlip[1], 3.0) << "twisting foot: its other sole points turn over the floor";
}

TEST(WalkSynthesis, StepHeadingsOverTheirStridesKeepTheReferencesStanceHipRotation) {
    // elderly_003 driving the DHM along elderly_001's walk, the stance foot twisting as the clip's (stanceFootTwist).
    // With each step's heading from the pelvis's smoothed velocity at mid-step the reference's curves carry its own
    // heading zigzag from foot to foot (2-5°) into the walk, whose heading follows the target's path: the left hip's
    // internal rotation differs from the target's by 3.04° RMS where replaying the reference differs by 1.36°
    // (+1.68°). Headings over each step's stride (GaitConfig::strideHeading, for the clips and the DHM alike): within
    // 0.2° of replay's RMS on either hip (measured +0.12°, the right hip 0.88° against 0.76°).
    const char* a = "mocap/bandai/dataset-2_walk_elderly_003.bvh";
    const char* b = "mocap/bandai/dataset-2_walk_elderly_001.bvh";
    WS_REQUIRE_DATA(testsupport::dataFile(a));
    double worst[2] = {0, 0}; // DHM less replay, hip internal rotation RMS, the worse side
    for (int stride = 0; stride < 2; ++stride) {
        GaitConfig gc;
        gc.strideHeading = stride == 1;
        Context ctx;
        auto ga = gaitFromClipFile(ctx, testsupport::dataFile(a), gc);
        auto gb = gaitFromClipFile(ctx, testsupport::dataFile(b), gc);
        ASSERT_TRUE(ga && gb);
        ValidateConfig cfg;
        cfg.gait = gc;
        cfg.walk.stanceFootTwist = true;
        auto r = validateWalk(ctx, cfg, *ga, *gb);
        ASSERT_TRUE(r) << r.error().message;
        const auto& ev = r->byEvents;
        for (size_t i = 0; i < ev.errors.size(); ++i)
            if (ev.errors[i].dof.find("_internal_rotation") != std::string::npos &&
                ev.errors[i].dof.rfind("hip_", 0) == 0)
                worst[stride] = std::max(worst[stride], ev.errors[i].rmsDeg - ev.replayErrors[i].rmsDeg);
        EXPECT_LE(r->walk.metrics.footSlipMm, 1.0) << "stride heading " << stride;
        std::printf("stride heading %d: hip rotation rms DHM less replay %+.2f deg (worse side)\n", stride,
                    worst[stride]);
    }
    EXPECT_GT(worst[0], 1.0) << "mid-step headings";
    EXPECT_LE(worst[1], 0.2) << "stride headings";
}

TEST(WalkSynthesis, AnExactStrideLandsEveryFootprintHalfTheCommandedStrideAhead) {
    // The key-frame posture, moved on by the clip's heel settle, lands the heel short of the clip's step (1.7 % of
    // normal_001's stride, measured on the detected heel strikes; 3.2 % at the contact posture's heel alone).
    // WalkConfig::exactStride lands each footprint half the commanded stride ahead instead: within 1 % on the
    // footprints and on the heel strikes that the gait analysis finds on the DHM's walk, the knee still within 5° of
    // the clip by events (measured 1.7°).
    WS_REQUIRE_DATA(testsupport::dataFile(NORMAL));
    const GaitReference* ref = reference(NORMAL);
    ASSERT_TRUE(ref);
    ValidateConfig cfg;
    cfg.walk.exactStride = true;
    Context ctx;
    auto r = validateWalk(ctx, cfg, *ref, *ref);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_NEAR(r->dhmStride, r->targetStride, 0.01 * r->targetStride);
    EXPECT_NEAR(r->byEvents.dhmStride, r->targetStride, 0.01 * r->targetStride);
    EXPECT_LE(r->byEvents.summary.kneeMaxDeg, 5.0);
    EXPECT_LE(r->walk.metrics.footSlipMm, 1.0);
    EXPECT_TRUE(r->walk.reachedGoal);
    // Held at the key-frame's landing, the same walk falls short by more than 1 %.
    auto held = validateWalk(ctx, ValidateConfig{}, *ref, *ref);
    ASSERT_TRUE(held) << held.error().message;
    EXPECT_LT(held->byEvents.dhmStride, 0.99 * held->targetStride);
}

TEST(WalkSynthesis, TheLevelFootprintLiesWhereTheClipsHeelComesToRest) {
    // The detected contact (the foot centre's fastest descent) comes before the clip's heel is down: normal_001's
    // heel still moves on 10.6 mm (mean over its steps) to where it rests, and the level footprint taken at the
    // contact posture's heel left the DHM's stride (from its detected heel strikes) 3.2 % short of the clip's. With
    // the footprint where the clip's heel rests (WalkReference::heelSettle) it is 1.7 % short (what
    // remains was not traced: the stance knee and ankle run 2-5° off the clip's frames through loading response).
    // 2 % lies between the two.
    WS_REQUIRE_DATA(testsupport::dataFile(NORMAL));
    const GaitReference* ref = reference(NORMAL);
    ASSERT_TRUE(ref);
    Context ctx;
    auto r = validateWalk(ctx, ValidateConfig{}, *ref, *ref);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_GT(r->byEvents.dhmStride, 0.98 * r->targetStride);
    EXPECT_LT(r->byEvents.dhmStride, 1.01 * r->targetStride);
    EXPECT_LE(r->walk.metrics.footSlipMm, 1.0);
    EXPECT_TRUE(r->walk.reachedGoal);
    // At the contact posture's heel (the walk's default) the same walk falls short by more than 2 %.
    ValidateConfig atContact;
    atContact.heelSettle = false;
    auto held = validateWalk(ctx, atContact, *ref, *ref);
    ASSERT_TRUE(held) << held.error().message;
    EXPECT_LT(held->byEvents.dhmStride, 0.98 * held->targetStride);
}

TEST(WalkSynthesis, StepsOverADoorThreshold) {
    WS_REQUIRE_DATA(testsupport::dataFile(NORMAL));
    const GaitReference* ref = reference(NORMAL);
    ASSERT_TRUE(ref);
    // A 2 cm high, 8 cm wide strip of walk points across the path at x = 2.5 m.
    EnvironmentModel m = flatWalkPlane(-2, 8, -2, 2, 0.0, 0.02);
    size_t strip = 0;
    for (auto& p : m.points)
        if (p.x >= 2.5f - 1e-4f && p.x < 2.58f - 1e-4f) p.z = 0.02f, ++strip;
    ASSERT_GT(strip, 0u);
    Context ctx;
    auto w = synthesiseWalk(ctx, WalkConfig{}, m, straightPath(5.0, 0.9), *ref, ref->motion.body);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_TRUE(w->reachedGoal);
    EXPECT_GE(w->metrics.minSwingClearanceMm,
              10.0); // the swing sole clears the strip top by ≥ 1 cm
    EXPECT_LE(w->metrics.penetrationMm, 5.0);
    EXPECT_LE(w->metrics.floatMm, 5.0);
    EXPECT_LE(w->metrics.footSlipMm, 1.0);
    // Every footprint lies flat: the sole (heel to toe tip along the walking
    // direction) never straddles the strip.
    const DhmPose neutral = dhmForwardKinematics(ref->motion.body, DhmPosture{});
    const double footLength =
        neutral.position[size_t(DhmPoint::ToeTipL)].x - neutral.position[size_t(DhmPoint::HeelL)].x;
    for (const auto& f : w->footprints) {
        const double heel = f.heel.x, toe = f.heel.x + footLength;
        const bool straddles = heel < 2.5 && toe > 2.5 + 0.01;
        EXPECT_FALSE(straddles && heel < 2.58) << "footprint at x = " << heel;
    }
    // The walk passes the strip.
    EXPECT_GT(w->motion.frames.back()[0], 3.0);
}

TEST(WalkSynthesis, TurnsACornerSmoothlyWithoutCrossingTheLegs) {
    WS_REQUIRE_DATA(testsupport::dataFile(NORMAL));
    const GaitReference* ref = reference(NORMAL);
    ASSERT_TRUE(ref);
    // 3 m straight along +x, a quarter circle of radius 1 m to the left, 3 m
    // along +y (a corridor corner).
    Trajectory t;
    for (double x = 0; x < 3.0; x += 0.05) t.points.emplace_back(x, 0.0, 0.9);
    for (double a = 0; a < PI / 2; a += 0.05) t.points.emplace_back(3.0 + std::sin(a), 1.0 - std::cos(a), 0.9);
    for (double y = 1.0; y <= 4.0 + 1e-9; y += 0.05) t.points.emplace_back(4.0, y, 0.9);
    const auto plane = flatWalkPlane(-2, 7, -3, 7, 0.0, 0.025);
    Context ctx;
    auto w = synthesiseWalk(ctx, WalkConfig{}, plane, t, *ref, ref->motion.body);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_TRUE(w->reachedGoal);
    const double finalHeading = w->headingOfFrame.back();
    EXPECT_NEAR(finalHeading, PI / 2, 0.2);
    // No leg crossing: the left ankle stays left of the right one in the walking
    // frame.
    EXPECT_GT(w->metrics.minFootSeparation, 0.02);
    // Smooth: the heading turns at a constant rate within each step, never faster
    // than the per-step limit allows, and the 90° corner takes several steps.
    EXPECT_LE(w->metrics.maxYawRateDegPerFrame, WalkConfig{}.maxTurnPerStep * 180 / PI / 100 + 1e-6);
    for (const auto& s : w->steps) EXPECT_LE(std::abs(s.turn), WalkConfig{}.maxTurnPerStep + 1e-9);
    EXPECT_LE(w->metrics.footSlipMm, 1.0);
    EXPECT_LE(w->metrics.penetrationMm, 5.0);
    EXPECT_LE(w->metrics.floatMm, 5.0);
}

TEST(WalkSynthesis, BadInputIsAClearErrorOrAReportedFallback) {
    WS_REQUIRE_DATA(testsupport::dataFile(NORMAL));
    const GaitReference* ref = reference(NORMAL);
    ASSERT_TRUE(ref);
    const auto plane = flatWalkPlane(-2, 6, -2, 2, 0.0, 0.02);
    const auto path = straightPath(4.0, 0.9);
    Context ctx;
    for (double stride : {-0.5, 2.5}) {
        WalkConfig cfg;
        cfg.stride = stride;
        auto w = synthesiseWalk(ctx, cfg, plane, path, *ref, ref->motion.body);
        ASSERT_FALSE(w);
        EXPECT_EQ(w.error().code, ErrorCode::BadInput);
        EXPECT_NE(w.error().message.find("stride"), std::string::npos);
    }
    // A reference with no detected steps.
    GaitReference empty = *ref;
    empty.steps.clear();
    auto w0 = synthesiseWalk(ctx, WalkConfig{}, plane, path, empty, ref->motion.body);
    ASSERT_FALSE(w0);
    EXPECT_NE(w0.error().message.find("no detected steps"), std::string::npos);
    // The walk points end 1.5 m into a 4 m path: the walk stops there, reported,
    // without hanging.
    const auto shortPlane = flatWalkPlane(-2, 1.5, -2, 2, 0.0, 0.02);
    auto w1 = synthesiseWalk(ctx, WalkConfig{}, shortPlane, path, *ref, ref->motion.body);
    ASSERT_TRUE(w1) << w1.error().message;
    EXPECT_FALSE(w1->reachedGoal);
    EXPECT_LT(w1->motion.frames.back()[0], 2.0);
    // No walk points under the start at all: an error naming the start.
    const auto elsewhere = flatWalkPlane(10, 12, 10, 12, 0.0, 0.02);
    auto w2 = synthesiseWalk(ctx, WalkConfig{}, elsewhere, path, *ref, ref->motion.body);
    ASSERT_FALSE(w2);
    EXPECT_NE(w2.error().message.find("start"), std::string::npos);
    // A stride the legs cannot reach (2 m for a 1.1 m child): shorter steps,
    // reported per step, no crash.
    WalkConfig far;
    far.stride = 2.0;
    auto child = dhmBodyFromHeight(1.1);
    ASSERT_TRUE(child);
    auto w3 = synthesiseWalk(ctx, far, plane, path, *ref, *child);
    ASSERT_TRUE(w3) << w3.error().message;
    EXPECT_GT(w3->metrics.fallbacks, 0);
    bool reported = false;
    for (const auto& s : w3->steps) reported = reported || s.fallback.find("unreachable") != std::string::npos;
    EXPECT_TRUE(reported);
    // A trajectory of one point.
    Trajectory one;
    one.points.emplace_back(0, 0, 0.9);
    EXPECT_FALSE(synthesiseWalk(ctx, WalkConfig{}, plane, one, *ref, ref->motion.body));
}
