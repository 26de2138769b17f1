// Forward kinematics of the DHM and the analytic helpers the retargeting and the IK share.
#include "dhm/dhm.h"

#include <algorithm>
#include <cmath>

namespace host {

glm::dquat dhmJointRotation(const DhmPosture& posture, DhmPoint joint) {
    const auto& pi = dhmPointInfo(joint);
    glm::dquat q(1, 0, 0, 0);
    for (int k = 0; k < pi.dofCount; ++k) {
        const int d = pi.firstDof + k;
        const auto& di = dhmDofInfo(d);
        if (di.isTranslation) continue;
        const double h = 0.5 * posture[size_t(d)], sn = std::sin(h);
        q = q * glm::dquat(std::cos(h), sn * di.axis.x, sn * di.axis.y, sn * di.axis.z);
    }
    return q;
}

DhmPose dhmForwardKinematics(const DhmBody& body, const DhmPosture& posture) {
    DhmPose pose;
    pose.position[0] = glm::dvec3(posture[0], posture[1], posture[2]);
    pose.rotation[0] = dhmJointRotation(posture, DhmPoint::Pelvis);
    for (int i = 1; i < DHM_POINTS; ++i) {
        const auto& pi = dhmPointInfo(DhmPoint(i));
        const int p = int(pi.parent);
        pose.position[size_t(i)] = pose.position[size_t(p)] + pose.rotation[size_t(p)] * body.offset[size_t(i)];
        pose.rotation[size_t(i)] = pi.dofCount > 0 ? pose.rotation[size_t(p)] * dhmJointRotation(posture, DhmPoint(i))
                                                   : pose.rotation[size_t(p)];
    }
    return pose;
}

void dhmJointAngles(const glm::dquat& local, DhmPoint joint, DhmPosture& posture) {
    const auto& pi = dhmPointInfo(joint);
    const int d = pi.firstDof;
    if (pi.dofCount == 0) return;
    if (joint == DhmPoint::Pelvis) {
        const glm::dvec3 a = decomposeCardan(local, dhmDofInfo(3).axis, dhmDofInfo(4).axis, dhmDofInfo(5).axis);
        posture[3] = a.x, posture[4] = a.y, posture[5] = a.z;
        return;
    }
    const glm::dvec3 a1 = dhmDofInfo(d).axis;
    if (pi.dofCount == 1) {
        const glm::dquat q = local.w < 0 ? -local : local;
        posture[size_t(d)] = 2 * std::atan2(glm::dot(glm::dvec3(q.x, q.y, q.z), a1), q.w);
        return;
    }
    const glm::dvec3 a2 = dhmDofInfo(d + 1).axis;
    if (pi.dofCount == 2) {
        // R·a2 = R(a1, θ1)·a2 because R(a2, θ2) keeps a2; then θ2 from what is left.
        const glm::dvec3 w = local * a2;
        const glm::dvec3 wp = a2 - glm::dot(a2, a1) * a1, dp = w - glm::dot(w, a1) * a1;
        const double t1 = std::atan2(glm::dot(glm::cross(wp, dp), a1), glm::dot(wp, dp));
        const glm::dquat rest = glm::conjugate(glm::angleAxis(t1, a1)) * local;
        const glm::dquat q = rest.w < 0 ? -rest : rest;
        posture[size_t(d)] = t1;
        posture[size_t(d + 1)] = 2 * std::atan2(glm::dot(glm::dvec3(q.x, q.y, q.z), a2), q.w);
        return;
    }
    const glm::dvec3 a = decomposeCardan(local, a1, a2, dhmDofInfo(d + 2).axis);
    posture[size_t(d)] = a.x, posture[size_t(d + 1)] = a.y, posture[size_t(d + 2)] = a.z;
}

TwoAxisSolution solveTwoAxis(const glm::dvec3& a1, const glm::dvec3& a2, const glm::dvec3& f, const glm::dvec3& d,
                             double hint2) {
    TwoAxisSolution s;
    // R(a1, θ1) keeps the component along a1, so R(a2, θ2)·f must already have d's: a·cosθ2 + b·sinθ2 + c0 = a1·d.
    const glm::dvec3 fPar = glm::dot(f, a2) * a2;
    const glm::dvec3 fPerp = f - fPar;
    const glm::dvec3 fCross = glm::cross(a2, f);
    const double a = glm::dot(a1, fPerp), b = glm::dot(a1, fCross), c = glm::dot(a1, d) - glm::dot(a1, fPar);
    const double r = std::hypot(a, b);
    if (r < 1e-12) {
        s.theta2 = hint2;
        s.exact = std::abs(c) < 1e-9;
    } else {
        double ratio = c / r;
        if (ratio > 1 || ratio < -1) {
            s.exact = false;
            ratio = std::clamp(ratio, -1.0, 1.0);
        }
        const double phi = std::atan2(b, a), delta = std::acos(ratio);
        const double c1 = phi + delta, c2 = phi - delta;
        auto wrap = [](double x) { return std::remainder(x, 2 * 3.14159265358979323846); };
        const double t1 = wrap(c1), t2 = wrap(c2);
        s.theta2 = std::abs(wrap(t1 - hint2)) <= std::abs(wrap(t2 - hint2)) ? t1 : t2;
    }
    const glm::dvec3 w = glm::angleAxis(s.theta2, a2) * f;
    // θ1: the signed angle about a1 from w's to d's projection on the plane normal to a1.
    const glm::dvec3 wp = w - glm::dot(w, a1) * a1, dp = d - glm::dot(d, a1) * a1;
    s.theta1 = std::atan2(glm::dot(glm::cross(wp, dp), a1), glm::dot(wp, dp));
    return s;
}

glm::dvec3 decomposeCardan(const glm::dquat& r, const glm::dvec3& a1, const glm::dvec3& a2, const glm::dvec3& a3) {
    auto axisIndex = [](const glm::dvec3& a, double& sign) {
        int k = 0;
        for (int i = 1; i < 3; ++i)
            if (std::abs(a[i]) > std::abs(a[k])) k = i;
        sign = a[k] > 0 ? 1.0 : -1.0;
        return k;
    };
    double s1, s2, s3;
    const int i = axisIndex(a1, s1), j = axisIndex(a2, s2), k = axisIndex(a3, s3);
    const glm::dmat3 m = glm::mat3_cast(r);
    auto R = [&](int row, int col) { return m[col][row]; }; // glm is column-major
    // Tait–Bryan angles of R = R_i(α)·R_j(β)·R_k(γ); e is the parity of (i, j, k).
    const double e = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
    const double beta = std::asin(std::clamp(e * R(i, k), -1.0, 1.0));
    const double alpha = std::atan2(-e * R(j, k), R(k, k));
    const double gamma = std::atan2(-e * R(i, j), R(i, i));
    return {s1 * alpha, s2 * beta, s3 * gamma};
}

} // namespace host
