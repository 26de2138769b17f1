// Analytic IK of one leg: knee from the hip–ankle distance, hip flexion and abduction by the two-axis solver (its
// internal rotation kept), ankle towards a toe target by the two-axis solver.
#include "dhm/dhm.h"

#include <algorithm>
#include <cmath>

namespace host {

LegIkResult dhmLegIk(const DhmBody& body, const DhmPosture& posture, Side side, const glm::dvec3& ankleTarget,
                     const glm::dvec3* toeTarget, bool keepKnee) {
    const bool left = side == Side::Left;
    const DhmPoint hip = left ? DhmPoint::HipL : DhmPoint::HipR, knee = left ? DhmPoint::KneeL : DhmPoint::KneeR;
    const DhmPoint ankle = left ? DhmPoint::AnkleL : DhmPoint::AnkleR, toe = left ? DhmPoint::ToeL : DhmPoint::ToeR;
    const int fFlex = dhmPointInfo(hip).firstDof, fAbd = fFlex + 1, fRot = fFlex + 2;
    const int fKnee = dhmPointInfo(knee).firstDof, ankleDof = dhmPointInfo(ankle).firstDof;
    LegIkResult out;
    out.posture = posture;
    DhmPosture& q = out.posture;
    // The hip joint centre hangs from the pelvis alone: no forward kinematics of the rest of the body.
    const glm::dquat pelvis = dhmJointRotation(posture, DhmPoint::Pelvis);
    const glm::dvec3 hipPos = glm::dvec3(posture[0], posture[1], posture[2]) + pelvis * body.offset[size_t(hip)];
    const glm::dvec3 d = glm::conjugate(pelvis) * (ankleTarget - hipPos);
    const glm::dvec3 k = body.offset[size_t(knee)], a = body.offset[size_t(ankle)];

    // 1. Knee: |k + R(n, θ)·a| = |d|, a cosine-sine equation A cos θ + B sin θ = C in θ.
    const glm::dvec3 n = dhmDofInfo(fKnee).axis;
    const double nk = glm::dot(n, k), na = glm::dot(n, a);
    const double A = glm::dot(k, a) - nk * na, B = glm::dot(k, glm::cross(n, a));
    const double C = 0.5 * (glm::dot(d, d) - glm::dot(k, k) - glm::dot(a, a)) - nk * na;
    const double r = std::hypot(A, B);
    bool exact = true;
    double ratio = r > 1e-12 ? C / r : 1.0;
    if (ratio > 1 || ratio < -1) exact = false, ratio = std::clamp(ratio, -1.0, 1.0);
    const double phi = std::atan2(B, A), delta = std::acos(ratio);
    const double hint = posture[size_t(fKnee)];
    const double t1 = std::remainder(phi + delta, 2 * 3.14159265358979323846);
    const double t2 = std::remainder(phi - delta, 2 * 3.14159265358979323846);
    // Of the two solutions: the one in the knee's range, bending forwards, nearer the current flexion.
    const auto& ki = dhmDofInfo(fKnee);
    auto score = [&](double t) {
        const double outside = t < ki.minValue ? ki.minValue - t : (t > ki.maxValue ? t - ki.maxValue : 0.0);
        return 10 * outside + (t < -1e-9 ? 1.0 : 0.0) + std::abs(t - hint);
    };
    double theta = std::clamp(score(t1) <= score(t2) ? t1 : t2, ki.minValue, ki.maxValue);
    if (keepKnee) theta = hint, exact = true;
    q[size_t(fKnee)] = theta;

    // 2. Hip flexion and abduction aim the leg (its internal rotation kept) at the target.
    const glm::dvec3 leg = glm::angleAxis(q[size_t(fRot)], dhmDofInfo(fRot).axis) * (k + glm::angleAxis(theta, n) * a);
    const double dl = glm::length(d);
    if (dl > 1e-9 && glm::length(leg) > 1e-9) {
        const TwoAxisSolution s =
            solveTwoAxis(dhmDofInfo(fFlex).axis, dhmDofInfo(fAbd).axis, glm::normalize(leg), d / dl, q[size_t(fAbd)]);
        q[size_t(fFlex)] = std::clamp(s.theta1, dhmDofInfo(fFlex).minValue, dhmDofInfo(fFlex).maxValue);
        q[size_t(fAbd)] = std::clamp(s.theta2, dhmDofInfo(fAbd).minValue, dhmDofInfo(fAbd).maxValue);
        exact = exact && s.exact;
    } else {
        exact = false;
    }

    // 3. Ankle: the toe joint towards its target, if one is given.
    if (toeTarget) {
        // The shank's rotation and the ankle's place as dhmForwardKinematics gives them (the same products in the
        // same order), over the chain pelvis, hip, knee alone: the body's other joints do not move them.
        const glm::dquat thigh = pelvis * dhmJointRotation(q, hip);
        const glm::dvec3 kneePos = hipPos + thigh * body.offset[size_t(knee)];
        const glm::dquat shank = thigh * dhmJointRotation(q, knee);
        const glm::dvec3 anklePos = kneePos + shank * body.offset[size_t(ankle)];
        const glm::dvec3 dir = glm::conjugate(shank) * (*toeTarget - anklePos);
        if (glm::length(dir) > 1e-9 && glm::length(body.offset[size_t(toe)]) > 1e-9) {
            const TwoAxisSolution t = solveTwoAxis(dhmDofInfo(ankleDof).axis, dhmDofInfo(ankleDof + 1).axis,
                                                   glm::normalize(body.offset[size_t(toe)]), glm::normalize(dir),
                                                   posture[size_t(ankleDof + 1)]);
            q[size_t(ankleDof)] = t.theta1;
            q[size_t(ankleDof + 1)] = t.theta2;
            if (!t.exact) exact = false;
        }
    }
    const glm::dvec3 reachedAnkle = hipPos + pelvis * (dhmJointRotation(q, hip) * (k + dhmJointRotation(q, knee) * a));
    out.ankleError = glm::length(reachedAnkle - ankleTarget);
    out.reached = exact && out.ankleError <= 1e-6;
    return out;
}

} // namespace host
