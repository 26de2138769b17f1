// A7, the target posture: the key-frame posture at initial contact reaches the next footprint by CCD inverse
// kinematics on the leg DOFs, within their range of motion and with symmetric hip angles (see walk.h).
#include "walk/walker.h"

#include <algorithm>
#include <cmath>

namespace host::walkdetail {

double Walker::solveTarget(DhmPosture& q, Side stance, const PlantedFoot& foot, const glm::dvec3& xf, int& sweeps,
                           double minHeel) {
    const Side sw = other(stance);
    const DhmPosture q0 = q;
    // Regularisation keeps the solution near the key-frame: 0.1 rad away costs as
    // much as 0.3 mm of residual.
    const double lambda = 1e-5;
    // The heel's height below the footprint's, weighted by `lowWeight` (1: the plain distance).
    double lowWeight = 1.0;
    auto cost = [&](DhmPosture& x) {
        const DhmPose p = placeOnStance(m_body, x, stance, foot, m_geo, false);
        const glm::dvec3 heel = solePoints(p, sw, m_geo)[HEEL];
        glm::dvec3 e = heel - xf;
        if (e.z < 0) e.z *= lowWeight;
        double reg = 0;
        for (int d = DHM_LEG_DOF_FIRST; d < DHM_DOFS; ++d)
            reg += (x[size_t(d)] - q0[size_t(d)]) * (x[size_t(d)] - q0[size_t(d)]);
        return glm::dot(e, e) + lambda * reg;
    };
    double low = 0; // metres the heel lies below minHeel (residual's last call)
    auto residual = [&](DhmPosture& x) {
        const DhmPose p = placeOnStance(m_body, x, stance, foot, m_geo, true);
        const glm::dvec3 e = solePoints(p, sw, m_geo)[HEEL] - xf;
        low = minHeel - (xf.z + e.z);
        return glm::length(e);
    };
    struct Joint {
        int a, b;
        double sb;
    };
    // Swing side first (nearest the end effector), then the stance side; the hip
    // flexions move together with opposite signs (symmetric hip angles). Of the
    // 14 leg DOF the hip rotations are set by the feet's yaws (the stance foot
    // keeps its footprint's, the swing foot lands along the new heading) and the
    // ankle inversions and toes keep the key-frame's, so that the sole lands as
    // the clip's does; the other eight (seven joints) move.
    const Joint joints[] = {
        {dof(DhmDof::HipLFlexion, sw), dof(DhmDof::HipLFlexion, stance), -1.0},
        {dof(DhmDof::KneeLFlexion, sw), -1, 0},
        {dof(DhmDof::HipLAbduction, sw), -1, 0},
        {dof(DhmDof::HipLAbduction, stance), -1, 0},
        {dof(DhmDof::KneeLFlexion, stance), -1, 0},
        {dof(DhmDof::AnkleLDorsiflexion, stance), -1, 0},
    };
    auto setJ = [&](DhmPosture& x, const Joint& j, double base_a, double base_b, double t) {
        x[size_t(j.a)] = m_ref.clampToRange(j.a, base_a + t);
        if (j.b >= 0) x[size_t(j.b)] = m_ref.clampToRange(j.b, base_b + j.sb * t);
    };
    double res = residual(q);
    sweeps = 0;
    // Within the tolerance the heel may land on either side of the footprint; below a footprint that stands at its
    // HEEL_SINK limit (minHeel), it sinks by more than that allows (a walk's last, shortened step landed 0.8 mm below
    // its footprint, 3.3 mm under a raised walk point beside the heel, where its other steps landed 1.5 mm above).
    // Such a landing goes on with the height below the footprint weighted until the heel is no lower than
    // LOW_TOLERANCE below minHeel.
    constexpr double LOW_TOLERANCE = 1e-4;
    int it = 0;
    auto unfinished = [&] {
        return it < m_cfg.ccdIterations &&
               (res > m_cfg.ikTolerance || (lowWeight > 1.0 && low > LOW_TOLERANCE && res <= m_cfg.maxReachError));
    };
    if (!unfinished() && low > LOW_TOLERANCE && res <= m_cfg.maxReachError) lowWeight = 4.0;
    for (; unfinished(); ++it) {
        ++sweeps;
        // 40 % of each joint's best turn in the first sweeps, growing to the full turn: the change spreads over the
        // joints, and the last millimetres converge quickly.
        const double damping = std::min(1.0, 0.4 + 0.1 * it);
        // The cost at q, carried from joint to joint: a joint's turn taken leaves q at the posture its last cost was
        // evaluated at (cost depends on the leg DOFs alone, not on the root it sets), a turn not taken leaves q as it
        // was. The residual between sweeps turns the stance hip (correctStanceYaw) and may raise lowWeight, so each
        // sweep starts from the cost evaluated afresh.
        double e0 = 0;
        {
            DhmPosture x = q;
            e0 = cost(x);
        }
        for (const Joint& j : joints) {
            const double ba = q[size_t(j.a)], bb = j.b >= 0 ? q[size_t(j.b)] : 0.0;
            const double h = 0.01;
            DhmPosture x = q;
            setJ(x, j, ba, bb, -h);
            const double em = cost(x);
            setJ(x, j, ba, bb, h);
            const double ep = cost(x);
            const double den = ep - 2 * e0 + em;
            double t = den > 1e-18 ? -0.5 * h * (ep - em) / den : (ep < em ? h : -h);
            // Damped CCD: each joint takes part of its own best turn per sweep, so
            // the change spreads over the joints (hips, knees, ankle) instead of
            // falling on the first in the sweep.
            t = std::clamp(damping * t, -0.3, 0.3);
            setJ(x, j, ba, bb, t);
            double e1 = cost(x);
            if (e1 >= e0) {
                setJ(x, j, ba, bb, 0.5 * t);
                e1 = cost(x);
            }
            if (e1 < e0) q = x, e0 = e1;
        }
        res = residual(q);
        if (!unfinished() && lowWeight == 1.0 && low > LOW_TOLERANCE && res <= m_cfg.maxReachError) lowWeight = 4.0;
    }
    return res;
}

} // namespace host::walkdetail
