// The stair step's stance frames (A8, see stairs.cpp) and its trailing foot, pinned to its tread about its toe joint
// until toe-off.
#include "walk/stair_step.h"
#include "walk/walker.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

namespace host::walkdetail {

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

} // namespace host::walkdetail
