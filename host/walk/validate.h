#pragma once
// Flat-ground validation of the micro level: the DHM walks the target clip's
// walk (its stride, cadence, pelvis path and so its heading changes) on a
// generated flat plane of walk points, using only the reference clip's phase
// curves and key-frames, and its joint angles are compared with the target's
// after phase normalisation. Reference equal to target is the method paper's
// evaluation; another trial of the same person is the harder one.

#include "core/context.h"
#include "core/result.h"
#include "dhm/retarget.h"
#include "gait/gait.h"
#include "walk/walk.h"

#include <filesystem>
#include <limits>
#include <vector>

namespace host {

struct ValidateConfig {
    WalkConfig walk; ///< stride, cadence and first foot are set from the target
    /// The DHM reproduces the person: where the target's own swing foot passes lower over its floor than
    /// walk.minClearance (the DHM's sole points on some gait-lab clips pass at or below their floor), the walk keeps
    /// the target's clearance instead, never below 0, so that the lift does not bend the hip and knee away from the
    /// person's. false keeps walk.minClearance.
    bool targetClearance = true;
    /// The walk's WalkConfig::heelSettle for the validation (the level footprint where the clip's heel rests); false
    /// takes walk.heelSettle as given.
    bool heelSettle = true;
    /// The walk's WalkConfig::forefootAdvance for the validation (the level footprint ahead by the clip's forefoot's
    /// roll and slide to the contact); false takes walk.forefootAdvance as given. Off: it brings more strides within
    /// 1 % (17 → 9 of 28 failing), but the key-frame posture stretched onto the further footprint fails the knee on
    /// 10 clips instead of 8 and moves the toe-offs further off (measurements.md, "The stride's shortfall").
    bool forefootAdvance = false;
    double planeSpacing = 0.02; ///< metres between the flat plane's walk points, [0.005, 0.2]
    double planeMargin = 1.5;   ///< metres the plane extends beyond the target's path, [0.5, 20]
    /// The analysis of the DHM's motion for the event-based comparison; the reference and target should have been
    /// analysed with the same (gaitFromClipFile(…, ValidateConfig{}.gait); its own default is GaitConfig{}), so that
    /// one method finds every event. Each step's heading over its stride (GaitConfig::strideHeading, off in the
    /// walk's default): the mid-step pelvis direction zigzags from foot to foot (mean change from one step to the
    /// next 3-9° on the Bandai elderly, old and childish clips), the clip's curves relative to it turn the DHM's pelvis
    /// off its path by as much, alternating by foot, and the key-frame posture at contact lands the swing heel short
    /// of the clip's step: dataset-1 childish_001's stride 3.0 % short, 0.04 % long with stride headings
    /// (measurements.md, "The stride's shortfall: the step headings' zigzag and the clip's forefoot").
    GaitConfig gait = [] {
        GaitConfig g;
        g.strideHeading = true;
        return g;
    }();
    /// The event-based comparison takes the clips' curves over their contact spans (EventValidation; off: the whole
    /// clips' curves).
    bool contactSpan = false;
};

/// How far the clip's stance feet move forward over its floor in a step (metres along the step's heading, mean
/// over the steps followed by another): the heel from contact to φ 0.3 (the slide after heel strike), and the ball
/// (the sole point under the toe joint) from φ 0.3 to just before that foot's toe-off (φ toe-off − 0.05 of the next
/// step, 0.15 where none was detected; it includes the pad's rolling). A planted foot does neither, so the DHM
/// covers the clip's stride with its joint angles less this travel. NaN without two steps.
struct ClipFootTravel {
    double heelSlide = std::numeric_limits<double>::quiet_NaN();
    double forefoot = std::numeric_limits<double>::quiet_NaN();
};

/// Joint-angle differences summarised per joint group: the largest max and RMS among the hip (flexion, abduction,
/// internal rotation), knee and ankle DOF of both sides, and the mean RMS over all of them (meanLegRmsDeg, the
/// cross-trial figure of merit).
struct JointSummary {
    double hipMaxDeg = 0, hipRmsDeg = 0, kneeMaxDeg = 0, kneeRmsDeg = 0, ankleMaxDeg = 0, ankleRmsDeg = 0;
    double meanLegRmsDeg = 0;
};
JointSummary summariseJointDifferences(const std::vector<JointDifference>& errors);

/// One kind of gait event (a foot's heel strike or toe-off) of the DHM's walk against the target's, both found by
/// detectGaitEvents. A DHM event's time is carried onto the target's clock step by step (the DHM's step k, from one
/// synthesised contact to the next, onto the target's step k, linearly), then paired with the target's nearest
/// event of the same foot and kind within half a step. Milliseconds; + means the DHM's event comes later.
struct EventOffset {
    Side foot = Side::Left;
    GaitEventKind kind = GaitEventKind::InitialContact;
    int matched = 0; ///< DHM events paired with a target event
    double meanMs = std::numeric_limits<double>::quiet_NaN();
    double maxAbsMs = std::numeric_limits<double>::quiet_NaN();
};

/// The comparison the way a gait lab makes it: the DHM's motion analysed by analyseGait as the target clip was (its
/// own heel strikes and toe-offs), each walk's step curves normalised by its own events; and the replay baseline:
/// the reference clip's own curves (normalised by its own events) against the target's, i.e. what replaying the
/// reference would score. With reference = target the replay scores 0.
///
/// With contactSpan every walk is analysed over the same kind of span (contactSpanGait): the DHM's walk runs from
/// the target's first contact to its last, where no event can be detected, so its curves hold the target's steps but
/// the first and the last; the target's and the reference's curves are then taken over their own contact spans alike.
/// Against the whole clip's curves a walk that repeated the target's steps exactly scores 0.09-0.48° mean leg RMS on
/// the Bandai dataset-2 clips (knee 0.16-0.73°) from the two steps alone. Off by default: the DHM walks every step
/// from the reference's mean curves over all its steps, and against the span's curves the clips' own knee max
/// (reference = target) rose from 3.76 to 4.22° in the mean while the trial pairs stayed as they were
/// (measurements.md, "Where the DHM's knee and ankle lose to replay").
struct EventValidation {
    std::vector<JointDifference> errors; ///< DHM against target, per angle DOF, both leading sides
    /// The DHM's step curves by its own events ([leading side][DOF]; a side without detected steps left empty).
    std::array<std::array<PhaseCurve, DHM_DOFS>, 2> dhmStepCurves{};
    JointSummary summary;                      ///< of errors
    std::vector<JointDifference> replayErrors; ///< reference against target, the same DOF in the same order
    JointSummary replaySummary;                ///< of replayErrors
    /// The reference's curves as the walk takes them, changed for the walk's speed (WalkConfig::speedAdaptation; the
    /// reference's own without it), against the target's: what replaying the speed-adapted reference would score.
    /// Set by validateWalk (validateByEvents with adaptedReference); the difference to replayErrors is the speed
    /// model's own part in the DHM's result.
    std::vector<JointDifference> adaptedReplayErrors;
    JointSummary adaptedReplaySummary; ///< of adaptedReplayErrors
    /// Heel strike left, right, toe-off left, right.
    std::array<EventOffset, 4> offsets;
    double maxAbsOffsetMs = 0; ///< over offsets
    double targetFrameMs = 0;  ///< the target clip's frame time, ms (the acceptance's "1 frame")
    double dhmStride = 0;      ///< m, from the DHM's detected heel strikes (its gait cycles, as the target's)
    double targetStride = 0;   ///< m, the target's stride over the curves' span (the whole clip, or its contact span)
    double dhmCadence = 0;     ///< steps/min, from the same events
    /// The DHM's detected steps led by the left [0] and the right [1] foot; a side without any is left out of errors.
    std::array<int, 2> dhmSteps{};
    double replayToeOffMs = std::numeric_limits<double>::quiet_NaN(); ///< the reference's mean toe-off phase less
                                                                      ///< the target's, times its step time
};

struct ValidationResult {
    WalkResult walk;
    Trajectory trajectory; ///< the target's pelvis path the DHM followed
    /// DHM against the target, per angle DOF: both step curves (left- and
    /// right-led steps), max and RMS over φ.
    std::vector<JointDifference> errors;
    double targetStride = 0, targetCadence = 0, targetSpeed = 0,
           targetHeadingChange = 0; ///< m, steps/min, m/s, rad
    /// dhmStride: twice the mean step length, the final step (WalkStep::last, as long as what remained of the
    /// target's path) left out.
    double dhmStride = 0, dhmCadence = 0, dhmSpeed = 0, dhmHeadingChange = 0;
    /// Metres: the target's own lowest swing sole point over its floor in mid-swing (the walk's measure), and the
    /// clearance the walk kept.
    double targetMinClearance = 0, walkMinClearance = 0;
    /// The target's stance feet's travel over its floor per step (clipStanceFootTravel).
    ClipFootTravel targetFootTravel;
    /// Summaries over both sides: the largest max and RMS among hip
    /// flexion/abduction/rotation, knee, ankle DOF.
    double hipMaxDeg = 0, hipRmsDeg = 0, kneeMaxDeg = 0, kneeRmsDeg = 0, ankleMaxDeg = 0, ankleRmsDeg = 0;
    /// The errors above use the DHM's synthesised step phase; byEvents normalises both walks by their detected events
    /// and carries the replay baseline.
    EventValidation byEvents;
};

/// Validates against a target. The DHM's body is the target's
/// (target.motion.body).
Result<ValidationResult> validateWalk(Context& ctx, const ValidateConfig& cfg, const GaitReference& reference,
                                      const GaitReference& target);

using StepCurveSet = std::array<std::array<PhaseCurve, DHM_DOFS>, 2>;

/// The clip analysed again over its frames from its first detected contact to its last (the span the DHM's walk of
/// it covers), by analyseGait with `cfg`: the contacts at the span's ends are not detected, as on the DHM's walk.
/// Errors (BadInput): the span holds fewer than two alternating detected heel strikes.
Result<GaitReference> contactSpanGait(Context& ctx, const GaitConfig& cfg, const GaitReference& clip);

/// The event-based comparison of a finished walk (EventValidation). `walk` walked the target's steps (validateWalk).
/// `adaptedReference`: the reference's curves as the walk took them, for adaptedReplayErrors (left empty without);
/// `contactSpan`: the clips' curves over their contact spans (EventValidation).
/// Errors (BadInput): the DHM's motion, or with contactSpan the target's or the reference's contact span, has fewer
/// than two alternating detected heel strikes.
Result<EventValidation> validateByEvents(Context& ctx, const GaitConfig& cfg, const WalkResult& walk,
                                         const GaitReference& reference, const GaitReference& target,
                                         const StepCurveSet* adaptedReference = nullptr, bool contactSpan = false);

/// The clip's own lowest swing sole point above its floor in mid-swing (metres), measured as the walk measures
/// the DHM's (walk.h: WalkMetrics::minSwingClearanceMm), over its steps with a detected toe-off; NaN without any.
double clipSwingClearance(const GaitReference& clip);

/// The clip's stance-foot travel (ClipFootTravel).
ClipFootTravel clipStanceFootTravel(const GaitReference& clip);

/// Reads a clip (.bvh or .c3d), retargets it onto the DHM and analyses its
/// gait; errors name the file.
Result<GaitReference> gaitFromClipFile(Context& ctx, const std::filesystem::path& file, const GaitConfig& cfg = {});

/// The per-DOF differences of two sets of step curves (both leading sides),
/// angle DOF only.
std::vector<JointDifference> stepCurveDifferences(const std::array<std::array<PhaseCurve, DHM_DOFS>, 2>& a,
                                                  const std::array<std::array<PhaseCurve, DHM_DOFS>, 2>& b);

} // namespace host
