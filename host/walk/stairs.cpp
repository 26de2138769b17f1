// The stair gait mode of the micro level: one step from one tread to the next (see walk.h, "Stairs").
#include "walk/terrain.h"
#include "walk/walker.h"

#include <algorithm>
#include <cmath>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>
#include <optional>
#include <utility>

namespace host::walkdetail {

namespace {

constexpr double PI = 3.14159265358979323846;

void translatePose(DhmPose& p, const glm::dvec3& d) {
    for (auto& x : p.position) x += d;
}

// The first step of a secant solve from x0: by a slope the last solve found where there is one (the tilt and roll of
// the next frame's foot change with their angle nearly as in the last), else a 0.05 rad probe.
double firstSecantStep(double x0, double f0, const double* slope) {
    return slope && std::abs(*slope) > 1e-9 ? x0 - f0 / *slope : x0 + 0.05;
}

// Keeps the slope of the last secant step, where it is one.
void keepSlope(double* slope, double x0, double f0, double x1, double f1) {
    if (slope && std::abs(x1 - x0) > 1e-12 && std::abs(f1 - f0) > 1e-12) *slope = (f1 - f0) / (x1 - x0);
}

// Whether a foot at `s` metres along the path stands on a landing between two flights: a level surface longer than
// the foot and 25 cm with a riser either side.
bool onMidFlightLanding(const Terrain& T, double s, double footLength) {
    const size_t i = size_t(T.segmentAt(s));
    return T.segments[i].length() >= footLength + 0.25 && i > 0 && T.riserAfter[i - 1] != 0.0 &&
           i + 1 < T.segments.size() && T.riserAfter[i] != 0.0;
}

// Whether a foot at `s` metres along the path stands on a level, longer than the foot and 25 cm, from which a flight
// goes down: a landing between two flights or the top floor, going down.
bool onLevelAboveFlight(const Terrain& T, double s, double footLength) {
    const size_t i = size_t(T.segmentAt(s));
    return T.segments[i].length() >= footLength + 0.25 && i + 1 < T.segments.size() && T.riserAfter[i] < 0.0;
}

// The built-in stair gait's peak ankle dorsiflexion over its cycle (radians): Camargo et al. (2021)'s mean peak,
// 13.9 degrees going up, 25.8 going down.
double stairPeakDorsiflexion(bool up) {
    static const std::array<double, 2> peak = [] {
        std::array<double, 2> p{-1e9, -1e9};
        for (int k = 0; k < 2; ++k)
            for (int i = 0; i <= 400; ++i)
                p[size_t(k)] =
                    std::max(p[size_t(k)], stairAngle(k == 1, StairJoint::AnkleDorsiflexion, i / 400.0, 0.0));
        return p;
    }();
    return peak[up ? 1 : 0];
}

} // namespace

// The stance ankle's dorsiflexion that lays the foot flat (the heel and the lower of the forefoot points that rest on
// the tread at one height; both forefoot points where neither rests), by secant steps on the leg's own kinematics; the
// pose is updated to it. `slope`, where given, starts the steps and receives their last slope.
void Walker::flattenFoot(DhmPosture& q, Side side, DhmPose& pose, const std::array<bool, 3>& rests,
                         double* slope) const {
    const int a = dof(DhmDof::AnkleLDorsiflexion, side);
    const bool any = rests[BALL] || rests[TIP];
    auto tilt = [&](double v) {
        q[size_t(a)] = v;
        updateLeg(m_body, q, side, pose);
        const auto s = solePoints(pose, side, m_geo);
        double fore = 1e300;
        for (int k : {BALL, TIP})
            if (rests[size_t(k)] || !any) fore = std::min(fore, s[size_t(k)].z);
        return fore - s[HEEL].z;
    };
    double x0 = q[size_t(a)], f0 = tilt(x0);
    if (std::abs(f0) <= 1e-6) return;
    double x1 = std::clamp(firstSecantStep(x0, f0, slope), -1.2, 1.2), f1 = tilt(x1);
    for (int it = 0; it < 6 && std::abs(f1) > 1e-6; ++it) {
        if (std::abs(f1 - f0) < 1e-12) break;
        const double x2 = std::clamp(x1 - f1 * (x1 - x0) / (f1 - f0), -1.2, 1.2);
        x0 = x1, f0 = f1, x1 = x2, f1 = tilt(x1);
    }
    keepSlope(slope, x0, f0, x1, f1);
}

// The stance ankle's inversion that levels the foot across (its frame's left axis horizontal), by secant steps; the
// pose is updated to it. `slope` as in flattenFoot.
void Walker::levelFootRoll(DhmPosture& q, Side side, DhmPose& pose, double* slope) const {
    const int a = dof(DhmDof::AnkleLInversion, side);
    auto roll = [&](double v) {
        q[size_t(a)] = v;
        updateLeg(m_body, q, side, pose);
        return (pose.rotation[size_t(pt(DhmPoint::AnkleL, side))] * glm::dvec3(0, 1, 0)).z;
    };
    double x0 = q[size_t(a)], f0 = roll(x0);
    if (std::abs(f0) <= 1e-6) return;
    double x1 = m_ref.clampToRange(a, firstSecantStep(x0, f0, slope)), f1 = roll(x1);
    for (int it = 0; it < 6 && std::abs(f1) > 1e-6; ++it) {
        if (std::abs(f1 - f0) < 1e-12) break;
        const double x2 = m_ref.clampToRange(a, x1 - f1 * (x1 - x0) / (f1 - f0));
        x0 = x1, f0 = f1, x1 = x2, f1 = roll(x1);
    }
    keepSlope(slope, x0, f0, x1, f1);
}

// The stance ankle's flat dorsiflexion, its inversion and the hip's rotation together, by Newton steps on the three
// conditions stairStance's rounds hold one at a time: the foot flat at the flat ankle (its tilt, metres), level across
// and at its yaw at the ankle blended by w (its left axis's rise and the yaw's error). The Jacobian comes from the
// frame before, updated by each step (Broyden), and is measured afresh (forward differences) where there is none or
// a step does not reduce the error. False, q and pose as they were solved, where the steps do not reach the
// tolerance (1e-6 rad, 0.15 µm of tilt) within 8 steps or leave an angle's range: the rounds then take over.
bool Walker::stanceNewton(DhmPosture& q, Side stance, const StairFoot& foot, double w, double phi, StanceWarm& warm,
                          DhmPose& pose) const {
    const int a = dof(DhmDof::AnkleLDorsiflexion, stance);
    const int inv = dof(DhmDof::AnkleLInversion, stance), rot = dof(DhmDof::HipLRotation, stance);
    const bool any = foot.rests[BALL] || foot.rests[TIP];
    auto tilt = [&]() {
        const auto s = solePoints(pose, stance, m_geo);
        double fore = 1e300;
        for (int k : {BALL, TIP})
            if (foot.rests[size_t(k)] || !any) fore = std::min(fore, s[size_t(k)].z);
        return fore - s[HEEL].z;
    };
    using V = std::array<double, 3>;
    auto eval = [&](const V& x, V& f) {
        q[size_t(a)] = x[0], q[size_t(inv)] = x[1], q[size_t(rot)] = x[2];
        updateLeg(m_body, q, stance, pose);
        f[0] = tilt();
        if (const double v = stanceAnkle(foot, w, phi, x[0]); v != x[0]) {
            q[size_t(a)] = v;
            updateLeg(m_body, q, stance, pose);
        }
        f[1] = (pose.rotation[size_t(pt(DhmPoint::AnkleL, stance))] * glm::dvec3(0, 1, 0)).z;
        f[2] = wrapPi(footYaw(pose, stance, m_geo) - foot.yaw);
    };
    // The error in radians: the tilt over the heel-to-ball length.
    const double len = std::max(0.05, glm::length(m_geo.offset[BALL]));
    auto norm = [&](const V& f) { return std::max({std::abs(f[0]) / len, std::abs(f[1]), std::abs(f[2])}); };
    auto& J = warm.J;
    V x{std::isnan(warm.flat) ? q[size_t(a)] : warm.flat, q[size_t(inv)], q[size_t(rot)]}, f{};
    eval(x, f);
    double e = norm(f);
    auto measure = [&]() {
        for (int c = 0; c < 3; ++c) {
            V y = x, g{};
            y[size_t(c)] += 1e-6;
            eval(y, g);
            for (int r = 0; r < 3; ++r) J[size_t(r)][size_t(c)] = (g[size_t(r)] - f[size_t(r)]) / 1e-6;
        }
        warm.haveJ = true;
    };
    if (!warm.haveJ) measure();
    bool fresh = false;
    for (int it = 0; it < 8 && e > 1e-6; ++it) {
        const glm::dmat3 M(J[0][0], J[1][0], J[2][0], J[0][1], J[1][1], J[2][1], J[0][2], J[1][2], J[2][2]);
        if (std::abs(glm::determinant(M)) < 1e-12) {
            if (fresh) break;
            measure(), fresh = true;
            continue;
        }
        const glm::dvec3 dx = -(glm::inverse(M) * glm::dvec3(f[0], f[1], f[2]));
        V y{x[0] + dx.x, x[1] + dx.y, x[2] + dx.z}, g{};
        if (std::abs(y[0]) > 1.2 || y[1] != m_ref.clampToRange(inv, y[1])) break;
        eval(y, g);
        const double eg = norm(g);
        if (eg >= e) {
            // Not a descent: measure the Jacobian here once, else give up.
            eval(x, f);
            if (fresh) break;
            measure(), fresh = true;
            continue;
        }
        // Broyden's update: J += (Δf − J dx) dxᵀ / |dx|².
        const double dd = glm::dot(dx, dx);
        if (dd > 0) {
            const double d[3] = {dx.x, dx.y, dx.z};
            for (int r = 0; r < 3; ++r) {
                double jd = 0;
                for (int c = 0; c < 3; ++c) jd += J[size_t(r)][size_t(c)] * d[c];
                const double u = (g[size_t(r)] - f[size_t(r)] - jd) / dd;
                for (int c = 0; c < 3; ++c) J[size_t(r)][size_t(c)] += u * d[c];
            }
        }
        x = y, f = g, e = eg, fresh = false;
    }
    if (e > 1e-6) {
        warm.haveJ = false;
        return false;
    }
    warm.flat = x[0];
    return true;
}

// The toe joint's extension that brings the toe tip to the ball's height, where the toes held as they are would tip
// below it (a heel risen about the ball); never less extended than they are. The pose is updated to it.
void Walker::flattenToes(DhmPosture& q, Side side, DhmPose& pose) const {
    const int toe = dof(DhmDof::ToeLExtension, side);
    auto err = [&](double v) {
        q[size_t(toe)] = v;
        updateLeg(m_body, q, side, pose);
        const auto s = solePoints(pose, side, m_geo);
        return s[TIP].z - s[BALL].z;
    };
    double x0 = q[size_t(toe)], f0 = err(x0);
    if (f0 >= 0) return;
    double x1 = m_ref.clampToRange(toe, x0 + 0.05), f1 = err(x1);
    for (int it = 0; it < 5 && std::abs(f1) > 1e-5 && std::abs(f1 - f0) > 1e-12; ++it) {
        const double x2 = m_ref.clampToRange(toe, x1 - f1 * (x1 - x0) / (f1 - f0));
        x0 = x1, f0 = f1, x1 = x2, f1 = err(x1);
    }
}

// The stance ankle's dorsiflexion at φ: from its angle at the step's start to the flat foot's `flat` by φ = 0.12 (w
// the blend), and, where the foot caps it, no further than the stair gait's curve at the stance leg's cycle (φ / 2),
// the cap coming in with the blend (at φ = 0 no lower than the ankle's start).
double Walker::stanceAnkle(const StairFoot& foot, double w, double phi, double flat) const {
    const double blend = foot.ankle0 + w * (flat - foot.ankle0);
    if (!foot.capAnkle) return blend;
    const double cap = foot.capPeak ? stairPeakDorsiflexion(foot.up)
                                    : stairAngle(foot.up, StairJoint::AnkleDorsiflexion, 0.5 * phi, 0.0);
    return std::min(blend, cap + (1 - w) * std::max(0.0, foot.ankle0 - cap));
}

// The stance leg of a stair step at one frame: q holds every angle but the stance ankle's, which blends from the
// step's first frame to the flat foot by φ = 0.12 while the foot turns about its pivot sole point; the hip's rotation
// keeps the foot's yaw and the pelvis is placed so that the pivot stays on its plant. `warm`, where given, carries the
// solves from the frame before: they start from its flat ankle, roll and hip rotation, and it receives this frame's.
DhmPose Walker::stairStance(DhmPosture& q, Side stance, const StairFoot& foot, double phi, StanceWarm* warm) const {
    const int a = dof(DhmDof::AnkleLDorsiflexion, stance);
    const int inv = dof(DhmDof::AnkleLInversion, stance), rot = dof(DhmDof::HipLRotation, stance);
    if (warm && !std::isnan(warm->roll)) q[size_t(inv)] = warm->roll, q[size_t(rot)] = warm->rotation;
    PlantedFoot yawOnly;
    yawOnly.yaw = foot.yaw;
    for (auto& s : yawOnly.sole) s = glm::dvec3(0.0);
    yawOnly.touched = {true, true, true};
    DhmPose pose = placeOnStance(m_body, q, stance, yawOnly, m_geo, true);
    // The ankle's dorsiflexion turns the foot's yaw a little too (its axis is oblique), and the hip's rotation that
    // holds the yaw tilts the foot again: the three are repeated until the ankle settles (to 0.1 mrad, 0.02 mm at the
    // ball), so that the foot both lies flat and keeps its yaw. Two rounds left the ball up to 2.9 mm above its tread
    // in mid-stance going up.
    const double w = smoothstep(phi / 0.12);
    // Each round's flattening starts from the flat ankle of the round (or frame) before, not from the blend.
    double last = 1e9, flat = warm && !std::isnan(warm->flat) ? warm->flat : q[size_t(a)];
    double* flatSlope = warm ? &warm->flatSlope : nullptr;
    double* rollSlope = warm ? &warm->rollSlope : nullptr;
    const DhmPosture q0 = q;
    const bool solved = warm && w > 0 && stanceNewton(q, stance, foot, w, phi, *warm, pose);
    if (!solved && warm) q = q0, updateLeg(m_body, q, stance, pose);
    for (int it = 0; it < 8 && !solved; ++it) {
        if (w > 0) {
            q[size_t(a)] = flat;
            flattenFoot(q, stance, pose, foot.rests, flatSlope);
            flat = q[size_t(a)];
            q[size_t(a)] = stanceAnkle(foot, w, phi, flat);
        } else {
            q[size_t(a)] = foot.ankle0;
        }
        // The roll's solve leaves the pose at q.
        levelFootRoll(q, stance, pose, rollSlope);
        holdFootYaw(m_body, q, stance, foot.yaw, m_geo, pose);
        if (std::abs(q[size_t(a)] - last) < 1e-4) break;
        last = q[size_t(a)];
    }
    if (warm) {
        if (w > 0 && !solved) warm->flat = flat;
        warm->roll = q[size_t(inv)], warm->rotation = q[size_t(rot)];
    }
    // A heel that rises at the stair gait's ankle turns the foot about its ball, which stays where the flat foot's
    // is (StairFoot::ballAt, resting on it over 0.1 rad of rise), and the toes stay flat on the tread (their
    // joint extends until the toe tip is at the ball's height): rolling over toes held straight, the foot came down
    // on its toe tip, which slid forward 14 mm on each tread going up.
    glm::dvec3 anchorAt = foot.pivotAt;
    int anchor = foot.pivot;
    double plantZ = foot.pivotAt.z;
    const double flatAnkle = solved ? warm->flat : flat;
    if (w > 0 && q[size_t(a)] < flatAnkle - 1e-9) {
        if (foot.pivot == HEEL) {
            anchor = BALL;
            anchorAt = foot.ballAt;
            plantZ += smoothstep((flatAnkle - q[size_t(a)]) / 0.1) * (foot.ballAt.z - foot.pivotAt.z);
        }
        flattenToes(q, stance, pose);
    }
    const auto sole = solePoints(pose, stance, m_geo);
    // The pivot keeps its place; the lowest sole point that rests on the tread rests on the plant's height. A point
    // over the nosing's edge is in the air: where the ankle cannot lay the foot flat at the end of a descending
    // stance (the shank leans far forward), the foot rolls onto its ball, its heel rising, rather than holding a toe
    // tip beyond the nosing at the tread's height with the heel and ball lifting off the tread.
    // The foot that has rolled so (its heel above its lowest forefoot point that rests, by more than the walk
    // metrics' tie, once the foot should lie flat) is carried by that forefoot point, which then keeps the place the
    // flat foot gave it: held at the heel, the body turned the foot about a heel in the air and dragged the toe tip
    // that carried it forward over the tread (1.4 mm on the top floor's last stance going down, where the ankle
    // reaches its dorsiflexion limit).
    if (w >= 1 && anchor == HEEL) {
        int fore = -1;
        for (int k : {BALL, TIP})
            if (foot.rests[size_t(k)] && (fore < 0 || sole[size_t(k)].z < sole[size_t(fore)].z - LOAD_TIE)) fore = k;
        if (fore >= 0 && sole[HEEL].z - sole[size_t(fore)].z > LOAD_TIE) {
            anchor = fore;
            anchorAt = fore == BALL ? foot.ballAt : foot.tipAt;
        }
    }
    glm::dvec3 d = anchorAt - sole[size_t(anchor)];
    double lowest = 1e300;
    for (int k = 0; k < 3; ++k)
        if (foot.rests[size_t(k)] || k == foot.pivot) lowest = std::min(lowest, sole[size_t(k)].z);
    d.z = plantZ - lowest;
    translatePose(pose, d);
    q[0] += d.x, q[1] += d.y, q[2] += d.z;
    return pose;
}

// Where a flat foot's ankle and toe joint lie relative to its heel sole point at yaw ψ.
void Walker::flatFootJoints(Side side, const glm::dvec3& heel, double yaw, glm::dvec3& ankle, glm::dvec3& toe) const {
    const int s = side == Side::Left ? 0 : 1;
    const double c = std::cos(yaw), sn = std::sin(yaw);
    auto rot = [&](const glm::dvec3& v) { return glm::dvec3(c * v.x - sn * v.y, sn * v.x + c * v.y, v.z); };
    ankle = heel + rot(m_neutralAnkle[s]);
    toe = heel + rot(m_neutralToe[s]);
}

// The swing leg reaching its footprint: the foot at yaw ψ, flat with its heel sole point at `heel`, or pitched toe
// down by `pitch` radians about its toe joint (a forefoot landing, the ball where the flat foot's would be). Analytic
// IK, with the hip's rotation turned until the foot's yaw is the footprint's. Returns the ankle's miss (metres).
double Walker::reachFoot(DhmPosture& q, Side side, const DhmPose& pelvisPose, const glm::dvec3& heel, double yaw,
                         double pitch) const {
    glm::dvec3 ankle, toe;
    flatFootJoints(side, heel, yaw, ankle, toe);
    if (pitch != 0) {
        // About the toe joint: the ball sole point lies straight below it, so that turning about the sole point
        // moved the joint forward by the sole's depth times the pitch's sine, and the ball and the flattened toes
        // with it (8 mm going up the office's flight at 25°, the toe tip then within the walk metrics' 3 cm of the
        // next riser).
        const double sn = std::sin(yaw), c = std::cos(yaw);
        const glm::dvec3 axis(-sn, c, 0); // the foot's left: a positive turn about it lowers the toe
        const glm::dquat r = glm::angleAxis(pitch, axis);
        ankle = toe + r * (ankle - toe);
    }
    // The hip's rotation turns the foot to the footprint's yaw (closed form, then the leg reaches the foot again),
    // within 0.6 rad of where it started; a round that turns the foot away is undone.
    const int rot = dof(DhmDof::HipLRotation, side);
    const double rot0 = q[size_t(rot)];
    const DhmPosture start = q;
    // Two ways to turn the hip, and the better result kept: the closed-form hold (exact where the leg's other angles
    // stay), and steps of the yaw error itself (internal rotation turns a left foot clockwise, a right foot
    // anticlockwise), which converge where re-reaching the foot moves the thigh's axis a lot.
    double bestErr = 1e9, bestOff = 1e9;
    DhmPosture best = q;
    for (int way = 0; way < 2; ++way) {
        DhmPosture x = start;
        double lastOff = 1e9;
        for (int it = 0; it < 8; ++it) {
            const LegIkResult r = dhmLegIk(m_body, x, side, ankle, &toe);
            DhmPose p = pelvisPose;
            updateLeg(m_body, r.posture, side, p);
            const double dy = wrapPi(yaw - footYaw(p, side, m_geo));
            if (std::abs(dy) >= lastOff) break;
            lastOff = std::abs(dy);
            // A better yaw counts only while the leg still reaches the foot as well (1 mm).
            if (lastOff < bestOff && r.ankleError <= std::max(bestErr, 0.001)) {
                bestOff = lastOff, bestErr = r.ankleError, best = r.posture;
            }
            if (lastOff < 1e-3) break;
            x = r.posture;
            if (way == 0)
                holdFootYaw(m_body, x, side, yaw, m_geo, p);
            else
                x[size_t(rot)] += side == Side::Left ? -dy : dy;
            x[size_t(rot)] = m_ref.clampToRange(rot, std::clamp(x[size_t(rot)], rot0 - 0.6, rot0 + 0.6));
        }
    }
    q = best;
    return bestErr;
}

// The state one stair step carries from stage to stage.
struct StairStep {
    const StairPlan& plan;
    Side stance, sw;
    DhmPosture qCur;
    DhmPose poseCur;
    bool up;
    double h0, h1, turn;
    WalkStep st;
    StairFoot sf;        // the stance foot
    DhmPosture target{}; // A7
    std::array<DhmPosture, FRAMES_PER_STEP> frames;
    std::array<DhmPose, FRAMES_PER_STEP> poses;
    std::array<double, FRAMES_PER_STEP> heading{};
    int iTo = 0;       // the trailing foot's toe-off frame
    double phiOff = 0; // ... and phase
    DhmPosture atToeOff{};
    std::array<ClampedSpline, 3> path; // the swing ankle's path (A9)
    double p2 = 0;                     // its last inner knot
    glm::dvec3 ankleAtContact{0.0};
    double landingPitch = 0;     // radians toe down at contact (A7)
    bool trailCap = false;       // the trailing foot's ankle keeps to the stair gait's
    bool flightAhead = false;    // the stance foot's surface has a riser ahead (a landing)
    bool offLanding = false;     // the swing foot leaves a landing between two flights, or the top floor going down
    bool stepOffLanding = false; // ... going down onto the first tread below it, from a stance foot on it too
    std::array<double, FRAMES_PER_STEP> raise{}; // metres the path rises for clearance, per frame
    StairStep(const StairPlan& p, Side s) : plan(p), stance(s), sw(other(s)), up(p.riser > 0), h0(0), h1(0), turn(0) {}
    double G(StairJoint j, double cycle) const { return stairAngle(up, j, cycle, plan.riser); }
    int hipSt() const { return dof(DhmDof::HipLFlexion, stance); }
    int kneeSt() const { return dof(DhmDof::KneeLFlexion, stance); }
};

Result<bool> Walker::stairStep(const StairPlan& plan, WalkResult& out) {
    const double t0 = threadCpuSeconds();
    StairStep S(plan, m_stance);
    S.qCur = out.motion.frames.back();
    S.poseCur = legPose(m_body, S.qCur);
    WalkStep& st = S.st;
    st.index = int(out.steps.size());
    st.leading = S.stance;
    st.startFrame = out.motion.frames.size() - 1;
    st.mode = S.up ? StepMode::StairsUp : StepMode::StairsDown;
    st.riser = plan.riser;
    S.h0 = m_heading, S.h1 = plan.heading;
    S.turn = wrapPi(S.h1 - S.h0);
    st.turn = S.turn;
    st.locomotion = glm::dvec3(std::cos(S.h1), std::sin(S.h1), 0);
    st.subGoal = plan.heel;
    st.last = plan.last;
    // The stance foot: it turns flat about the sole point that carries it now (the heel after a heel strike, the ball
    // after a forefoot landing), keeping its yaw.
    {
        const auto sole = solePoints(S.poseCur, S.stance, m_geo);
        S.sf.pivot = sole[BALL].z < sole[HEEL].z - 0.002 ? BALL : HEEL;
        S.sf.pivotAt = sole[size_t(S.sf.pivot)];
        S.sf.yaw = m_feet[S.stance == Side::Left ? 0 : 1].yaw;
        S.sf.ankle0 = S.qCur[size_t(dof(DhmDof::AnkleLDorsiflexion, S.stance))];
        // Where its heel rises, the flat, level foot's ball at its held yaw: the neutral foot's heel-to-ball offset
        // turned to the yaw (the flat pose at each frame's hip rotation, held for the raised foot, turned the offset
        // with the ankle's oblique axis: the ball slid 5 mm sideways as the heel rose), on the walk points under it
        // (the plant's height is the highest point under any sole point: a ball held there floated 5 mm over a
        // landing of the office's flight).
        {
            const glm::dvec3& b = m_neutralBall[S.stance == Side::Left ? 0 : 1];
            const double c = std::cos(S.sf.yaw), sn = std::sin(S.sf.yaw);
            S.sf.ballAt = S.sf.pivotAt + glm::dvec3(c * b.x - sn * b.y, sn * b.x + c * b.y, 0.0);
            if (const auto g = m_query.surfaceHeight(S.sf.ballAt, 0.03, 0.02, 0.02)) S.sf.ballAt.z = *g;
            const glm::dvec3& t = m_neutralTip[S.stance == Side::Left ? 0 : 1];
            S.sf.tipAt = S.sf.pivotAt + glm::dvec3(c * t.x - sn * t.y, sn * t.x + c * t.y, 0.0);
        }
        // From the second stair step of a flight on, the stance ankle keeps to the stair gait's: the first one's
        // stance foot comes from a level step (flat, the level clip's ankle), and rising on its ball from there to
        // the stair gait's ankle by the step's end took the heel 17 cm up on the top landing going down, the toes
        // then beyond their range on the next step. The trailing foot keeps to it where it did so in its stance.
        const bool sameMode = !out.steps.empty() && out.steps.back().mode == st.mode;
        // So does a step onto a landing's level going up where another flight follows (the landing between two
        // flights): its stance foot came from a tread, and laying it flat took the ankle to 37 degrees (people's
        // peak 14 ± 3). At the top the foot lies flat for the level step after it.
        const int segAt = m_terrain.segmentAt(arcOf(S.sf.pivotAt));
        const bool flightAhead =
            size_t(segAt) + 1 < m_terrain.segments.size() && m_terrain.riserAfter[size_t(segAt)] != 0.0;
        S.flightAhead = flightAhead;
        S.sf.capAnkle = !plan.join && (!plan.ontoLevel || (S.up && flightAhead)) && sameMode;
        // The step after the top going up, its stance foot landed flat on the floor from the last tread: the stance
        // ankle dorsiflexes no further than the stair gait's peak (people's mean, 13.9 degrees), the heel rising on the
        // ball beyond it, and its trailing foot (on the last tread) leaves it where its push-off would take the ankle
        // past the curve's plantarflexion. Laid flat it took the ankle to 24.3 degrees (people's peak 13.9 ± 2.9), and
        // the trailing ankle, pinned to its tread, to -38.9 (-12.1 ± 5.2) on the office's flight. (The first stair
        // step down has its own cap, below.)
        if (!plan.join && S.up && plan.ontoLevel && !flightAhead && sameMode) S.sf.capAnkle = S.sf.capPeak = true;
        // The swing foot leaves a landing between two flights (its trailing foot stands there), or, going down, the
        // top floor: its swing passes over the level's edge onto a tread as off a landing.
        const double swingAt = arcOf(S.poseCur.position[size_t(pt(DhmPoint::AnkleL, S.sw))]);
        S.offLanding = !plan.join && (onMidFlightLanding(m_terrain, swingAt, m_geo.length) ||
                                      (!S.up && onLevelAboveFlight(m_terrain, swingAt, m_geo.length)));
        // ... going down onto the first tread of a flight from a level where both feet stand: a landing between two
        // flights or the top floor (the same reach, about twice a tread ahead and a riser down). Taken as a step
        // between treads off the top floor, it reached the tread with the swing hip at 70.8 degrees (people's peak
        // 31 ± 4) on the analytic flight, 62.8 on the office's, the pelvis lowered early. The whole stance foot
        // stands on the level (its toe tip too): after a turn at the head of a flight the stance toe can reach over
        // the first tread and the footprint lie beside it, not twice a tread ahead; taken so there (office-small at
        // 3 M points, a 2 cm step), the capped stance foot below sent the next step's trailing foot 23.7 mm into the
        // first tread.
        S.stepOffLanding = !S.up && !plan.join && plan.ontoTread &&
                           onLevelAboveFlight(m_terrain, swingAt, m_geo.length) &&
                           onLevelAboveFlight(m_terrain, arcOf(S.sf.pivotAt), m_geo.length) &&
                           onLevelAboveFlight(m_terrain, arcOf(sole[TIP]), m_geo.length);
        // The first stair step down from a level where both feet stand (the top floor, a landing between two
        // flights), its stance foot flat from a level step: the stance ankle dorsiflexes no further than the stair
        // gait's peak (people's mean, 25.8 degrees), the heel rising on the ball beyond it, as in the step after the
        // top going up. Laid flat, it reached the ankle's 68.75-degree limit on the top floor (people's peak 25.8 ±
        // 3.6). Before the step was taken as one off a landing, the cap alone landed the swing foot on the office's
        // first tread at 44 degrees and slipped the next step's trailing foot 125 mm. The next step's trailing foot
        // (this stance foot) keeps to the stair gait's curve, as within the flight.
        if (S.stepOffLanding && !sameMode) S.sf.capAnkle = S.sf.capPeak = true;
        S.trailCap = S.sf.capAnkle && m_stairCapped;
        S.sf.up = S.up;
        // Over the tread: a walk point within the walk metrics' 3 cm and 2 cm of the plant's height.
        for (int k = 0; k < 3; ++k) {
            glm::dvec3 x = sole[size_t(k)];
            x.z = S.sf.pivotAt.z;
            S.sf.rests[size_t(k)] = k == S.sf.pivot || m_query.surfaceHeight(x, 0.03, 0.02, 0.02).has_value();
        }
        // The ball lies between the heel and the toe tip: where both rest on the tread it does too, a gap in the walk
        // points under it notwithstanding. Left out, the foot was laid flat heel to tip and held by heel and tip alone:
        // on office-small's landing before the upper flight (no walk point within 3 cm of the ball, the stance heel
        // 2 cm further back than the held walk's) the ball sank 14 mm into the landing as the heel rose.
        if (S.sf.rests[HEEL] && S.sf.rests[TIP]) S.sf.rests[BALL] = true;
    }
    stairTarget(S);
    stairStanceFrames(S);
    stairSwingPath(S);
    for (int i = S.iTo + 1; i < FRAMES_PER_STEP; ++i) stairSwingFrame(S, i);
    stairClearance(S);
    stairCommit(S, out);
    S.st.computeSeconds = threadCpuSeconds() - t0;
    out.steps.push_back(S.st);
    return !plan.last;
}

// A7: the target posture at φ = 1. The stance leg at the middle of its cycle, the swing foot on its footprint by
// analytic IK; where the footprint is out of the swing leg's reach, the stance hip and knee move (a small coordinate
// search) until it is in reach.
void Walker::stairTarget(StairStep& S) {
    const Side stance = S.stance, sw = S.sw;
    const StairPlan& plan = S.plan;
    const int hipSt = S.hipSt(), kneeSt = S.kneeSt();
    DhmPosture& target = S.target;
    target = m_ref.ref->keyFrameAtContact(sw);
    {
        const DhmPosture clip1 = m_ref.ref->postureAtPhase(stance, 1.0);
        for (int d = 3; d < DHM_LEG_DOF_FIRST; ++d) target[size_t(d)] = clip1[size_t(d)];
        target[3] = S.h1 + clip1[3];
    }
    // A join step (step-to) does not carry the body over the next tread: the stance leg starts from where it is and
    // rises straight as the other foot comes up beside it.
    // A step onto the stance foot's own surface keeps the level clip's stance leg, so that the level step after it
    // starts from the posture it expects.
    if (!plan.ontoLevel) {
        target[size_t(hipSt)] = plan.join ? 0.5 * S.qCur[size_t(hipSt)] : S.G(StairJoint::HipFlexion, 0.5);
        target[size_t(kneeSt)] = plan.join ? 0.5 * S.qCur[size_t(kneeSt)] : S.G(StairJoint::KneeFlexion, 0.5);
    }
    target[size_t(dof(DhmDof::ToeLExtension, stance))] = 0;
    // The toes flat under a forefoot landing.
    const int toeSw = dof(DhmDof::ToeLExtension, sw);
    double& pitch = S.landingPitch;
    pitch = plan.landingPitch;
    target[size_t(toeSw)] = pitch;
    // The stance hip's abduction goes to the clip's at this phase, so that the pelvis stands over the stance foot as
    // in the clip (kept from the step before, it would feed back into the next swing leg's reach and grow step by
    // step); its rotation and the ankle's inversion start from where they are (the stance below keeps the foot's yaw
    // and levels it across).
    target[size_t(dof(DhmDof::HipLAbduction, stance))] =
        m_ref.ref->postureAtPhase(stance, 1.0)[size_t(dof(DhmDof::HipLAbduction, stance))];
    for (int d : {dof(DhmDof::HipLRotation, stance), dof(DhmDof::AnkleLInversion, stance)})
        target[size_t(d)] = S.qCur[size_t(d)];
    // At φ = 1 the stance foot lies flat: its plant is where the flat foot's pivot point is. The swing leg starts
    // from the key-frame each time, so that the search's rounds do not accumulate its turns.
    const DhmPosture swingKey = target;
    auto placeTarget = [&](DhmPosture& x) {
        for (int d = dof(DhmDof::HipLFlexion, sw), e = d + 7; d < e; ++d) x[size_t(d)] = swingKey[size_t(d)];
        x[size_t(toeSw)] = pitch;
        DhmPose p = stairStance(x, stance, S.sf, 1.0);
        return reachFoot(x, sw, p, plan.heel, plan.yaw, pitch);
    };
    DhmPosture x = target;
    double miss = placeTarget(x);
    double stepSize = 0.08;
    const double lambda = 1e-4; // 0.1 rad away from the stair gait costs as much as 1 mm of miss
    // Off a landing down onto the first tread the footprint lies twice a tread ahead of the stance foot, and with the
    // stance leg at the stair gait's the swing hip reached it flexed to 43 degrees at contact (people's peak 31 ± 4
    // over the whole cycle): the search also brings the swing hip to within 0.1 rad of the stair gait's at contact,
    // the stance leg carrying the pelvis forward, while the foot is reached to 2 mm.
    const int hipSw = dof(DhmDof::HipLFlexion, sw);
    const bool offLanding = S.stepOffLanding; // a stance foot on the landing too (the step after it swings from the
                                              // landing past the first tread: its stance leg stays the gait's)
    const double hipSwMax = S.G(StairJoint::HipFlexion, 0.0) + 0.1;
    auto hipExcess = [&](const DhmPosture& y) { return offLanding ? std::max(0.0, y[size_t(hipSw)] - hipSwMax) : 0.0; };
    auto cost = [&](DhmPosture& y, double& m) {
        m = placeTarget(y);
        const double a = y[size_t(hipSt)] - swingKey[size_t(hipSt)], b = y[size_t(kneeSt)] - swingKey[size_t(kneeSt)];
        const double e = hipExcess(y);
        return m * m + lambda * (a * a + b * b) + 10 * lambda * e * e;
    };
    double bestCost = cost(x, miss);
    for (int it = 0; it < 30 && (miss > 0.002 || hipExcess(x) > 0); ++it) {
        bool improved = false;
        for (int j : {kneeSt, hipSt})
            for (double sgn : {1.0, -1.0}) {
                DhmPosture y = x;
                y[size_t(j)] = m_ref.clampToRange(j, y[size_t(j)] + sgn * stepSize);
                double m = 0;
                const double c = cost(y, m);
                if (offLanding && m > std::max(0.002, miss)) continue;
                if (c < bestCost) bestCost = c, x = y, miss = m, improved = true;
            }
        if (!improved) stepSize *= 0.5;
        if (stepSize < 1e-3) break;
    }
    target = x;
    miss = placeTarget(target);
    // Going up onto a tread, the foot lands on its forefoot where flat it would take the ankle beyond the stair
    // gait's at contact (a tread reached with the shank leaning far forward): it turns about its ball, heel up, by the
    // excess (twice, the ankle's change with the pitch being nearly but not quite the pitch).
    // So it does onto a landing between two flights (landing flat, its ankle went to 27 degrees), and onto the top
    // floor: landing flat there took the ankle to 28 degrees on the analytic flight (19.5 on the office's; people's
    // peak 13.9 ± 2.9), and the step after the top, whose stance ankle keeps to the stair gait's peak
    // (StairFoot::capPeak), lowers the heel as far as that lets it.
    if (S.up && !plan.join && !plan.ontoLevel) {
        const int ankSw = dof(DhmDof::AnkleLDorsiflexion, sw);
        const double atContact = S.G(StairJoint::AnkleDorsiflexion, 0.0);
        for (int it = 0; it < 2 && target[size_t(ankSw)] > atContact + 1e-3; ++it) {
            pitch = std::min(0.5, pitch + target[size_t(ankSw)] - atContact);
            miss = placeTarget(target);
        }
    }
    S.st.ikResidual = miss;
    S.st.fallback = plan.note;
    if (miss > m_cfg.maxReachError) {
        S.st.fallback += (S.st.fallback.empty() ? "" : "; ") + std::string("stair footprint out of reach (") +
                         std::to_string(miss) + " m off); nearest posture used";
        m_ctx.warn("walk: step " + std::to_string(S.st.index) + ": " + S.st.fallback);
    }
}

// A8 frames, stance leg: hip and knee on the stair gait's stance curve, displaced so that they meet the current
// posture at φ = 0 and the target at φ = 1; the other DOF blend between the two; the upper body follows the clip.
// During double support (to φ = STAIR_TOE_OFF at the latest) the trailing foot stays where it stands.
void Walker::stairStanceFrames(StairStep& S) {
    const Side stance = S.stance;
    const DhmPosture& qCur = S.qCur;
    const DhmPosture& target = S.target;
    const int hipSt = S.hipSt(), kneeSt = S.kneeSt(), toeSt = dof(DhmDof::ToeLExtension, stance);
    TrailingFoot trail = trailingFoot(S);
    StanceWarm warm; // the stance ankle's solves start where the frame before ended
    S.iTo = int(std::lround(STAIR_TOE_OFF * FRAMES_PER_STEP));
    for (int i = 1; i <= FRAMES_PER_STEP; ++i) {
        const double phi = double(i) * DPHI;
        DhmPosture q = qCur;
        S.heading[size_t(i - 1)] = S.h0 + S.turn * phi;
        const double w = smoothstep(phi);
        for (int d = 4; d < DHM_LEG_DOF_FIRST; ++d) {
            // The upper body and the pelvis's tilt and obliquity: the clip's own curve, moved from the current
            // posture to the target's.
            const double c = m_ref.valueAt(stance, d, i);
            q[size_t(d)] = c + (1 - w) * (qCur[size_t(d)] - m_ref.valueAt(stance, d, 0)) +
                           w * (target[size_t(d)] - m_ref.valueAt(stance, d, FRAMES_PER_STEP));
        }
        q[3] = S.heading[size_t(i - 1)] + (1 - w) * wrapPi(qCur[3] - S.h0) + w * wrapPi(target[3] - S.h1);
        for (int j : {0, 1}) {
            const int d = j == 0 ? hipSt : kneeSt;
            const StairJoint sj = j == 0 ? StairJoint::HipFlexion : StairJoint::KneeFlexion;
            // Off a landing down onto the first tread the stance leg lowers the body late (its cycle going on with
            // the cube of φ), as the swing foot passes the landing's edge: lowered as between treads, the pelvis
            // was 10 cm down while the foot crossed the edge, the swing knee and hip folding to clear it (hip 50
            // degrees; people's peak 31 ± 4).
            const double c = S.stepOffLanding ? 0.5 * phi * phi * phi : 0.5 * phi;
            double g = S.plan.join ? 0.0 : S.G(sj, c);
            double g0 = S.plan.join ? 0.0 : S.G(sj, 0.0), g1 = S.plan.join ? 0.0 : S.G(sj, 0.5);
            if (S.plan.ontoLevel)
                g = m_ref.valueAt(stance, d, i), g0 = m_ref.valueAt(stance, d, 0),
                g1 = m_ref.valueAt(stance, d, FRAMES_PER_STEP);
            // A step onto the stance foot's level (the landing's first) leaves the stair step's bent stance knee by
            // 0.6 of the step: blended over the whole step, the knee stayed bent through the swing, the pelvis 6 cm
            // low over the landing, and the swing hip flexed to 43 degrees reaching the footprint going down
            // (people's peak 31 ± 4).
            const double wl = S.plan.ontoLevel ? smoothstep(std::min(1.0, phi / 0.6)) : w;
            q[size_t(d)] = g + (1 - wl) * (qCur[size_t(d)] - g0) + wl * (target[size_t(d)] - g1);
        }
        for (int d : {dof(DhmDof::HipLAbduction, stance), dof(DhmDof::AnkleLInversion, stance), toeSt})
            q[size_t(d)] = qCur[size_t(d)] + w * (target[size_t(d)] - qCur[size_t(d)]);
        DhmPose pose = stairStance(q, stance, S.sf, phi, &warm);
        // The trailing leg goes on along its cycle from the middle.
        if (S.trailCap) trail.ankleCap = S.G(StairJoint::AnkleDorsiflexion, 0.5 + 0.5 * phi);
        // The foot leaves its tread where the leg cannot reach it, and, keeping to the stair gait, where its push-off
        // would take the ankle more than 0.1 rad past the curve's plantarflexion (reaching its tread on a straight
        // knee as the body rose, the trailing ankle went to -31° at toe-off going up; people's peak is -12 ± 5°).
        if (i <= S.iTo && !trail.released &&
            (!pinTrailingFoot(S.sw, trail, q, pose) ||
             (S.trailCap && q[size_t(dof(DhmDof::AnkleLDorsiflexion, S.sw))] < trail.ankleCap - 0.1))) {
            trail.released = true;
            S.iTo = std::max(1, i - 1);
        }
        updateLeg(m_body, q, S.sw, pose);
        S.frames[size_t(i - 1)] = q;
        S.poses[size_t(i - 1)] = pose;
    }
    S.phiOff = double(S.iTo) * DPHI;
    S.atToeOff = S.frames[size_t(S.iTo - 1)];
    S.frames[FRAMES_PER_STEP - 1] = target;
    S.poses[FRAMES_PER_STEP - 1] = legPose(m_body, target);
}

// The trailing foot as the step starts: where its ankle, toe joint and toe tip stand, its yaw and the axis it turns
// about as its heel rises.
TrailingFoot Walker::trailingFoot(const StairStep& S) const {
    TrailingFoot t;
    t.ankle = S.poseCur.position[size_t(pt(DhmPoint::AnkleL, S.sw))];
    t.toe = S.poseCur.position[size_t(pt(DhmPoint::ToeL, S.sw))];
    t.tip = solePoints(S.poseCur, S.sw, m_geo)[TIP];
    t.yaw = footYaw(S.poseCur, S.sw, m_geo);
    const double psi = t.yaw + m_geo.neutralYaw * (S.sw == Side::Left ? 1 : -1);
    t.axis = glm::dvec3(-std::sin(psi), std::cos(psi), 0);
    t.toe0 = S.qCur[size_t(dof(DhmDof::ToeLExtension, S.sw))];
    return t;
}

// The trailing foot turns about its toe joint as the body moves away (its heel rises, the toes stay flat where they
// stand), by the least pitch that lets the leg reach it. False where no pitch up to 40° does: it leaves the ground.
// Each round turns the hip to the foot's yaw and then reaches ankle and toe joint by IK, so that the round ends on
// the joints' places (ending on the yaw's turn left them up to the 1.5 mm accepted off, and the foot slid with them);
// a pitch counts once the leg reaches them to 0.4 mm with the foot's yaw held to 0.005 rad (where the hip's rotation
// cannot hold it, after a turn onto a flight, the IK reached the joints with the foot rolled about the line between
// them and its heel slid over the tread: 17.5 mm on the office-small scan).
// Each frame's rounds start from the hip rotation the frame before was pinned with, and the toe joint's solve, which
// moves neither ankle nor toe joint, runs only for the pitch that counts.
bool Walker::pinTrailingFoot(Side sw, TrailingFoot& t, DhmPosture& q, DhmPose& pose) const {
    const int toeSw = dof(DhmDof::ToeLExtension, sw), rotSw = dof(DhmDof::HipLRotation, sw);
    const int ankSw = dof(DhmDof::AnkleLDorsiflexion, sw);
    // The toe joint's extension that keeps the toe tip on its plant (false where its range cannot, by 1 mm), and the
    // pitch taken.
    auto accept = [&](DhmPosture& x, double pitch, bool force) {
        auto tipErr = [&](double v) {
            x[size_t(toeSw)] = v;
            updateLeg(m_body, x, sw, pose);
            return solePoints(pose, sw, m_geo)[TIP].z - t.tip.z;
        };
        double slope = t.tipSlope;
        double x0 = x[size_t(toeSw)], f0 = tipErr(x0);
        double x1 = m_ref.clampToRange(toeSw, firstSecantStep(x0, f0, &slope)), f1 = tipErr(x1);
        for (int it = 0; it < 4 && std::abs(f1) > 1e-5 && std::abs(f1 - f0) > 1e-12; ++it) {
            const double x2 = m_ref.clampToRange(toeSw, x1 - f1 * (x1 - x0) / (f1 - f0));
            x0 = x1, f0 = f1, x1 = x2, f1 = tipErr(x1);
        }
        if (!force && std::abs(f1) > 0.001) return false;
        keepSlope(&slope, x0, f0, x1, f1);
        t.tipSlope = slope;
        q = x, t.pitch = pitch, t.rotation = x[size_t(rotSw)];
        return true;
    };
    // The least pitch that reaches the joints with the ankle within its cap and the toe tip on its plant; where none
    // does up to 40°, the least that reaches them (a pitch beyond the toes' range dipped the tip 19 mm into the
    // tread going down the office's flight).
    std::optional<std::pair<DhmPosture, double>> reached;
    const glm::dvec3 hip = pose.position[size_t(pt(DhmPoint::HipL, sw))];
    const double legLength =
        glm::length(pose.position[size_t(pt(DhmPoint::KneeL, sw))] - hip) +
        glm::length(pose.position[size_t(pt(DhmPoint::AnkleL, sw))] - pose.position[size_t(pt(DhmPoint::KneeL, sw))]);
    // Pitches 0.02 rad apart; past the cap, the next one by the ankle's excess (the ankle turns about as far as the
    // foot pitches), so that a heel that must rise far does not take a leg solve per 0.02 rad.
    for (double pitch = t.pitch, step = 0.02; pitch <= 0.7; pitch += step) {
        step = 0.02;
        const glm::dquat r = glm::angleAxis(pitch, t.axis);
        const glm::dvec3 ankle = t.toe + r * (t.ankle - t.toe);
        // Beyond the leg's length from the hip the ankle is out of reach, without the leg's solves; so is a pitch
        // past the cap from one that did not reach in a frame before (the cap's pitch grows as the body goes on).
        if (glm::length(ankle - hip) > legLength + 0.0004 || (reached && pitch >= t.unreached - 1e-9)) {
            if (reached) break;
            continue;
        }
        DhmPosture x = q;
        x[size_t(toeSw)] = t.toe0 + pitch;
        if (!std::isnan(t.rotation)) x[size_t(rotSw)] = t.rotation;
        // The reach's miss hardly depends on the hip's rotation: a pitch whose leg misses by more than the 0.4 mm
        // accepted, the same to 0.1 µm as the round before, is given up there (rounds to the eighth left it as it
        // was).
        double off = 1, lastOff = 1;
        double yawErr = 1;
        updateLeg(m_body, x, sw, pose); // each round after the first starts where the last one updated the pose
        for (int it = 0; it < 8 && (off > 0.0003 || yawErr > 1e-3); ++it) {
            holdFootYaw(m_body, x, sw, t.yaw, m_geo, pose);
            x = dhmLegIk(m_body, x, sw, ankle, &t.toe).posture;
            updateLeg(m_body, x, sw, pose);
            off = std::max(glm::length(pose.position[size_t(pt(DhmPoint::AnkleL, sw))] - ankle),
                           glm::length(pose.position[size_t(pt(DhmPoint::ToeL, sw))] - t.toe));
            yawErr = std::abs(wrapPi(t.yaw - footYaw(pose, sw, m_geo)));
            if (it > 0 && off > 0.0004 + 1e-6 && std::abs(off - lastOff) < 1e-7) break;
            lastOff = off;
        }
        // Past the least pitch that reaches, one that does not ends the search: the leg reaches none further (each
        // took eight leg solves, 6 ms a step going down).
        if (off > 0.0004 || yawErr > 0.005) {
            if (!reached) continue;
            t.unreached = pitch;
            break;
        }
        if (!reached) reached.emplace(x, pitch);
        if (x[size_t(ankSw)] > t.ankleCap) {
            step = std::max(0.02, 0.02 * std::ceil((x[size_t(ankSw)] - t.ankleCap) / 0.02));
            continue;
        }
        DhmPosture y = x;
        if (accept(y, pitch, false)) return true;
        break;
    }
    if (reached) return accept(reached->first, reached->second, true);
    return false;
}

// A9, the swing ankle's path: from where the foot left its tread to above the highest nosing it passes (by
// nosingClearance, with the foot's own depth below the ankle), over the footprint, and down onto it.
void Walker::stairSwingPath(StairStep& S) {
    const Side sw = S.sw;
    const DhmPose& poseT = S.poses[FRAMES_PER_STEP - 1];
    const glm::dvec3 A0 = S.poses[size_t(S.iTo - 1)].position[size_t(pt(DhmPoint::AnkleL, sw))];
    const glm::dvec3 A3 = poseT.position[size_t(pt(DhmPoint::AnkleL, sw))];
    S.ankleAtContact = A3;
    // Off a landing down onto the first tread the first knot lies 70 % of the way (the foot near the landing's edge
    // by 40 % of the swing, while the stance leg still holds the pelvis high): at 45 % the foot crossed the edge
    // later, the pelvis lower, and the swing hip flexed to 45 degrees clearing it (people's peak 31 ± 4).
    glm::dvec3 P1 = A0 + (S.stepOffLanding ? 0.7 : 0.45) * (A3 - A0), P2 = A3 + 0.25 * (A0 - A3);
    double zTop = -1e300, zTop2 = -1e300;
    {
        double sa = arcOf(solePoints(S.poses[size_t(S.iTo - 1)], sw, m_geo)[BALL]);
        double sb = arcOf(solePoints(poseT, sw, m_geo)[TIP]);
        if (sa > sb) std::swap(sa, sb);
        // Going down, the highest surface under the sole where the path's first knot holds the ankle (12 cm behind
        // it to 25 cm ahead): the tread the foot leaves lies a riser above the one it passes over there, and the
        // first knot held at the height of the tread left put the ankle 11 cm above where it left it, the knee
        // folding to 124° (people's peaks 87 ± 6°). The clearance lift still keeps every nosing's clearance.
        // The second knot, over the footprint going down, by the surface under the sole there the same way: held
        // at the first knot's height, it kept the ankle over a tread 37 cm above its contact where the swing
        // passed over a landing's edge (the first knot over the landing, the footprint two risers below it), and
        // the knee folded to 122 degrees dropping it in the last fifth of the swing.
        // Off a landing onto its first tread, from the heel on (7 cm behind the ankle): the landing's edge, 6 cm
        // behind the heel, held the ankle 12 cm over the landing above the footprint, the knee folding under the hip
        // to 86 degrees and the hip to 54 (44 now; people's peak 31 ± 4); the clearance lift clears the edge.
        // A landing between two flights, or the top floor going down (S.offLanding): there the second knot also
        // follows the surface under the sole over the footprint. Held at the top floor's height, it kept the trailing
        // foot's ankle over the first tread while the body went down, the knee folding to 116.0 degrees on its way
        // to the second tread (people's peak 87 ± 6).
        double sa2 = sa, sb2 = sb;
        if (!S.up) {
            const double s1 = arcOf(P1), s2 = arcOf(A3);
            const double behind = S.offLanding && S.plan.ontoTread ? 0.07 : 0.12;
            sa2 = std::max(sa, s2 - behind), sb2 = std::min(sb, s2 + 0.25);
            sa = std::max(sa, s1 - 0.12), sb = std::min(sb, s1 + 0.25);
        }
        for (double x = sa; x <= sb + 1e-9; x += 0.02) zTop = std::max(zTop, m_terrain.heightAt(x));
        for (double x = sa2; x <= sb2 + 1e-9; x += 0.02) zTop2 = std::max(zTop2, m_terrain.heightAt(x));
        if (!(zTop > -1e299)) zTop = std::max(S.plan.heel.z, m_feet[S.stance == Side::Left ? 0 : 1].sole[HEEL].z);
        // Going up, the foot passes over nothing higher than the surface it lands on: with its toe tip within the
        // profile's 2 cm of the next riser (the last tread below a landing), the landing's height was taken, and
        // the knee folded to 102 degrees lifting the ankle over it (people's peak 86 ± 5).
        if (S.up) zTop = std::min(zTop, S.plan.heel.z);
        // Only where the foot leaves a landing or lands off a tread: between treads the knot stays (lowered there,
        // the clearance lift took the swing ankle to -44 degrees plantarflexion).
        if (!(zTop2 > -1e299) || S.up || (S.plan.ontoTread && !S.offLanding)) zTop2 = zTop;
    }
    const double ankleAboveSole = m_neutralAnkle[sw == Side::Left ? 0 : 1].z;
    const double zOver = zTop + m_cfg.nosingClearance + ankleAboveSole + (S.stepOffLanding ? 0.0 : 0.03);
    // Going up, the ankle reaches the first knot halfway through the swing: by 40 % of it, the foot rose over the
    // nosing while it was still behind the hip, the knee folding to 99° (people's peak 86 ± 5°).
    const double p1 = S.phiOff + (S.up ? 0.5 : 0.4) * (1 - S.phiOff);
    S.p2 = S.phiOff + 0.8 * (1 - S.phiOff);
    // Going down, the foot leaves its tread over the nosing ahead, and the first knot holds the ankle no higher than
    // where it left: 3 cm above, it stayed at the height of the tread left while the body went down and forward, and
    // the knee folded to 102° (people's peak 87 ± 6°).
    // Onto a landing's level there is no tread below to reach for: held at the height of the tread left, the foot
    // stayed there while it went 0.4 m on, the hip flexing to 65 degrees (people's peak 31 ± 4).
    P1.z = std::max({zOver,
                     S.up                                    ? A0.z + 0.03
                     : S.plan.ontoTread && !S.stepOffLanding ? A0.z
                                                             : A3.z + 0.03,
                     A3.z + 0.03});
    P2.z = std::max(A3.z + 0.04, std::min(P1.z, zTop2 + m_cfg.nosingClearance + ankleAboveSole + 0.03));
    // Going down, the foot is over its footprint before it drops below the nosing it passed, so that the heel keeps
    // the footprint's distance from the riser behind on the way down.
    if (!S.up) P2.x = A3.x, P2.y = A3.y;
    const double t[4] = {S.phiOff, p1, S.p2, 1.0};
    for (int c = 0; c < 3; ++c) {
        const double y[4] = {A0[c], P1[c], P2[c], A3[c]};
        S.path[size_t(c)] = ClampedSpline(t, y, 4, 0.0, 0.0);
    }
    // Going down onto a tread the first knot holds the ankle at the height it left from, but the spline through it
    // (level from toe-off, falling after it) rises above that height in between, and the swing knee folded to
    // 101.35 degrees at φ 0.72 of every mid-flight step with the steps' headings over their strides (99.9 with the
    // mid-step headings; people's peak 87 ± 6, 2.5 SD 101.25). The knot comes down by the spline's overshoot, no
    // lower than the nosing's clearance, until the spline stays within 2 mm of the height left: 100.6 and 99.3
    // degrees. (The clearance lift still raises the toe over the nosing of the tread it leaves.)
    if (!S.up && S.plan.ontoTread && !S.plan.ontoLevel) {
        for (int it = 0; it < 4; ++it) {
            double zMax = -1e300;
            for (int i = S.iTo; i <= FRAMES_PER_STEP; ++i) zMax = std::max(zMax, S.path[2].value(double(i) * DPHI));
            const double over = zMax - A0.z, z1 = std::max(zOver, P1.z - over);
            if (over < 0.002 || z1 >= P1.z - 1e-4) break;
            P1.z = z1, P2.z = std::min(P2.z, std::max(A3.z + 0.04, P1.z));
            const double y[4] = {A0.z, P1.z, P2.z, A3.z};
            S.path[2] = ClampedSpline(t, y, 4, 0.0, 0.0);
        }
    }
}

// A9, one swing frame: hip and knee by analytic IK along the path, the ankle's dorsiflexion on the stair gait's swing
// curve (displaced from toe-off over the first quarter step of the swing and to the target over the last), the other
// DOF blended from toe-off to the target.
void Walker::stairSwingFrame(StairStep& S, int i) {
    const Side sw = S.sw;
    const int hipSw = dof(DhmDof::HipLFlexion, sw), kneeSw = dof(DhmDof::KneeLFlexion, sw);
    const int ankSw = dof(DhmDof::AnkleLDorsiflexion, sw);
    const DhmPosture& a0 = S.atToeOff;
    const DhmPosture& a1 = S.target;
    const double phi = double(i) * DPHI;
    DhmPosture q = S.frames[size_t(i - 1)];
    const double u = smoothstep((phi - S.phiOff) / (1 - S.phiOff));
    const double ua = smoothstep((phi - S.phiOff) / 0.25), ub = smoothstep((phi - 0.75) / 0.25);
    const double c = 0.5 + 0.5 * phi, cTo = 0.5 + 0.5 * S.phiOff;
    const StairJoint A = StairJoint::AnkleDorsiflexion;
    q[size_t(ankSw)] =
        S.G(A, c) + (1 - ua) * (a0[size_t(ankSw)] - S.G(A, cTo)) + ub * (a1[size_t(ankSw)] - S.G(A, 1.0));
    // Going down onto the stance foot's level (the landing's first level step, the foot from the tread behind): the
    // ankle goes from toe-off to its flat landing. On the stair gait's curve it plantarflexed for a tread's forefoot
    // landing, the toe 10 cm down over the landing, and the clearance lift that raised it flexed the hip to 53
    // degrees.
    if (!S.up && (S.plan.ontoLevel || S.stepOffLanding))
        q[size_t(ankSw)] = a0[size_t(ankSw)] + u * (a1[size_t(ankSw)] - a0[size_t(ankSw)]);
    for (int d : {dof(DhmDof::HipLAbduction, sw), dof(DhmDof::HipLRotation, sw), dof(DhmDof::AnkleLInversion, sw),
                  dof(DhmDof::ToeLExtension, sw), hipSw, kneeSw})
        q[size_t(d)] = a0[size_t(d)] + u * (a1[size_t(d)] - a0[size_t(d)]);
    glm::dvec3 a(S.path[0].value(phi), S.path[1].value(phi), S.path[2].value(phi));
    // The spline may dip below the footprint's height before it sets down: the ankle comes down onto it.
    if (phi > S.p2) a.z = std::max(a.z, S.ankleAtContact.z);
    if (i == FRAMES_PER_STEP) a = S.ankleAtContact;
    DhmPose p = S.poses[size_t(i - 1)];
    // Off a landing down onto the first tread the foot stays level over the landing (toe no lower than the heel) until
    // 40 % of the swing, coming to the blend's angle by 80 %: pitched toe down there for its forefoot landing, its toe
    // tip was the sole's lowest point over the landing and the clearance lift raised the foot 11 cm, the swing hip
    // flexing to 48 degrees (people's peak 31 ± 4).
    const double keepLevel =
        S.stepOffLanding ? 1 - smoothstep((phi - S.phiOff - 0.4 * (1 - S.phiOff)) / (0.4 * (1 - S.phiOff))) : 0.0;
    auto levelFoot = [&](DhmPosture& x) {
        if (keepLevel <= 0) return;
        DhmPose pl = p;
        auto tilt = [&](double v) {
            x[size_t(ankSw)] = v;
            updateLeg(m_body, x, sw, pl);
            const auto sp = solePoints(pl, sw, m_geo);
            return sp[TIP].z - sp[HEEL].z;
        };
        const double blend = x[size_t(ankSw)];
        double x0 = blend, f0 = tilt(x0), x1 = x0 + 0.05, f1 = tilt(x1);
        for (int it = 0; it < 6 && std::abs(f1) > 1e-5 && std::abs(f1 - f0) > 1e-12; ++it) {
            const double x2 = m_ref.clampToRange(ankSw, x1 - std::clamp(f1 * (x1 - x0) / (f1 - f0), -0.1, 0.1));
            x0 = x1, f0 = f1, x1 = x2, f1 = tilt(x1);
        }
        x[size_t(ankSw)] = std::max(blend, blend + keepLevel * (x1 - blend));
    };
    const double rise = i == FRAMES_PER_STEP ? 0.0 : S.raise[size_t(i - 1)];
    if (rise > 0) {
        // The clearance rise lifts the foot straight up: bending the knee further to raise the ankle tips the foot
        // toe down with it, and a toe that was the lowest point stayed where it was however far the ankle rose (the
        // lift then grew pass by pass without clearing it). The ankle keeps the foot's pitch of the path below.
        DhmPosture q0 = dhmLegIk(m_body, q, sw, a).posture;
        levelFoot(q0);
        DhmPose p0 = p;
        updateLeg(m_body, q0, sw, p0);
        const auto s0 = solePoints(p0, sw, m_geo);
        const double want = s0[TIP].z - s0[HEEL].z;
        q = dhmLegIk(m_body, q0, sw, a + glm::dvec3(0, 0, rise)).posture;
        auto pitchErr = [&](double v) {
            q[size_t(ankSw)] = v;
            updateLeg(m_body, q, sw, p);
            const auto sp = solePoints(p, sw, m_geo);
            return sp[TIP].z - sp[HEEL].z - want;
        };
        // Secant steps of at most 0.1 rad, the best angle met kept: where no angle quite keeps the pitch (the error
        // has a shallow minimum 0.2 mm above it), the steps ran off to the ankle's range, and going down the flight
        // below a landing the swing ankle jumped to -48.5 degrees for one frame in every other step (people's peak
        // -29 ± 5).
        double x0 = q[size_t(ankSw)], f0 = pitchErr(x0), x1 = x0 + 0.05, f1 = pitchErr(x1);
        double best = std::abs(f1) < std::abs(f0) ? x1 : x0, bestErr = std::min(std::abs(f0), std::abs(f1));
        for (int it = 0; it < 6 && std::abs(f1) > 1e-5 && std::abs(f1 - f0) > 1e-12; ++it) {
            const double x2 = m_ref.clampToRange(ankSw, x1 - std::clamp(f1 * (x1 - x0) / (f1 - f0), -0.1, 0.1));
            x0 = x1, f0 = f1, x1 = x2, f1 = pitchErr(x1);
            if (std::abs(f1) < bestErr) best = x1, bestErr = std::abs(f1);
        }
        if (x1 != best) pitchErr(best);
        // Going up onto a landing's level or the top floor's, no further dorsiflexed than on the path below
        // (keeping the pitch there took the ankle to 21.5 degrees stepping from the last tread onto the landing, and
        // from the last tread onto the top floor; people's peak 14 ± 3): the passes after lift the toe the rest of
        // the way. (At the top the toe once caught the top floor's nosing, 19 mm, while the step onto the top
        // floor landed flat; since it lands on its forefoot the contact bounds hold.)
        if (S.up && S.plan.ontoLevel) q[size_t(ankSw)] = std::min(q[size_t(ankSw)], q0[size_t(ankSw)]);
    } else {
        q = dhmLegIk(m_body, q, sw, a).posture;
        levelFoot(q);
    }
    updateLeg(m_body, q, sw, p);
    S.frames[size_t(i - 1)] = q;
    S.poses[size_t(i - 1)] = p;
}

// Clearance: where a sole sample passes closer than nosingClearance to a tread in mid-swing (or below one near its
// ends, up to the frame before contact), the path rises there by the shortfall, spread smoothly over ten frames either
// side and never beyond the shortfall itself, to nothing at toe-off and at contact; the frames are solved again.
void Walker::stairClearance(StairStep& S) {
    const Side sw = S.sw;
    double minClear = 1e9, lift = 0;
    auto lowestOf = [&](const DhmPose& p) {
        double lo = 1e9;
        for (const auto& x : swingSamples(p, sw))
            if (const auto g = m_query.surfaceHeight(x, 0.03, 0.4, 0.4)) lo = std::min(lo, x.z - *g);
        return lo;
    };
    auto bump = [&](double phi) { return std::sin(PI * std::clamp((phi - S.phiOff) / (1 - S.phiOff), 0.0, 1.0)); };
    // Each frame's lowest point, measured again only where the pass before re-solved the frame.
    std::array<double, FRAMES_PER_STEP> lowest{};
    std::array<bool, FRAMES_PER_STEP> stale{};
    stale.fill(true);
    // Passes of measure-and-lift, the last one only measuring. A walk that converged within fewer stops there; with
    // the twisting stance foot (WalkConfig::stanceFootTwist) the swing foot of the first stair step going down leaves
    // a foot turned out by the clip's toe-out, and 8 passes left it 0.2 mm short of a 5 cm nosing clearance.
    constexpr int PASSES = 12;
    for (int pass = 0; pass < PASSES; ++pass) {
        std::array<double, FRAMES_PER_STEP> shortfall{};
        bool any = false;
        minClear = 1e9;
        for (int i = S.iTo + 1; i < FRAMES_PER_STEP; ++i) {
            const double phi = double(i) * DPHI;
            if (stale[size_t(i - 1)]) lowest[size_t(i - 1)] = lowestOf(S.poses[size_t(i - 1)]);
            stale[size_t(i - 1)] = false;
            const double lo = lowest[size_t(i - 1)];
            if (lo > 1e8) continue;
            const bool mid = phi >= S.phiOff + 0.1 && phi <= 0.9;
            const double want = mid ? m_cfg.nosingClearance : 0.0;
            if (mid) minClear = std::min(minClear, lo);
            if (lo < want) shortfall[size_t(i - 1)] = want - lo + 0.001, any = true;
        }
        if (!any || pass + 1 == PASSES) break;
        constexpr int SPREAD = 10;
        for (int i = S.iTo + 1; i < FRAMES_PER_STEP; ++i) {
            double e = 0;
            const double bi = bump(double(i) * DPHI);
            for (int j = std::max(S.iTo + 1, i - SPREAD); j <= std::min(FRAMES_PER_STEP - 1, i + SPREAD); ++j) {
                if (shortfall[size_t(j - 1)] <= 0) continue;
                const double cc = std::cos(0.5 * PI * double(j - i) / double(SPREAD + 1));
                const double bj = std::max(1e-3, bump(double(j) * DPHI));
                e = std::max(e, shortfall[size_t(j - 1)] * cc * cc * std::min(1.0, bi / bj));
            }
            if (e <= 0) continue;
            S.raise[size_t(i - 1)] = std::min(0.3, S.raise[size_t(i - 1)] + e);
            lift = std::max(lift, S.raise[size_t(i - 1)]);
            stairSwingFrame(S, i);
            stale[size_t(i - 1)] = true;
        }
    }
    S.st.clearanceLift = lift;
    S.st.minClearance = minClear > 1e8 ? 0.0 : minClear;
    S.st.toeOffPhase = S.phiOff;
}

// The frames into the walk; the stance foot as it stands flat now, the swing foot landed on its footprint.
void Walker::stairCommit(StairStep& S, WalkResult& out) {
    WalkStep& st = S.st;
    const int li = S.stance == Side::Left ? 0 : 1;
    PlantedFoot& stanceFoot = m_feet[li];
    PlantedFoot& trailFoot = m_feet[1 - li];
    for (int i = 1; i <= FRAMES_PER_STEP; ++i) {
        out.motion.frames.push_back(S.frames[size_t(i - 1)]);
        out.stepOfFrame.push_back(st.index);
        out.phaseOfFrame.push_back(double(i) * DPHI);
        out.headingOfFrame.push_back(S.heading[size_t(i - 1)]);
    }
    out.stepOfFrame[st.startFrame] = st.index;
    out.phaseOfFrame[st.startFrame] = 0.0;
    st.endFrame = out.motion.frames.size() - 1;
    const DhmPose& poseEnd = S.poses[FRAMES_PER_STEP - 1];
    stanceFoot.sole = solePoints(poseEnd, S.stance, m_geo);
    stanceFoot.touched = {true, true, true};
    stanceFoot.carrier = BALL;
    stanceFoot.pivotYaw = stanceFoot.pivotClipYaw = std::numeric_limits<double>::quiet_NaN();
    const auto sole = solePoints(poseEnd, S.sw, m_geo);
    trailFoot = plantFoot(sole, footYaw(poseEnd, S.sw, m_geo), HEEL, S.sw, m_geo, &m_query);
    // A sole point that landed above the others (a clip's toes still raised at contact: Bandai's masculine walk
    // lands its toe tip 17 mm up) has not touched: the level step after it would hold it there through its stance.
    // Its plant stays the flat foot's until it comes down.
    const double lowest = std::min({sole[HEEL].z, sole[BALL].z, sole[TIP].z});
    for (int k = 0; k < 3; ++k) {
        trailFoot.touched[size_t(k)] = sole[size_t(k)].z - lowest < 0.003;
        if (trailFoot.touched[size_t(k)]) trailFoot.sole[size_t(k)] = sole[size_t(k)];
    }
    // The footprint is where the foot stands on its tread. A forefoot landing (going up, its heel 9 cm above the tread
    // on the office's flight) stands on its ball through the stance after it: its heel sole point lies where the flat
    // foot's does, ball fixed, on the walk points under it. The raised heel at contact, recorded as it was, left every
    // ascent's footprints out of a count by tread height. A foot that did not reach its footprint (the nearest
    // posture used) stands nowhere: its record stays the heel where the leg brought it.
    const bool reached = st.ikResidual <= m_cfg.maxReachError;
    const int lands = !reached || trailFoot.touched[HEEL] ? HEEL : trailFoot.touched[BALL] ? BALL : TIP;
    Footprint fp;
    fp.side = S.sw;
    fp.step = st.index;
    fp.frame = st.endFrame;
    fp.heel = lands == HEEL ? sole[HEEL] : plantFoot(sole, trailFoot.yaw, lands, S.sw, m_geo, &m_query).sole[HEEL];
    fp.yaw = trailFoot.yaw;
    fp.searched = S.plan.heel;
    out.footprints.push_back(fp);
    st.length = glm::dot(glm::dvec3(fp.heel - stanceFoot.sole[HEEL]) * glm::dvec3(1, 1, 0), st.locomotion);
    if (!st.fallback.empty()) out.metrics.fallbacks++;
    m_heading = S.h1;
    m_stance = S.sw;
    m_stanceFlat = true;
    m_stairCapped = S.sf.capAnkle && (!S.sf.capPeak || !S.up); // the first step down's peak cap carries on
}

} // namespace host::walkdetail
