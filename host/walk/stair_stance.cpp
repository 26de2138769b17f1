// The stair step's stance leg (see stairs.cpp): the stance foot laid flat and level by secant and Newton steps, its
// toes and its ankle's cap, and the stance leg's posture at one frame.
#include "walk/stair_step.h"
#include "walk/walker.h"

#include <algorithm>
#include <cmath>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

namespace host::walkdetail {

namespace {

void translatePose(DhmPose& p, const glm::dvec3& d) {
    for (auto& x : p.position) x += d;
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
        const double toesIn = q[size_t(dof(DhmDof::ToeLExtension, stance))];
        flattenToes(q, stance, pose);
        // A foot carried on its ball with its toes laid flat and its heel over the nosing (a forefoot landing whose
        // heel cannot come down): the toe joint's axis is oblique, so the toes' extension that follows the foot's
        // pitch swings the toe tip about the ball, across the foot's axis (0.7 mm a frame on the first tread after
        // the head's turn, the tip tied with the ball as the loaded point). The toes keep the flat foot's direction
        // from the ball at its yaw instead: the hip's rotation turns the raised heel a little, and ball and tip stay
        // where they rest. Where the tip rests on the tread, steps on the foot's held yaw find that rotation. Where
        // it rests on no walk point (over the nosing, or a gap in the tread's points), the toes are laid flat all
        // the same, and the heel-to-toe yaw those steps and the rounds above hold is ill-defined: on a foot pitched
        // 50-70 degrees with its roll at the inversion's limit, the rounds' hip rotation jumped between two
        // solutions 48 degrees apart from frame to frame (office-small at 3 M points, mezzanine to room D), the toe
        // tip swinging 43 degrees about the ball and, its joint at the extension limit, dipping 7.95 mm into the
        // tread; with the twisting stance foot at 2 M points, the tip swung 1.3-1.8 mm a frame about the ball. There
        // secant steps on the hip's rotation bring the ball-to-tip direction itself to the flat foot's (the toes
        // laid flat afresh at each), starting from the frame before's rotation, so that the toes follow one branch
        // through the step.
        if (foot.pivot == BALL && !foot.rests[HEEL]) {
            const glm::dvec3 want = foot.tipAt - foot.ballAt;
            const double wantDir = std::atan2(want.y, want.x);
            if (foot.rests[TIP]) {
                double yaw = foot.yaw;
                for (int it = 0; it < 4; ++it) {
                    const auto s1 = solePoints(pose, stance, m_geo);
                    const double e = wrapPi(std::atan2(s1[TIP].y - s1[BALL].y, s1[TIP].x - s1[BALL].x) - wantDir);
                    if (std::abs(e) < 1e-5) break;
                    yaw -= e;
                    holdFootYaw(m_body, q, stance, yaw, m_geo, pose);
                    flattenToes(q, stance, pose);
                }
            } else {
                // The ball-to-tip direction's error with the hip's rotation at r, the toes laid flat afresh.
                const int toe = dof(DhmDof::ToeLExtension, stance);
                auto err = [&](double r) {
                    q[size_t(rot)] = r, q[size_t(toe)] = toesIn;
                    updateLeg(m_body, q, stance, pose);
                    flattenToes(q, stance, pose);
                    const auto s1 = solePoints(pose, stance, m_geo);
                    return wrapPi(std::atan2(s1[TIP].y - s1[BALL].y, s1[TIP].x - s1[BALL].x) - wantDir);
                };
                double x0 = m_ref.clampToRange(rot, warm && !std::isnan(warm->toesRotation) ? warm->toesRotation
                                                                                            : q[size_t(rot)]);
                double f0 = err(x0);
                if (std::abs(f0) >= 1e-5) {
                    double x1 = m_ref.clampToRange(rot, x0 + (f0 > 0 ? -0.01 : 0.01)), f1 = err(x1);
                    for (int it = 0; it < 8 && std::abs(f1) >= 1e-5 && std::abs(f1 - f0) > 1e-12; ++it) {
                        const double x2 = m_ref.clampToRange(rot, x1 - f1 * (x1 - x0) / (f1 - f0));
                        x0 = x1, f0 = f1, x1 = x2, f1 = err(x1);
                    }
                    if (std::abs(f1) > std::abs(f0)) err(x0);
                }
            }
            if (warm) warm->toesRotation = q[size_t(rot)];
        }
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

} // namespace host::walkdetail
