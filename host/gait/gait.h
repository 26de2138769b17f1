#pragma once
// Gait analysis of a DHM motion: initial contacts and toe-offs, steps and gait cycles, the phase φ ∈ [0, 1] of every
// frame within its step, stride, cadence and speed, key-frame postures and phase-normalised joint-angle curves θ(φ).
// The result (a GaitReference) is immutable once built and can be shared by many walking DHMs.
//
// Events follow Zeni et al. (2008, Gait & Posture 27:710–714): initial contact where the heel is farthest ahead of the
// pelvis along the walking direction, toe-off where the toe is farthest behind it. The walking direction is the
// pelvis's smoothed horizontal velocity, so curved walks work too.

#include "core/context.h"
#include "core/result.h"
#include "dhm/dhm.h"

#include <array>
#include <limits>
#include <string>
#include <vector>

namespace host {

struct GaitConfig {
    /// Frames where the pelvis moves slower than this (m/s) carry no events (standing at the start and the end).
    double minSpeed = 0.25;
    /// Shortest and longest accepted step, seconds; events closer than half the shortest are merged.
    double minStepTime = 0.25;
    double maxStepTime = 1.6;
    /// Samples of each phase curve over [0, 1] (≥ 2).
    int curveSamples = 101;
    /// Smoothing window of the pelvis velocity that gives the walking direction, seconds: the direction the events
    /// are found along, and without strideHeading each step's heading (that window's direction at mid-step).
    double headingWindow = 0.5;
    /// Each step's heading (GaitStep::heading) from the pelvis's horizontal displacement over one stride (two step
    /// times) centred on the step's middle, where the pelvis's side-to-side sway (one period a stride) cancels. The
    /// headingWindow direction at mid-step covers about one step, over which the pelvis moves towards the stance
    /// foot: the steps' headings alternate from foot to foot on a straight walk (±6.2° on the built-in gait, 2-5°
    /// apart on the Bandai clips), and the curves relative to them (the pelvis's rotation, the ankles' paths) carry
    /// that zigzag into every walk driven by them; on the Bandai trial pairs the DHM's stance hip rotation then
    /// differed from replaying the reference by up to 3°. Validate turns it on (ValidateConfig::gait: the zigzag also
    /// left the DHM's strides short, up to 3 % on dataset-1 childish_001). Off by default for now in the walk (`walk`
    /// takes --stride-heading): the stair and ramp steps were tuned on the built-in gait's zigzag curves, and with it
    /// on a 1:6 ramp floats 5.7 mm (the stance foot on its toe tip's plant, the highest point within 3 cm), the stair
    /// descent's swing knee folds to 101.35° (Camargo 2021's 87.0 ± 5.7°: 2.5 SD is 101.25°) and one clip's held
    /// stance foot turns the hip 2.06° RMS off the clip's (measurements.md "Step headings over the stride"). The
    /// office pairs are within bounds with it on.
    bool strideHeading = false;
    /// Refine each Zeni event with the foot-velocity method (O'Connor et al. 2007), searched within refineWindow
    /// seconds after a contact estimate and around a toe-off estimate.
    bool refineEvents = true;
    double refineWindow = 0.1;
};

enum class GaitEventKind { InitialContact, ToeOff };

struct GaitEvent {
    Side foot = Side::Left;
    GaitEventKind kind = GaitEventKind::InitialContact;
    double time = 0;  ///< seconds from the first frame, sub-frame precise
    size_t frame = 0; ///< nearest frame
};

/// A step: from one foot's initial contact (the leading foot, which then stands) to the other foot's.
struct GaitStep {
    Side leading = Side::Left;
    double startTime = 0, endTime = 0; ///< seconds
    size_t startFrame = 0, endFrame = 0;
    double length = 0;      ///< metres, heel to heel along the walking direction
    double toeOffPhase = 0; ///< φ at which the other (swing) foot leaves the ground, NaN when not detected
    glm::dvec3 origin{0};   ///< the leading heel at contact (world, metres): origin of the step frame
    /// Walking direction (radians about +Z from +X) during the step (GaitConfig::strideHeading).
    double heading = 0;
};

/// A gait cycle (stride): from one foot's initial contact to its next.
struct GaitCycle {
    Side foot = Side::Left;
    double startTime = 0, endTime = 0;
    double length = 0;         ///< stride length, metres
    double stanceFraction = 0; ///< toe-off time in the cycle / cycle duration, NaN when not detected
};

/// Mean and standard deviation of a quantity over normalised phase, `samples` values over [0, 1].
struct PhaseCurve {
    std::vector<double> mean, sd;
    double at(double phi) const; ///< linear interpolation, φ clamped to [0, 1]
};

struct GaitReference {
    DhmMotion motion;
    std::vector<GaitEvent> events; ///< in time order
    std::vector<GaitStep> steps;   ///< consecutive steps alternate feet and share their ends
    std::vector<GaitCycle> cycles;
    /// Per frame: the step it belongs to (−1 outside every step) and its phase φ in that step (NaN outside).
    std::vector<int> stepOfFrame;
    std::vector<double> phaseOfFrame;
    /// Per frame: heel and toe (toe tip, else toe joint) positions, world metres: [heelL, toeL, heelR, toeR].
    std::vector<std::array<glm::dvec3, 4>> footPoints;

    double stepLength = 0;   ///< m, mean
    double strideLength = 0; ///< m, mean
    double cadence = 0;      ///< steps per minute
    double speed = 0;        ///< m/s, stride length / stride time
    double pelvisSpeed = 0;  ///< m/s, pelvis travel over the analysed steps / their duration
    double stanceFraction = 0;

    /// Joint angles over the gait cycle (φ = 0 at the own foot's contact): left-side and trunk DOF from left cycles,
    /// right-side DOF from right cycles. Pelvis positions are in the step frame (x along the walking direction from
    /// the contact heel, y left, z above the floor); pelvis rotation is relative to the walking direction.
    std::array<PhaseCurve, DHM_DOFS> cycleCurves;
    /// Every DOF over the step phase, for steps led by the left [0] and the right [1] foot (same frame conventions).
    std::array<std::array<PhaseCurve, DHM_DOFS>, 2> stepCurves;
    /// Ankle positions over the step phase in the step frame: [leading side][ankle: 0 left, 1 right] → x, y, z curves.
    std::array<std::array<std::array<PhaseCurve, 3>, 2>, 2> stepAnkles;
    double floorHeight = 0; ///< z of the ground the clip walks on

    /// The mean posture at a step phase (φ = 0: the leading foot's initial contact), in the step frame.
    DhmPosture postureAtPhase(Side leading, double phi) const;
    /// The key-frame posture at initial contact of the leading foot.
    DhmPosture keyFrameAtContact(Side leading) const { return postureAtPhase(leading, 0.0); }
};

/// Analyses a motion. `floorHeight`: z of the ground (NaN: the lowest heel/toe positions).
/// Errors (BadInput): too few frames, no walking (the pelvis never moves faster than cfg.minSpeed), fewer than two
/// alternating initial contacts.
Result<GaitReference> analyseGait(Context& ctx, const GaitConfig& cfg, const DhmMotion& motion,
                                  double floorHeight = std::numeric_limits<double>::quiet_NaN());

/// The gait events of a motion, in time order: initial contacts and toe-offs of both feet (Zeni et al. 2008, each
/// refined by the foot velocity, cfg.refineEvents). analyseGait takes its events from this same method, so a clip
/// and a DHM's walk analysed alike have their events found alike (validate compares them). Errors (BadInput): a
/// frame time that is not positive, fewer than 8 frames.
Result<std::vector<GaitEvent>> detectGaitEvents(const GaitConfig& cfg, const DhmMotion& motion);

/// Why a reference cannot drive a walk, or empty when it can: the walk takes each foot's step curves from the steps
/// that foot leads, so it needs at least MIN_STEPS_PER_FOOT of each (a 1-second clip has one or two steps in all,
/// and its speed and stride come from a single step).
inline constexpr size_t MIN_STEPS_PER_FOOT = 2;
std::string gaitUnusableReason(const GaitReference& gait);

} // namespace host
