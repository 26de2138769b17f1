// The level step's stance leg: each stance frame on the stance foot (heel pivot, flat, forefoot pivot; the flat
// foot's twist), the stance frames of a step and the target solved again on the frames' stance foot.
#include "walk/level_step.h"

namespace host::walkdetail {

namespace {

// The flat stance foot twists (WalkConfig::stanceFootTwist) on ground sloped less than this along the step (radians,
// 1°: a floor's unevenness, below which the ramp shift moves nothing either). On a ramp it holds its yaw: a sparse
// ramp's walk points lie 10-25 cm apart, a turned plant over none keeps the height it had, and the twist moved the
// forefoot plants up to 2 cm under the slope (the ramps preset's 1:12 ramp: the trailing toe tip 16.7 mm into it).
constexpr double TWIST_MAX_SLOPE = 0.017453292519943295;

} // namespace

// The stance leg at φ: splined DOF, the pelvis turned by the heading ramp,
// placed on the stance foot. While only the heel touches, the foot pivots
// about it and turns as the clip's does; once flat it keeps that yaw (the
// stance hip's rotation takes up the difference), so no sole point slides,
// until it rolls onto one forefoot point and pivots about that (standFlat).
DhmPose Walker::levelStanceFrame(const LevelStep& s, int frame, PlantedFoot& foot, bool& flat, DhmPosture& q) const {
    const Side stance = s.stance, sw = s.sw;
    const double phi = double(frame) * DPHI;
    q = s.qCur;
    for (int d = 3; d < DHM_DOFS; ++d)
        if (s.splined[size_t(d)])
            q[size_t(d)] = evalSpline(s.spl[size_t(d)], phi, m_ref.valueAt(stance, d, frame) + s.shift(d, phi));
    q[3] = s.h0 + s.turn * phi + q[3];
    for (int d = DHM_LEG_DOF_FIRST; d < DHM_DOFS; ++d)
        if (!isSwingIkDof(d, sw)) q[size_t(d)] = m_ref.clampToRange(d, q[size_t(d)]);
    if (!flat) {
        int anchor = HEEL;
        q[0] = q[1] = q[2] = 0;
        DhmPose p = legPose(m_body, q);
        foot = plantFoot(foot.sole, footYaw(p, stance, m_geo), HEEL, stance, m_geo, &m_query);
        planeMissingPlants(foot);
        restOnFootTracked(p, q, stance, foot, m_geo, &anchor);
        if (lowerRaisedPlants(p, stance, foot)) {
            q[0] = q[1] = q[2] = 0;
            p = legPose(m_body, q);
            restOnFootTracked(p, q, stance, foot, m_geo, &anchor);
        }
        // Flat: the ball or the toe tip has come within 2 mm of its plant, or within the contact band of the walk
        // points beneath it as the walk metrics find them (soleHeights), or mid-stance is reached. On a slope going
        // down the forefoot's plants lie under the highest walk points near them (plantFoot), and a forefoot resting
        // on those points stayed over 2 mm above its plants: the foot went on pivoting about its heel, turning by
        // the clip's 7.6° to φ 0.6, while the metrics loaded its toe tip (the heel 1.5 mm up), which slid 5.8 mm
        // (`test_walk_ramps` 1:12 down, held stance foot, stride headings, with the heel settle).
        const auto sole = solePoints(p, stance, m_geo);
        const auto over = soleHeights(p, stance);
        if (anchor != HEEL || phi >= 0.6 || sole[BALL].z - foot.sole[BALL].z < 0.002 ||
            sole[TIP].z - foot.sole[TIP].z < 0.002 || over[BALL] < TOUCH_BAND || over[TIP] < TOUCH_BAND)
            flat = true;
        return p;
    }
    return standFlat(q, stance, foot, frame, m_cfg.stanceFootTwist && std::abs(s.slope) < TWIST_MAX_SLOPE);
}

// The stance frames, and the target solved again on the stance foot as they leave it. The target posture is solved
// on the stance foot as a first pass over the stance towards the unsolved key-frame leaves it (footAtEnd, every 4
// frames once flat); the frames run towards the solved target, frame by frame. A foot that twists on the floor turns
// in each frame about the point that carries it then, so where it ends depends on every frame's turn and on the
// stance postures, and the two passes may leave it centimetres apart at φ = 1: on office-small (2 M points, corridor to
// mezzanine, a 34° turning step) the ball stood 3.4 cm from footAtEnd, the pelvis with it, the swing leg (its knee
// on its spline) could not reach the ankle's path by 7.6 mm and the heel landed 6.5 mm above its footprint. Where the
// frames' pelvis at φ = 1 differs from the target's, the target is solved again on the frames' stance foot (from the
// solved target, onto the same footprint) and the frames are placed again, twice at most; a new target that does not
// reach its footprint is not taken. The trailing foot is pinned once, on the frames taken (levelTrailingFrames): the
// stance frames and the pelvis at φ = 1 do not depend on it.
void Walker::levelResolveOnFrames(LevelStep& s, const WalkResult& out) {
    const bool twists = m_cfg.stanceFootTwist && std::abs(s.slope) < TWIST_MAX_SLOPE;
    const std::array<PlantedFoot, 2> feet{m_feet[0], m_feet[1]};
    const bool flat = m_stanceFlat;
    levelStanceFrames(s);
    constexpr double PELVIS_TOLERANCE = 1e-3; // metres; a round figure, not tuned
    for (int pass = 0; twists && s.found && pass < 2; ++pass) {
        const glm::dvec3 off = s.fw[FRAMES_PER_STEP - 1].pose.position[0] - s.poseT.position[0];
        if (glm::length(off) <= PELVIS_TOLERANCE) break;
        PlantedFoot foot = s.fw[FRAMES_PER_STEP - 1].stanceFoot;
        DhmPosture q = s.target;
        int sweeps = 0;
        const double res = solveTarget(q, s.stance, foot, s.xf, sweeps, s.minHeel);
        s.st.ccdSweeps += sweeps;
        if (res > m_cfg.maxReachError) break;
        s.footAtEnd = foot, s.target = q, s.residual = res;
        s.st.ikResidual = res;
        s.poseT = placeOnStance(m_body, s.target, s.stance, s.footAtEnd, m_geo, true);
        levelSplines(s, s.target, out);
        levelSwingPath(s, out);
        m_feet[0] = feet[0], m_feet[1] = feet[1], m_stanceFlat = flat;
        levelStanceFrames(s);
    }
    levelTrailingFrames(s);
}

// Frames: the stance leg and pelvis first, then (levelTrailingFrames) the swing ankle's path and the trailing foot
// pinned, then (levelSwingFrames) the swing leg on its path.
void Walker::levelStanceFrames(LevelStep& s) {
    PlantedFoot& stanceFoot = m_feet[s.li];
    for (int i = 1; i <= FRAMES_PER_STEP; ++i) {
        const double phi = double(i) * DPHI;
        FrameWork& w = s.fw[size_t(i - 1)];
        DhmPosture q;
        w.heading = s.h0 + s.turn * phi;
        const double yawBefore = stanceFoot.yaw;
        w.pose = levelStanceFrame(s, i, stanceFoot, m_stanceFlat, q);
        w.footTurn = wrapPi(stanceFoot.yaw - yawBefore);
        w.pivoted = !std::isnan(stanceFoot.pivotYaw);
        w.q = q;
        w.stanceFoot = stanceFoot;
        w.stanceFlat = m_stanceFlat;
    }
}

void Walker::levelTrailingFrames(LevelStep& s) {
    const Side stance = s.stance, sw = s.sw;
    PlantedFoot& trailFoot = m_feet[1 - s.li];
    const double phiTo = s.phiTo;
    auto& fw = s.fw;
    glm::dvec3 pinAtToeOff(0.0);
    std::array<double, PIN_DOFS> deltaAtToeOff{};
    for (int i = 1; i <= FRAMES_PER_STEP; ++i) {
        const double phi = double(i) * DPHI;
        FrameWork& w = fw[size_t(i - 1)];
        const DhmPosture q = w.q;
        glm::dvec3 rel;
        for (int c = 0; c < 3; ++c) rel[c] = evalSpline(s.ankleSpl[size_t(c)], phi, m_ref.relAnkleAt(stance, sw, i)[c]);
        w.path = w.pose.position[0] + rotZ(rel, w.heading);
        // Double support, until the clip's toe-off: both feet stay on their planted
        // sole points. The pelvis moves from where the trailing foot carries it (as
        // in the step before) to where the stance foot does, and both legs reach
        // their feet by IK, so that the clip's own foot slide at contact is shared
        // by the two legs instead of making a foot slide. Double support, until the
        // clip's toe-off: the trailing foot stays on its planted sole points. Its
        // leg starts from the clip's (knee and ankle from their splines, the hip
        // aiming at the path) and a weighted least-squares step over hip flexion,
        // abduction, knee and ankle brings the carrying sole point back onto its
        // plant; the correction is spread over the joints instead of falling on the
        // knee alone. After toe-off the correction fades out.
        if (phi <= phiTo) {
            DhmPosture qs = q;
            qs = dhmLegIk(m_body, qs, sw, w.path, nullptr, true).posture;
            const DhmPosture q0 = qs;
            pinLeg(qs, sw, w.pose, trailFoot);
            for (int j = 0; j < PIN_DOFS; ++j) w.delta[size_t(j)] = qs[size_t(s.pinDofs[j])] - q0[size_t(s.pinDofs[j])];
            w.q = qs;
            w.pinned = true;
            DhmPose pp = w.pose;
            updateLeg(m_body, qs, sw, pp);
            w.pin = pp.position[size_t(pt(DhmPoint::AnkleL, sw))] - w.path;
            pinAtToeOff = w.pin;
            deltaAtToeOff = w.delta;
        } else {
            const double fade = 1.0 - smoothstep((phi - phiTo) / TOE_OFF_FADE);
            w.pin = pinAtToeOff * fade;
            for (int j = 0; j < PIN_DOFS; ++j) w.delta[size_t(j)] = deltaAtToeOff[size_t(j)] * fade;
        }
    }
    // The stance foot at φ = 1 may stand a little otherwise than the target posture assumed (a foot pivoting over its
    // forefoot turns as the clip's does, which the target foresaw from frames every 4): the swing ankle's path bends by
    // the difference over the swing so that the heel lands on its footprint.
    const glm::dvec3 miss = s.poseT.position[size_t(pt(DhmPoint::AnkleL, sw))] - fw[FRAMES_PER_STEP - 1].path;
    for (int i = 1; i <= FRAMES_PER_STEP; ++i) {
        const double phi = double(i) * DPHI;
        if (phi > phiTo) fw[size_t(i - 1)].path += miss * smoothstep((phi - phiTo) / std::max(1e-3, 1.0 - phiTo));
    }
    // Before a riser the step is shortened to stop short of it; the clip's swing, made for its own stride, reaches
    // past its landing and back, and would put the toe into the riser. There the ankle goes no further forward than
    // where it lands.
    if (std::isfinite(m_levelCap)) {
        const glm::dvec3 end = fw[FRAMES_PER_STEP - 1].path, f(std::cos(s.h1), std::sin(s.h1), 0);
        for (int i = 1; i < FRAMES_PER_STEP; ++i) {
            glm::dvec3& p = fw[size_t(i - 1)].path;
            const double u = glm::dot(p - end, f);
            if (u > 0) p -= f * u;
        }
    }
}

} // namespace host::walkdetail
