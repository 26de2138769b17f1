#pragma once
// The digital human model (DHM): a 41-degree-of-freedom skeleton with the subject's segment lengths, forward
// kinematics, per-joint range of motion, and small analytic IK helpers.
//
// Frames: every segment frame is x forward, y to the subject's left, z up when the DHM stands in its neutral posture
// (all angles 0: upright, arms hanging, feet flat and parallel). Positions are metres, angles radians, +Z up.
//
// Degrees of freedom (41): pelvis 6 (position, then rotation z·y·x), lumbar 3, thorax 3, neck 3 (flexion, lateral
// bending, axial rotation), shoulders 2×3 (flexion, abduction, internal rotation), elbows 2×1, wrists 2×2 (flexion,
// radial deviation), hips 2×3 (flexion, abduction, internal rotation), knees 2×1 (flexion), ankles 2×2 (dorsiflexion
// about the talocrural axis, inversion about an oblique subtalar axis), toes 2×1 (extension). The legs hold 14 DOF.
// Signs are anatomical: flexion, abduction, internal rotation, dorsiflexion, inversion and toe extension positive on
// both sides. The rotations of one joint apply in the order listed (a Cardan sequence, as in Grood & Suntay 1983).

#include "core/result.h"

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include <array>
#include <string>
#include <vector>

namespace host {

/// Points of the DHM: joint centres (which carry DOF) and end points (head top, hands, toe tips, heels).
enum class DhmPoint : int {
    Pelvis,
    Lumbar,
    Thorax,
    Neck,
    Head,
    ShoulderL,
    ElbowL,
    WristL,
    HandL,
    ShoulderR,
    ElbowR,
    WristR,
    HandR,
    HipL,
    KneeL,
    AnkleL,
    ToeL,
    ToeTipL,
    HeelL,
    HipR,
    KneeR,
    AnkleR,
    ToeR,
    ToeTipR,
    HeelR,
    Count
};
constexpr int DHM_POINTS = int(DhmPoint::Count);

enum class DhmDof : int {
    PelvisX,
    PelvisY,
    PelvisZ,
    PelvisRotation,
    PelvisTilt,
    PelvisObliquity,
    LumbarFlexion,
    LumbarLateral,
    LumbarRotation,
    ThoraxFlexion,
    ThoraxLateral,
    ThoraxRotation,
    NeckFlexion,
    NeckLateral,
    NeckRotation,
    ShoulderLFlexion,
    ShoulderLAbduction,
    ShoulderLRotation,
    ElbowLFlexion,
    WristLFlexion,
    WristLDeviation,
    ShoulderRFlexion,
    ShoulderRAbduction,
    ShoulderRRotation,
    ElbowRFlexion,
    WristRFlexion,
    WristRDeviation,
    HipLFlexion,
    HipLAbduction,
    HipLRotation,
    KneeLFlexion,
    AnkleLDorsiflexion,
    AnkleLInversion,
    ToeLExtension,
    HipRFlexion,
    HipRAbduction,
    HipRRotation,
    KneeRFlexion,
    AnkleRDorsiflexion,
    AnkleRInversion,
    ToeRExtension,
    Count
};
constexpr int DHM_DOFS = int(DhmDof::Count);
static_assert(DHM_DOFS == 41, "the DHM has 41 degrees of freedom");
constexpr int DHM_LEG_DOF_FIRST = int(DhmDof::HipLFlexion); ///< legs: 14 DOF from here to the end
constexpr int DHM_LEG_DOFS = 14;

/// A posture: one value per DOF (metres for the three pelvis positions, radians for the rest).
using DhmPosture = std::array<double, DHM_DOFS>;

enum class Side { Left, Right };

struct DhmPointInfo {
    const char* name; ///< snake_case, e.g. "knee_l"
    DhmPoint parent;  ///< the point whose segment carries this one (Pelvis for the root itself)
    int firstDof;     ///< first DOF of the joint at this point, -1 for end points
    int dofCount;     ///< 0 for end points
};

struct DhmDofInfo {
    const char* name;   ///< snake_case, e.g. "hip_l_flexion"
    DhmPoint joint;     ///< the joint it moves
    bool isTranslation; ///< the three pelvis positions
    glm::dvec3 axis;    ///< rotation axis (or translation direction) in the frame reached by the previous DOF
    double minValue;    ///< range of motion, radians (metres for translations)
    double maxValue;
    const char* romSource; ///< where the range comes from
};

const DhmPointInfo& dhmPointInfo(DhmPoint p);
const DhmDofInfo& dhmDofInfo(int dof);
inline const DhmDofInfo& dhmDofInfo(DhmDof d) {
    return dhmDofInfo(int(d));
}
/// DOF index by name ("knee_l_flexion"), -1 when unknown.
int dhmDofByName(const std::string& name);
/// The DOF of the other side (left ↔ right), the same DOF for pelvis, spine and neck.
int dhmMirrorDof(int dof);
DhmPoint dhmMirrorPoint(DhmPoint p);

/// The subject's body: where each point sits in its parent segment's frame in the neutral posture.
struct DhmBody {
    std::array<glm::dvec3, DHM_POINTS> offset{}; ///< metres, parent segment frame; Pelvis: unused (0)
    double height = 0;                           ///< standing height, metres
    double soleHeight = 0; ///< height of the ankle joint centre above the sole in the neutral posture, metres
    std::string source;    ///< "clip skeleton 07_01", "height 1.75 m (Winter 2009 ratios)", ...

    double segmentLength(DhmPoint p) const; ///< |offset[p]|
    double legLength(Side s) const;         ///< hip to ankle, straight leg, metres
};

/// A body scaled from standing height with the segment-length ratios of Winter (2009), Biomechanics and Motor
/// Control of Human Movement, 4th ed., Fig. 4.1 (after Drillis & Contini 1966): thigh 0.245 H, shank 0.246 H, ankle
/// height 0.039 H, foot length 0.152 H, upper arm 0.186 H, forearm 0.146 H, hand 0.108 H, shoulder height 0.818 H,
/// shoulder width 0.259 H, hip (trochanter) height 0.530 H. Other proportions are model choices stated in
/// anthropometry.cpp. Limits: height in [0.5, 2.5] m.
Result<DhmBody> dhmBodyFromHeight(double height);
/// The same, with the leg length (hip to ankle, metres) taken as given and the rest scaled from height; used for C3D
/// subject parameters (LLegLength).
Result<DhmBody> dhmBodyFromHeightAndLeg(double height, double legLength);

/// The result of forward kinematics: every point's position and every segment's orientation.
struct DhmPose {
    std::array<glm::dvec3, DHM_POINTS> position{}; ///< metres, world frame
    std::array<glm::dquat, DHM_POINTS> rotation{}; ///< segment frame of each point (end points: their parent's)
};

/// Forward kinematics. Cheap (no allocation): about 25 quaternion products.
DhmPose dhmForwardKinematics(const DhmBody& body, const DhmPosture& posture);
/// The local rotation of one joint for the given posture (product of its DOF rotations).
glm::dquat dhmJointRotation(const DhmPosture& posture, DhmPoint joint);

/// The DOF values of one joint whose local rotation is `local` (inverse of dhmJointRotation): Cardan angles for
/// three-DOF joints, exact for rotations the joint's DOF can make. Writes dofCount values from the joint's first DOF.
void dhmJointAngles(const glm::dquat& local, DhmPoint joint, DhmPosture& posture);

/// How far a posture lies outside the range of motion: per DOF, the excess in radians (0 inside).
std::array<double, DHM_DOFS> dhmRangeExcess(const DhmPosture& posture);
/// The posture with every DOF clamped into its range of motion.
DhmPosture dhmClampToRange(const DhmPosture& posture);

/// A posture sequence on one body: the DHM's motion.
struct DhmMotion {
    DhmBody body;
    double frameTime = 0; ///< seconds per frame
    std::vector<DhmPosture> frames;
    std::string name;
    std::string source;
    double duration() const { return frames.size() > 1 ? double(frames.size() - 1) * frameTime : 0.0; }
};

// ---- analytic IK helpers (also used by the retargeting) ----

/// Angles (θ1, θ2) so that R(a1, θ1)·R(a2, θ2)·f points along d (a2 is expressed in the frame after the first
/// rotation; f, d unit vectors). When d is out of reach the closest reachable direction is taken and `exact` is false.
/// Of the two solutions the one with θ2 nearer `hint2` is returned.
struct TwoAxisSolution {
    double theta1 = 0, theta2 = 0;
    bool exact = true;
};
TwoAxisSolution solveTwoAxis(const glm::dvec3& a1, const glm::dvec3& a2, const glm::dvec3& f, const glm::dvec3& d,
                             double hint2 = 0);

/// Analytic leg IK (the one leg IK of the project; the micro level's swing and trailing legs use it): hip flexion,
/// hip abduction and knee flexion of one leg so that its ankle reaches `ankleTarget` (world, metres) with the pelvis
/// as in `posture`; the hip's internal rotation is kept. The knee's flexion follows from the hip–ankle distance: of
/// the two solutions the one in its range, bending forwards, nearer the current flexion. keepKnee: the knee keeps
/// its flexion and the hip only aims the leg at the target (well conditioned near full extension, where the distance
/// tells the knee poorly); `reached` then says whether the ankle got there. Hip flexion and abduction are clamped to
/// their ranges. With `toeTarget` the ankle (2 DOF) also turns the toe joint towards it. Out-of-reach targets give
/// the nearest reachable posture with `reached` false. No allocation; forward kinematics only for `toeTarget`.
struct LegIkResult {
    DhmPosture posture{};
    bool reached = true;
    double ankleError = 0; ///< metres, |FK ankle − target|
};
LegIkResult dhmLegIk(const DhmBody& body, const DhmPosture& posture, Side side, const glm::dvec3& ankleTarget,
                     const glm::dvec3* toeTarget = nullptr, bool keepKnee = false);

/// Decomposes a rotation into R(a1, θ1)·R(a2, θ2)·R(a3, θ3) for three signed coordinate axes (±x, ±y, ±z, all
/// different). Exact away from gimbal lock (|θ2| → 90°).
glm::dvec3 decomposeCardan(const glm::dquat& r, const glm::dvec3& a1, const glm::dvec3& a2, const glm::dvec3& a3);

} // namespace host
