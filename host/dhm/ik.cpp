// Analytic IK of one leg: knee from the law of cosines, hip by the smallest turn, ankle by the two-axis solver.
#include "dhm/dhm.h"

#include <algorithm>
#include <cmath>

namespace host {

namespace {

// The rotation taking unit vector a to unit vector b by the smallest angle.
glm::dquat rotationBetween(const glm::dvec3& a, const glm::dvec3& b) {
    const double c = glm::dot(a, b);
    if (c > 1 - 1e-15) return {1, 0, 0, 0};
    if (c < -1 + 1e-15) {
        glm::dvec3 axis = glm::cross(a, glm::dvec3(1, 0, 0));
        if (glm::length(axis) < 1e-6) axis = glm::cross(a, glm::dvec3(0, 1, 0));
        return glm::angleAxis(3.14159265358979323846, glm::normalize(axis));
    }
    const glm::dvec3 axis = glm::cross(a, b);
    return glm::normalize(glm::dquat(1 + c, axis.x, axis.y, axis.z));
}

} // namespace

LegIkResult dhmLegIk(const DhmBody& body, const DhmPosture& posture, Side side, const glm::dvec3& ankleTarget,
                     const glm::dvec3* toeTarget) {
    const bool left = side == Side::Left;
    const DhmPoint hip = left ? DhmPoint::HipL : DhmPoint::HipR, knee = left ? DhmPoint::KneeL : DhmPoint::KneeR;
    const DhmPoint ankle = left ? DhmPoint::AnkleL : DhmPoint::AnkleR, toe = left ? DhmPoint::ToeL : DhmPoint::ToeR;
    const int hipDof = dhmPointInfo(hip).firstDof, kneeDof = dhmPointInfo(knee).firstDof;
    const int ankleDof = dhmPointInfo(ankle).firstDof;
    LegIkResult out;
    out.posture = posture;
    const DhmPose pose = dhmForwardKinematics(body, posture);
    const glm::dquat pelvis = pose.rotation[0];
    const glm::dvec3 hipPos = pose.position[size_t(hip)];

    // 1. Knee: |k + R(axis, θ)·a| = d, with k the knee offset in the thigh and a the ankle offset in the shank.
    const glm::dvec3 k = body.offset[size_t(knee)], a = body.offset[size_t(ankle)];
    const glm::dvec3 axis = dhmDofInfo(kneeDof).axis;
    const double d = glm::length(ankleTarget - hipPos);
    // k·R(θ)a = k·a∥ + cosθ k·a⊥ + sinθ k·(axis × a): a cosine-sine equation in θ.
    const glm::dvec3 aPar = glm::dot(a, axis) * axis, aPerp = a - aPar;
    const double A = glm::dot(k, aPerp), B = glm::dot(k, glm::cross(axis, a));
    const double C = 0.5 * (d * d - glm::dot(k, k) - glm::dot(a, a)) - glm::dot(k, aPar);
    const double R = std::hypot(A, B);
    double ratio = R > 1e-12 ? C / R : 1.0;
    if (ratio > 1 || ratio < -1) out.reached = false;
    ratio = std::clamp(ratio, -1.0, 1.0);
    const double phi = std::atan2(B, A), delta = std::acos(ratio);
    // Two solutions; the knee bends forward (positive flexion) within its range when it can.
    double theta = std::remainder(phi + delta, 2 * 3.14159265358979323846);
    const double other = std::remainder(phi - delta, 2 * 3.14159265358979323846);
    if (theta < -1e-9 || (other >= -1e-9 && other < theta)) theta = other;
    if (theta < 0 && other < 0) theta = std::max(theta, other);
    out.posture[size_t(kneeDof)] = theta;

    // 2. Hip: the smallest turn (in the pelvis frame) from where the ankle would be to where it should go.
    const glm::dquat hipRot = dhmJointRotation(posture, hip);
    const glm::dvec3 legLocal = k + glm::angleAxis(theta, axis) * a;
    const glm::dvec3 now = hipRot * legLocal;
    const glm::dvec3 want = glm::conjugate(pelvis) * (ankleTarget - hipPos);
    glm::dquat newHip = hipRot;
    if (glm::length(want) > 1e-9 && glm::length(now) > 1e-9)
        newHip = rotationBetween(glm::normalize(now), glm::normalize(want)) * hipRot;
    const glm::dvec3 h =
        decomposeCardan(newHip, dhmDofInfo(hipDof).axis, dhmDofInfo(hipDof + 1).axis, dhmDofInfo(hipDof + 2).axis);
    out.posture[size_t(hipDof)] = h.x, out.posture[size_t(hipDof + 1)] = h.y, out.posture[size_t(hipDof + 2)] = h.z;

    // 3. Ankle: the toe joint towards its target, if one is given.
    if (toeTarget) {
        const DhmPose p2 = dhmForwardKinematics(body, out.posture);
        const glm::dquat shank = p2.rotation[size_t(knee)];
        const glm::dvec3 dir = glm::conjugate(shank) * (*toeTarget - p2.position[size_t(ankle)]);
        if (glm::length(dir) > 1e-9 && glm::length(body.offset[size_t(toe)]) > 1e-9) {
            const TwoAxisSolution t = solveTwoAxis(dhmDofInfo(ankleDof).axis, dhmDofInfo(ankleDof + 1).axis,
                                                   glm::normalize(body.offset[size_t(toe)]), glm::normalize(dir),
                                                   posture[size_t(ankleDof + 1)]);
            out.posture[size_t(ankleDof)] = t.theta1;
            out.posture[size_t(ankleDof + 1)] = t.theta2;
            if (!t.exact) out.reached = false;
        }
    }
    out.ankleError = glm::length(dhmForwardKinematics(body, out.posture).position[size_t(ankle)] - ankleTarget);
    if (out.ankleError > 1e-6) out.reached = false;
    return out;
}

} // namespace host
