#pragma once
// The micro level A6–A9: a DHM walks along a pelvis trajectory over
// walk-surface points, step by step, adapting one reference clip of flat
// walking to the ground, the stride and the turns.
//
// Per step (φ from 0 at the leading foot's initial contact to 1 at the other
// foot's, 100 frames at φ += 0.01):
//  A6  Locomotion vector. The trajectory is resampled every half stride (one
//  step length) into points s_k; when the
//      pelvis x_c has passed s_k the sub-goal is x_t = s_{k+2} (about one
//      stride ahead) and v = (x_t − x_c)/|x_t − x_c| (horizontal); here v is the
//      direction of the path's chord from the point abreast of x_c to x_t, turned
//      towards the path by a share of x_c's lateral offset from it, and the s_k
//      round off every corner sharper than half the per-step turn limit (so the
//      heading neither takes up the pelvis's sway nor swings past a corner). Footprint: a
//      vertical cylinder (FootprintSearchConfig) centred one stride ahead of
//      the swing foot's last heel position, measured from the stance heel: half
//      a stride along v and the clip's step width to the swing side; of the
//      walk points inside, the height subset with the most points wins; x_f is
//      its centroid.
//  A7  Target posture at φ = 1: the clip's key-frame posture at initial
//  contact, moved by CCD inverse kinematics on
//      the 14 leg DOF until the swing heel reaches x_f with the stance foot
//      where it stands; every DOF stays in its range of motion; symmetric hip
//      angles: the hip flexions change by equal and opposite amounts (one
//      coupled DOF).
//  A8  Stance leg: a clamped cubic spline per DOF through the clip's key-frame
//  angles at φ = 0.4, 0.5, 0.6 that meets
//      the current posture at 0 and the target at 1, with end slopes from local
//      cubic fits (the DHM's own last frames at 0, the clip around φ = 1 at 1).
//      Turning: the pelvis heading turns linearly from the previous to the new
//      v while the stance foot keeps its footprint's yaw, so the stance hip's
//      internal/external rotation grows frame by frame to the angle between the
//      two locomotion vectors.
//  A9  Swing leg: the pelvis follows from the stance leg (the stance foot rolls
//  over heel, ball and toe tip without
//      sliding and rests on the walk points); the swing ankle follows a clamped
//      cubic spline through the clip's key-frame ankle positions (relative to
//      the pelvis, in the heading frame) at φ = 0.2, 0.4, 0.6, 0.8, 0.9 that
//      meets the current and target ankle positions with end velocities as
//      above; hip flexion, abduction and knee flexion come from analytic IK
//      along the path. The upper body follows the clip, phase-aligned.
//
// Interpolation (WalkConfig::interpolation): `KeyFrames` is the spline of the
// method itself, through the key-frames only. `Displacement` (default) splines
// the difference to the clip through the same knots (zero at the key-frames,
// the end differences at 0 and 1: motion warping, Witkin & Popović 1995), so
// between the knots the DHM keeps the clip's own curve instead of a spline's.
// Both keep the key-frame values and meet the same ends.
//
// Stride adaptation: with a stride s = w / w_clip times the clip's, the
// footprint moves by half the stride change, the key-frame ankle positions move
// s times as far fore and aft of the pelvis, and the swing knee's flexion above
// its lowest swing value scales by 1 + swingKneeGain·(s − 1) (Schwartz et al.
// 2008: hip range and knee swing peak grow with speed). The cadence stays the
// clip's, so speed scales with the stride.
//
// Safety: the swing foot's sole points are lifted by a smooth bump where they
// would pass closer than minClearance to the walk points beneath (a door
// threshold), by the least change of the swing hip and knee and the stance
// ankle (vaulting); the trailing foot stays pinned where it stands until the
// clip's toe-off. A sole point keeps the place where it touched down. Coordinates are the model's local metres (+Z up);
// the motion's pelvis positions are in the same frame.

#include "core/context.h"
#include "core/result.h"
#include "dhm/dhm.h"
#include "gait/gait.h"
#include "model/environment_model.h"
#include "route/trajectory.h"
#include "walk/walk_points.h"

#include <optional>
#include <string>
#include <vector>

namespace host {

enum class WalkInterpolation { Displacement, KeyFrames };

/// How a step moves over the ground: on one level, over a riser of a stair (up or down), or on a ramp.
enum class StepMode { Level, StairsUp, StairsDown, RampUp, RampDown };
/// "level", "stairs_up", "stairs_down", "ramp_up", "ramp_down".
const char* stepModeName(StepMode m);
/// Why an unsupported step's height over the walk points below it is not measured (WalkStep::unsupportedFloatMm NaN):
/// the text's "not measured: " reason (legs.h: SUPPORT_SEARCH_RADIUS, and the 0.3 m the look-up goes down).
inline constexpr const char* UNSUPPORTED_UNMEASURED = "no walk point within 15 cm of the sole in plan and 0.3 m below";
/// How the feet take a flight: one foot per tread (step-over-step), or both feet on each tread, the same foot leading
/// (step-to, as people with little strength or balance climb).
enum class StairPattern { StepOverStep, StepTo };

/// The strides a walk accepts, as multiples of its reference clip's (WalkConfig::stride): measured on the office, a
/// 0.9 m stride of the built-in gait's 1.28 m (0.7) keeps the feet within 1.2 mm of slip, a 0.7 m one (0.55) slides
/// them by 0.1 m.
constexpr double STRIDE_RATIO_MIN = 0.7, STRIDE_RATIO_MAX = 1.5;

struct WalkConfig {
    /// Stride length (heel to heel of one foot), metres, (0, 2] and within [STRIDE_RATIO_MIN, STRIDE_RATIO_MAX]
    /// times the reference clip's stride (the range the adaptation works in; shorter strides land the swing foot
    /// on the stance foot); 0 takes the reference clip's stride.
    double stride = 0;
    /// Steps per minute, [20, 250]; 0 takes the reference clip's cadence.
    double cadence = 0;
    /// Lateral distance between the feet (heel to heel), metres, [0, 0.6]; NaN
    /// takes the reference clip's.
    double stepWidth = std::numeric_limits<double>::quiet_NaN();
    Side firstLeading = Side::Left; ///< the foot that stands first (its heel at
                                    ///< the trajectory's start)
    WalkInterpolation interpolation = WalkInterpolation::Displacement;
    FootprintSearchConfig footprint;
    double minClearance = 0.011; ///< metres the swing sole keeps above the walk
                                 ///< points in mid-swing, [0, 0.2]
    /// Swing knee adaptation: its flexion above the swing's lowest value is
    /// scaled by 1 + gain·(s − 1) for a stride s times the clip's, [0, 2]; one
    /// gain for longer strides, one for shorter. Schwartz et al. (2008) report
    /// the knee swing peak rising 3.9° from slow to free speed but only 1.9° from
    /// free to fast, so the shorter-stride gain is the larger: 0.25 gives about
    /// +3° for a 20 % longer stride, 0.5 about −6° for a 20 % shorter one (before
    /// the clearance lift gives some of it back).
    double swingKneeGain = 0.25;
    double swingKneeGainShorter = 0.5;
    double ikTolerance = 0.002;  ///< metres: CCD stops when the swing heel is this
                                 ///< close to x_f, (0, 0.05]
    double maxReachError = 0.02; ///< metres: a larger CCD residual makes the
                                 ///< footprint unreachable, (0, 0.5]
    int ccdIterations = 40;      ///< CCD sweeps over the leg DOF, [1, 1000]
    double maxTurnPerStep = 0.6; ///< radians of heading change one step may take, (0, π/2]
    /// The share of the pelvis's lateral offset from the trajectory that a level step's heading turns back by, [0, 1]
    /// (walk.h, A6): 0.5 follows a route's path within 2.3° of its direction and 5 cm of it; 1 aims the pelvis itself
    /// at the sub-goal, as validate does, where the trajectory is the person's own pelvis path and its wander the
    /// person's.
    double headingLateralGain = 0.5;
    int maxSteps = 0;              ///< 0: 3 × trajectory length / step length + 20
    double goalTolerance = 0.0;    ///< metres of trajectory left at which the walk
                                   ///< stops; 0: half a step length
    double nosingClearance = 0.02; ///< metres the swing sole keeps above every stair nosing it passes, [0, 0.2]
    int stallSteps = 3;            ///< steps without progress along the trajectory that end the walk, [1, 100]
    StairPattern stairPattern = StairPattern::StepOverStep;
    /// The flat stance foot of a level step twists on the floor about the sole point that carries it (the heel early
    /// in stance, the ball late) as the clip's own stance foot turns relative to the heading, so that the stance
    /// hip's rotation stays the clip's; the foot's other sole points then turn over the floor about it
    /// (WalkMetrics::footSlipMm measures the slip at that point). On ground sloped 1° or more along the step (a
    /// ramp) the foot holds its yaw all the same. The default; false holds the flat foot's yaw, and the stance hip's
    /// rotation takes up the clip's turn (`--no-twist`).
    bool stanceFootTwist = true;
    /// Each level footprint lands half the commanded stride ahead of the stance heel (the CCD target posture
    /// reaches it), instead of where the clip's key-frame posture puts the heel with a planted stance foot (short of
    /// the clip's own step by the slide of its feet on its floor). false keeps the key-frame's landing.
    bool exactStride = false;
    /// The level footprint lies where the clip's heel comes to rest after its detected contact, not where the
    /// key-frame posture at that contact holds it: the natural landing moves on along the heading by the clip's heel
    /// settle (its leading heel's travel from the detected contact to φ 0.3, mean over its steps; 1.6-22.5 mm on the
    /// shared clips, 12.2 mm on the built-in gait). Off by default in the walk: with it the built-in gait's ramp
    /// descents slip 4.1-5.8 mm (bound 3) and seven walk tests on ramps, stairs and office-small fail; validate turns
    /// it on (ValidateConfig::heelSettle), where it brings the strides within 0.4-4.6 % of the clips' (measurements.md,
    /// "The level footprint where the clip's heel rests"). exactStride replaces the natural landing either way.
    bool heelSettle = false;
    /// The level footprint lies ahead of the key-frame's heel also by the clip's forefoot advance
    /// (WalkReference::forefootAdvance): the clip's stance foot rolls and slides forward over its ball in late stance
    /// (2-25 mm by the swing foot's contact on the shared clips), the walk's stance foot pivots about its planted
    /// ball, and with the key-frame posture the swing heel lands that far short of the clip's step. Off by default,
    /// in validate too (ValidateConfig::forefootAdvance: the posture stretched onto the further footprint moves the
    /// knee off the clip's; measurements.md, "The stride's shortfall: the step headings' zigzag and the clip's
    /// forefoot"). exactStride replaces the natural landing either way.
    bool forefootAdvance = false;
    /// Where the walk's speed (stride × cadence) differs from its clip's, the clip's knee angles in the loading
    /// response (the leg's first 20 % of the cycle, ramped out by 25 %) change the way children's change across the
    /// speed groups of Schwartz et al. (2008) (gait/speed_norms.h): by the norms' slope per unit of dimensionless speed
    /// at each leg's cycle phase, times the change of dimensionless speed (each by its own body's leg length), with the
    /// key-frame ankle positions moved as the knee moves them; the swing knee gains above then stay unused. Later in
    /// the cycle the Bandai trial pairs' knee changes against the norms' sign (measurements.md, "Speed adaptation by
    /// phase"). The hip flexion follows the stride through the footprints and the ankle path.
    /// false keeps the clip's angles and scales the swing knee by the gains.
    bool speedAdaptation = true;
};

/// One footprint: where a heel touched down.
struct Footprint {
    Side side = Side::Left;
    int step = -1;            ///< the step this contact starts (-1: the initial stance)
    size_t frame = 0;         ///< frame of the initial contact
    glm::dvec3 heel{0.0};     ///< heel sole point at contact (local metres)
    double yaw = 0;           ///< foot direction, radians about +Z
    glm::dvec3 searched{0.0}; ///< x_f as the footprint search returned it
};

struct WalkStep {
    int index = 0;
    Side leading = Side::Left; ///< stance foot during the step
    size_t startFrame = 0, endFrame = 0;
    glm::dvec3 locomotion{1, 0, 0}; ///< v (unit, horizontal)
    glm::dvec3 subGoal{0.0};        ///< x_t
    double turn = 0;                ///< radians between this v and the previous one (+ left)
    double length = 0;              ///< metres, stance heel to the new heel along v
    uint32_t pointsInCylinder = 0, pointsInSubset = 0;
    int subsets = 0;
    double searchShift = 0; ///< metres the search centre moved so that the sole rests flat
    double ikResidual = 0;  ///< metres between the swing heel and x_f after CCD
    int ccdSweeps = 0;
    double clearanceLift = 0;  ///< metres the swing sole was lifted (at most) for clearance
    double toeOffPhase = 0;    ///< φ at which the trailing foot leaves the ground (the clip's)
    double minClearance = 0;   ///< metres, lowest swing sole point above the walk points in mid-swing
    double computeSeconds = 0; ///< CPU seconds of the synthesising thread for this step
    std::string fallback;      ///< empty, or what was done instead (shorter step, flat
                               ///< ground assumed, ...)
    bool last = false;         ///< the walk's final step, to the goal: as long as what remained of the path
    StepMode mode = StepMode::Level;
    double riser = 0;    ///< metres (+ up) of the stair riser the step crosses; 0 off stairs
    double slopeDeg = 0; ///< degrees (+ up) of the ground along the step; 0 on stairs
    // The walk metrics over this step's frames (computeWalkMetrics): slip at the loaded contact point (as
    // WalkMetrics::footSlipMm), penetration and stance float, mm.
    double slipMm = 0, penetrationMm = 0, floatMm = 0;
    /// The stance foot stood on no walk point through the step (WalkMetrics::unsupportedSteps), and how high its
    /// lowest sole point stood at best over the highest walk point below it within SUPPORT_SEARCH_RADIUS, mm (NaN
    /// where none lies there, as over a gap the walk assumed the floor to go on across; 0 for a supported step).
    bool unsupported = false;
    double unsupportedFloatMm = 0;
    /// For an unsupported step: the fallback that the placement of its stance footprint reported (the step that
    /// placed it, or WalkResult::startFallback for the start's feet), which says why the foot stands where the scan
    /// has no walk points: a gap the floor was assumed to go on across. Empty where that placement reported none (the
    /// walker took the place for supported: WalkMetrics::unreportedUnsupportedSteps).
    std::string unsupportedReason;
};

struct JointDifference {
    std::string dof; ///< DOF name
    double maxDeg = 0;
    double rmsDeg = 0;
};

struct WalkMetrics {
    int steps = 0;
    size_t frames = 0;
    double pathLength = 0;                         ///< metres, horizontal pelvis travel
    double duration = 0;                           ///< seconds
    std::vector<double> stepLengths;               ///< metres
    double cadence = 0;                            ///< steps per minute
    double speed = 0;                              ///< m/s, path length / duration
    std::vector<JointDifference> jointDifferences; ///< to the reference clip at the same phase, angle DOF
    /// Slip at the loaded contact point, mm: the rearmost sole point within 1 mm of the walk points while the foot
    /// is in contact (the heel while it touches, then the ball, then the toe tip); its horizontal drift from where it
    /// became the loaded point, added up over the points that carry in turn within one contact, the max over the
    /// walk. 0 for a foot that stands or twists about the point that carries it, its slide for one that slides.
    double footSlipMm = 0;
    /// Max horizontal drift of any sole point from where it touched down while it touches, mm: a twist of the flat
    /// foot about its loaded point counts here too (footSlipMm does not count it).
    double solePointSlipMm = 0;
    double penetrationMm = 0;                       ///< max depth of a sole point below the walk points
    double floatMm = 0;                             ///< max height of the stance foot's lowest sole point
                                                    ///< above the walk points (frames with walk points under
                                                    ///< all its sole points)
    double minSwingClearanceMm = 0;                 ///< lowest swing sole point above the walk
                                                    ///< points in mid-swing, over all steps
    double minFootSeparation = 0;                   ///< metres, min lateral distance left ankle −
                                                    ///< right ankle in the heading frame
    double maxYawRateDegPerFrame = 0;               ///< pelvis heading change between frames
    double meanStepSeconds = 0, maxStepSeconds = 0; ///< compute time per step (thread CPU seconds) (thread CPU seconds)
    int fallbacks = 0;
    /// Steps whose stance foot stood on no walk point: in none of the step's frames did a sole point come within
    /// SUPPORT_BAND of the highest walk point within 3 cm of it in plan (the disc the contacts and the float use), or
    /// of any walk point within 11 cm of it (metrics.cpp, SUPPORT_RADIUS: walk points one per coarse voxel). Over a
    /// gap in the walk points the 3 cm disc is empty, so such a foot passes penetration and float alike however high
    /// it stands; its height is measured instead over the highest walk point below its sole within
    /// SUPPORT_SEARCH_RADIUS (WalkStep::unsupportedFloatMm; floatMm keeps its own rule).
    int unsupportedSteps = 0;
    /// Max over the unsupported steps with a walk point below; 0 without unsupported steps, NaN (JSON null, "not
    /// measured") where there are some but none has a walk point below (unmeasuredUnsupportedSteps).
    double unsupportedFloatMm = 0;
    /// Unsupported steps whose height could not be measured: no walk point below their sole within
    /// SUPPORT_SEARCH_RADIUS (WalkStep::unsupportedFloatMm NaN); unsupportedFloatMm leaves them out.
    int unmeasuredUnsupportedSteps = 0;
    /// Unsupported steps whose stance footprint was placed without a reported fallback (WalkStep::unsupportedReason
    /// empty): a place the walker took for supported that its stance did not find so. 0 where every unsupported
    /// step stands over a gap the walk reported.
    int unreportedUnsupportedSteps = 0;
};

struct WalkResult {
    DhmMotion motion;
    std::vector<Footprint> footprints;
    std::vector<WalkStep> steps;
    /// Per frame: step index and phase φ.
    std::vector<int> stepOfFrame;
    std::vector<double> phaseOfFrame;
    std::vector<double> headingOfFrame; ///< radians
    WalkMetrics metrics;
    bool reachedGoal = false;
    std::string stopReason; ///< empty when the goal was reached; else why the walk stopped before it
    /// Empty, or how the start's feet were placed otherwise (no walk point under the first heel: a gap in the scan,
    /// such as the blind disc under a scanner station; the floor assumed at the nearest walk points' height). Counted
    /// in WalkMetrics::fallbacks.
    std::string startFallback;
};

/// Walks the subject along the trajectory. `walkPoints` needs points and walk
/// flags (normals unused); `reference` supplies the phase curves, key-frames,
/// stride, cadence and step width; `subject` the body. Errors (BadInput):
/// stride ≤ 0 or > 2 m, cadence out of range, a reference with no steps of
/// either foot, a trajectory of fewer than two points or shorter than one step,
/// no walk points under the start, a footprint search that finds no walk points
/// and no fallback. Runtime: cancelled. Unreachable target postures fall back
/// to shorter steps (reported per step).
Result<WalkResult> synthesiseWalk(Context& ctx, const WalkConfig& cfg, const EnvironmentModel& walkPoints,
                                  const Trajectory& trajectory, const GaitReference& reference, const DhmBody& subject);
/// The same on the model's walk-point grid, built once (WalkPointGrid::build) and shared by every walk on one model.
Result<WalkResult> synthesiseWalk(Context& ctx, const WalkConfig& cfg, const WalkPointGrid& walkPoints,
                                  const Trajectory& trajectory, const GaitReference& reference, const DhmBody& subject);

/// Per-DOF difference of a walk to phase curves (angle DOF; pelvis rotation
/// relative to the heading): each frame against curves[leading][dof] at its
/// phase. Max and RMS in degrees.
std::vector<JointDifference> walkJointDifferences(const WalkResult& walk,
                                                  const std::array<std::array<PhaseCurve, DHM_DOFS>, 2>& curves);

/// The walk's own phase-normalised step curves (mean over its steps per leading
/// side, `samples` values over [0, 1]), in the GaitReference's conventions, for
/// comparison with a clip's stepCurves. With `mode`, only the steps of that mode (a side with none keeps zeros).
std::array<std::array<PhaseCurve, DHM_DOFS>, 2> walkStepCurves(const WalkResult& walk, int samples = 101,
                                                               std::optional<StepMode> mode = std::nullopt);

} // namespace host
