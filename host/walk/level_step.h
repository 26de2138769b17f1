// The level step's internals shared by its parts (level_step.cpp, level_footprint.cpp, level_stance.cpp,
// level_swing.cpp): the step's splines and knots, the ramp shift and the state one step carries from stage to stage.
#pragma once

#include "walk/legs.h"
#include "walk/reference.h"
#include "walk/spline.h"
#include "walk/walker.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

namespace host::walkdetail {

constexpr double PI = 3.14159265358979323846;
const double STANCE_KNOTS[] = {0, 0.4, 0.5, 0.6, 1};
const double SWING_KNOTS[] = {0, 0.2, 0.4, 0.6, 0.8, 0.9, 1};
constexpr int N_STANCE = 5, N_SWING = 7;
// The trailing foot's pin corrections fade out over this much phase after toe-off.
constexpr double TOE_OFF_FADE = 0.12;

inline glm::dvec3 rotZ(const glm::dvec3& v, double a) {
    const double c = std::cos(a), s = std::sin(a);
    return {c * v.x - s * v.y, s * v.x + c * v.y, v.z};
}

// A spline over one step, of a value or of its difference to the clip
// (WalkInterpolation).
struct StepSpline {
    ClampedSpline s;
    bool displacement = true;
};

// One DOF's spline: meets v0 (slope s0) at 0 and v1 (slope s1) at 1, the clip's
// values at the inner knots.
template <class ClipFn>
StepSpline makeSpline(const double* knots, int n, double v0, double s0, double v1, double s1, ClipFn clip,
                      double clipS0, double clipS1, bool displacement) {
    double y[ClampedSpline::MAX_KNOTS];
    StepSpline out;
    out.displacement = displacement;
    for (int i = 0; i < n; ++i) y[i] = displacement ? 0.0 : clip(knots[i]);
    if (displacement) {
        y[0] = v0 - clip(0.0), y[n - 1] = v1 - clip(1.0);
        out.s = ClampedSpline(knots, y, n, s0 - clipS0, s1 - clipS1);
    } else {
        y[0] = v0, y[n - 1] = v1;
        out.s = ClampedSpline(knots, y, n, s0, s1);
    }
    return out;
}

inline double evalSpline(const StepSpline& sp, double phi, double clipValue) {
    return sp.displacement ? clipValue + sp.s.value(phi) : sp.s.value(phi);
}

inline bool isSwingIkDof(int d, Side swing) {
    return d == dof(DhmDof::HipLFlexion, swing) || d == dof(DhmDof::HipLAbduction, swing);
}

// Incline and decline walking: the clip's sagittal angles shift with the ground's slope along the step (θ, + up).
// McIntosh et al. (2006), J Biomech 39:2491 (inclines to 10°), and Lay et al. (2006), J Biomech 39:1621 (±8.5°),
// against level walking: going up, the hip's flexion at heel strike rises by about the slope, the knee's flexion at
// contact rises and the ankle dorsiflexes in stance by about the slope; going down, the knee flexes further in stance.
// This model's scaling of those trends (degrees per degree of slope): the hip and the knee +1 near heel strike (±25 %
// of the cycle about it, a cos² window); the ankle +0.5 over the flat foot's stance (easing in by 12 % of the cycle,
// out from 45 % to 60 %), half the slope because the whole slope rolled the stance foot onto its toe tip from
// mid-stance on a 1:6 ramp, 5 mm off the walk points; the descending knee +0.5 over loading and mid-stance (centred at
// 20 % of the cycle, ±25 %), as the full slope left the stance foot of every other step 80 mm above a 1:6 ramp (the
// swing leg, shorter by the flexion, could not reach its footprint). Going down the ankle keeps the clip's angles:
// pitched down the slope in stance it left the stance foot of every other step 16 mm above a 1:12 ramp. Slopes under
// 1° (a floor's unevenness) shift nothing, and the shift fades in from 1° to 2°, so that a level floor walks as before;
// a step across a riser (a stair step's business) takes none, and a slope counts at most 15°.
constexpr double RAMP_GAIN_HIP = 1.0, RAMP_GAIN_KNEE = 1.0, RAMP_GAIN_ANKLE = 0.5, RAMP_GAIN_KNEE_DOWN = 0.5;
inline double cycleWindow(double c, double centre, double half) {
    double d = std::abs(c - centre);
    d = std::min(d, 1.0 - d); // the cycle wraps
    if (d >= half) return 0.0;
    const double w = std::cos(0.5 * PI * d / half);
    return w * w;
}
// The shift (radians) of DOF d of a leg at gait-cycle phase c (0 at its heel strike, stance to about 0.6) on a slope.
inline double rampShift(int d, Side leg, double c, double slopeRad) {
    const double deg = std::abs(slopeRad) * 180.0 / PI;
    const double fade = smoothstep(deg - 1.0);
    if (fade == 0.0) return 0.0;
    const double th = slopeRad * fade;
    c -= std::floor(c);
    // The ankle over the flat foot's stance: easing in over loading (to 12 % of the cycle), full to 45 %, easing out
    // by 60 %; none at contact, where the swing foot reaches its footprint heel first as on level ground.
    const double flatFoot = c < 0.6 ? smoothstep(c / 0.12) * smoothstep((0.6 - c) / 0.15) : 0.0;
    if (d == dof(DhmDof::AnkleLDorsiflexion, leg) && th > 0) return RAMP_GAIN_ANKLE * th * flatFoot;
    if (th > 0) {
        if (d == dof(DhmDof::HipLFlexion, leg)) return RAMP_GAIN_HIP * th * cycleWindow(c, 0.0, 0.25);
        if (d == dof(DhmDof::KneeLFlexion, leg)) return RAMP_GAIN_KNEE * th * cycleWindow(c, 0.0, 0.25);
    } else if (d == dof(DhmDof::KneeLFlexion, leg)) {
        return RAMP_GAIN_KNEE_DOWN * -th * cycleWindow(c, 0.2, 0.25);
    }
    return 0.0;
}

struct FrameWork {
    DhmPosture q;
    DhmPose pose;                         // after the stance placement (swing leg not yet solved)
    glm::dvec3 path;                      // swing ankle on its spline (world)
    glm::dvec3 pin{0};                    // correction that keeps the trailing foot where it stands
    std::array<double, PIN_DOFS> delta{}; // the pin's joint corrections (hip flexion,
                                          // abduction, knee, ankle, toe, hip rotation)
    bool pinned = false;
    double heading = 0;
    double vault = 0;        // radians of stance-ankle plantarflexion added for clearance
    PlantedFoot stanceFoot;  // the stance foot as this frame stood on it
    bool stanceFlat = false; // ... and whether it had come down flat (its yaw held)
    double footTurn = 0;     // radians: how far the first placement turned the stance foot in this frame
    bool pivoted = false;    // ... and whether that was a pivot over the forefoot (standFlat)
};

// The state one level step carries from stage to stage (A6 → A7 → footprint → A9 → frames → clearance → commit).
struct LevelStep {
    Side stance = Side::Left, sw = Side::Right;
    int li = 0; // the stance side's index in m_feet
    DhmPosture qCur{};
    DhmPose poseCur;
    glm::dvec3 xc{0.0}; // the pelvis at the step's start
    WalkStep st;
    // A6: the locomotion vector v (the new heading h1), its normal and the footprint's nominal offsets.
    double arc = 0, h0 = 0, h1 = 0, turn = 0;
    glm::dvec3 v{0.0}, nrm{0.0};
    double lateral = 0, stepLen = 0;
    double cornerLen = std::numeric_limits<double>::infinity(); // metres: the most a turning step goes on along v
    bool last = false;
    double slope = 0; // radians (+ up) of the ground from the stance heel to the next footprint's toe
    // The ramp shift of DOF d at step phase φ (rampShift for the leg d belongs to: the stance leg's cycle is φ/2, the
    // swing leg's 0.5 + φ/2).
    double shift(int d, double phi) const {
        if (slope == 0.0 || d < DHM_LEG_DOF_FIRST) return 0.0;
        const Side leg = d < DHM_LEG_DOF_FIRST + 7 ? Side::Left : Side::Right;
        return rampShift(d, leg, leg == stance ? 0.5 * phi : 0.5 + 0.5 * phi, slope);
    }
    // A8: splines per DOF towards the target posture.
    bool disp = true;
    std::array<StepSpline, DHM_DOFS> spl;
    std::array<bool, DHM_DOFS> splined{};
    // A7: the target posture, the unsolved key-frame and the stance foot as it will stand at φ = 1.
    DhmPosture target{}, keyTarget{};
    PlantedFoot footAtEnd;
    double minHeel = -std::numeric_limits<double>::infinity(); // the lowest the target's heel may land
    // The footprint found, the swing heel's target and the target posture's reach residual.
    std::optional<FootprintCandidate> found;
    glm::dvec3 xf{0.0};
    double residual = 1e9;
    DhmPose poseT;
    // A9: the swing ankle's spline relative to the pelvis, and the frames.
    std::array<StepSpline, 3> ankleSpl;
    double phiTo = 0;
    std::array<FrameWork, FRAMES_PER_STEP> fw;
    int pinDofs[PIN_DOFS] = {};
    // The swing's mid part, where the sole keeps minClearance.
    double wA = 0, wB = 0;
    // A riser lies near the swing foot where it leaves or lands: the clearance lift holds the ankle's place along the
    // heading (liftFrame).
    bool holdAnkle = false;

    // The lift profile's weight at φ: eases in after toe-off and out before contact.
    double bump(double phi) const {
        if (phi <= phiTo || phi >= 1.0) return 0.0;
        return smoothstep((phi - phiTo) / std::max(1e-3, wA - phiTo)) *
               smoothstep((1.0 - phi) / std::max(1e-3, 1.0 - wB));
    }
};

} // namespace host::walkdetail
