// The level step of the micro level (A6-A9 on one walk surface, see walk.h): its stages in order, the locomotion
// vector (A6), the target posture (A7), the splines towards it (A8) and the commit. The footprint search lies in
// level_footprint.cpp, the stance frames in level_stance.cpp, the swing and its clearance lift in level_swing.cpp.
#include "walk/level_step.h"

namespace host::walkdetail {

namespace {

// Metres of arc either side of a riser where the terrain profile reads the riser's face rather than the ground
// beside it: the strip's half-length (1.5 cm), the 5-sample median (2 cm) and a sample between profile points (1 cm)
// add up to 4.5 cm.
constexpr double RISER_BLUR = 0.05;

bool isSwingSplineDof(int d, Side swing) {
    return d == dof(DhmDof::HipLRotation, swing) || d == dof(DhmDof::KneeLFlexion, swing) ||
           d == dof(DhmDof::AnkleLDorsiflexion, swing) || d == dof(DhmDof::AnkleLInversion, swing) ||
           d == dof(DhmDof::ToeLExtension, swing);
}

} // namespace

double Walker::historySlope(const WalkResult& out, int d, double fallback) const {
    const auto& fr = out.motion.frames;
    const int n = int(std::min<size_t>(HISTORY, fr.size()));
    if (n < 4) return fallback;
    double y[HISTORY];
    const size_t first = fr.size() - size_t(n);
    for (int i = 0; i < n; ++i) {
        const size_t f = first + size_t(i);
        double v = fr[f][size_t(d)];
        if (d == int(DhmDof::PelvisRotation)) v = wrapPi(v - out.headingOfFrame[f]);
        y[i] = v;
    }
    for (int i = 1; i < n; ++i) y[i] = y[i - 1] + wrapPi(y[i] - y[i - 1]);
    return cubicFitSlopeAtEnd(y, n, DPHI);
}

glm::dvec3 Walker::historyAnkleSlope(const WalkResult& out, Side side, const glm::dvec3& fallback) const {
    const auto& fr = out.motion.frames;
    const int n = int(std::min<size_t>(HISTORY, fr.size()));
    if (n < 4) return fallback;
    double y[3][HISTORY];
    const size_t first = fr.size() - size_t(n);
    for (int i = 0; i < n; ++i) {
        const size_t f = first + size_t(i);
        const DhmPose p = legPose(m_body, fr[f]);
        const glm::dvec3 r =
            rotZ(p.position[size_t(pt(DhmPoint::AnkleL, side))] - p.position[0], -out.headingOfFrame[f]);
        for (int c = 0; c < 3; ++c) y[c][i] = r[c];
    }
    return {cubicFitSlopeAtEnd(y[0], n, DPHI), cubicFitSlopeAtEnd(y[1], n, DPHI), cubicFitSlopeAtEnd(y[2], n, DPHI)};
}

Result<bool> Walker::levelStep(const Polyline& path, const Polyline& goals, WalkResult& out) {
    const double t0 = threadCpuSeconds();
    LevelStep s;
    if (!levelLocomotion(s, path, goals, out)) return false; // the goal is reached or nothing lies ahead
    levelTargetPosture(s, out);
    WS_TRY(levelFootprint(s, path, out));
    levelSwingPath(s, out);
    levelResolveOnFrames(s, out);
    levelSwingFrames(s);
    levelClearance(s);
    return levelCommit(s, out, t0);
}

bool Walker::levelLocomotion(LevelStep& s, const Polyline& path, const Polyline& goals, const WalkResult& out) const {
    s.stance = m_stance, s.sw = other(s.stance);
    s.li = s.stance == Side::Left ? 0 : 1;
    const PlantedFoot& stanceFoot = m_feet[s.li];
    s.qCur = out.motion.frames.back();
    s.poseCur = legPose(m_body, s.qCur);
    s.xc = s.poseCur.position[0];
    const glm::dvec3 xc = s.xc;
    WalkStep& st = s.st;
    st.index = int(out.steps.size());
    st.leading = s.stance;
    st.startFrame = out.motion.frames.size() - 1;

    // A6: sub-goal and locomotion vector. `goals` holds the trajectory resampled
    // at half the stride.
    s.arc = arcOf(glm::dvec3(xc.x, xc.y, stanceFoot.sole[HEEL].z));
    const double arc = s.arc;
    const double stopAt = m_cfg.goalTolerance > 0 ? m_cfg.goalTolerance : 0.5 * 0.5 * m_ref.stride;
    if (goals.length() - arc < stopAt) return false;
    size_t k = size_t(std::upper_bound(goals.arc.begin(), goals.arc.end(), arc) - goals.arc.begin());
    k = k == 0 ? 0 : k - 1;
    const glm::dvec3 xt = goals.p[std::min(k + 2, goals.p.size() - 1)];
    glm::dvec3 v(xt.x - xc.x, xt.y - xc.y, 0);
    if (glm::length(v) < 1e-6) return false;
    // The heading follows the path: the direction of its chord from the point abreast of the pelvis to the sub-goal,
    // turned towards the path by a share of the pelvis's lateral offset from it (WalkConfig::headingLateralGain).
    // Aiming the pelvis itself at the sub-goal (the full offset) took up the pelvis's offset after the start and its
    // sway as heading, 4.4° off a straight path, and swung 10° past a (rounded) 90° corner before coming back; half
    // the offset keeps within 2.3° and 1.2° there and the pelvis within 5 cm of the path (validate keeps 1: half cost
    // its walks 0.07° of hip RMS).
    {
        const glm::dvec3 p = path.at(arc);
        glm::dvec3 chord(xt.x - p.x, xt.y - p.y, 0);
        const double L = glm::length(chord);
        if (L > 1e-6) {
            chord /= L;
            const glm::dvec3 off(xc.x - p.x, xc.y - p.y, 0);
            const double lateral = chord.x * off.y - chord.y * off.x; // + left of the path
            const double h = std::atan2(chord.y, chord.x) - std::atan2(m_cfg.headingLateralGain * lateral, L);
            v = glm::dvec3(std::cos(h), std::sin(h), 0);
        }
    }
    v = glm::normalize(v);
    const double desired = wrapPi(std::atan2(v.y, v.x) - m_heading);
    double turn = std::clamp(desired, -m_cfg.maxTurnPerStep, m_cfg.maxTurnPerStep);
    s.h0 = m_heading, s.h1 = m_heading + turn;
    v = glm::dvec3(std::cos(s.h1), std::sin(s.h1), 0);
    st.locomotion = v, st.subGoal = xt, st.turn = turn;
    s.v = v, s.turn = turn;

    // Footprint search: half a stride along v from the stance heel, the step
    // width to the swing side; near the goal the step shortens so that the walk
    // ends there.
    s.nrm = glm::dvec3(-v.y, v.x, 0);
    s.lateral = (s.sw == Side::Left ? 1.0 : -1.0) * m_ref.stepWidth;
    double stepLen = 0.5 * m_ref.stride;
    const double remaining = path.length() - arc;
    bool last = false;
    if (remaining < 1.5 * stepLen) stepLen = std::max(0.3 * stepLen, std::min(stepLen, remaining)), last = true;
    st.last = last;
    s.stepLen = stepLen, s.last = last;
    {
        // The ground's slope under the step, from the terrain profile between the stance heel and the next toe; none
        // across a riser (the stair steps take those) and at most 15°. Within RISER_BLUR of a riser the profile
        // reads its face (the strip's length and the median filter; the riser's place, the middle of its plateau of
        // differences, lies up to 2 cm past the jump), so the slope is read only on the segment's part clear of it:
        // at office-small's foot of the flight (2 M points) the toe's arc fell 1 mm short of the first riser's,
        // the profile there stood 15 cm up, and the "9.6° ramp" of the last level step shifted its key-frame's hip
        // and knee by that much; the swing heel could not reach its footprint by 6.2 mm, landed 7.6 mm above the
        // floor, and the first stair step stood on it.
        const double a0 = arcOf(stanceFoot.sole[HEEL]), a1 = a0 + stepLen + m_geo.length;
        const int seg = m_terrain.segmentAt(a0);
        if (seg == m_terrain.segmentAt(a1) && a1 > a0) {
            const GroundSegment& g = m_terrain.segments[size_t(seg)];
            double b0 = a0, b1 = a1;
            if (seg > 0 && m_terrain.riserAfter[size_t(seg - 1)] != 0.0) b0 = std::max(b0, g.s0 + RISER_BLUR);
            if (m_terrain.riserAfter[size_t(seg)] != 0.0) b1 = std::min(b1, g.s1 - RISER_BLUR);
            // Over less than a sole's length the profile's few samples tell a floor's unevenness, not a slope.
            if (b1 - b0 >= m_geo.length)
                s.slope = std::clamp(std::atan2(m_terrain.heightAt(b1) - m_terrain.heightAt(b0), b1 - b0), -0.26, 0.26);
        }
    }
    // A turn sharper than a step may take (the heading wanted lies more than maxTurnPerStep off): the step turns by
    // the most it may and goes on along v by that share of its length at most, as a person's steps shorten in a tight
    // turn, so that the body turns near the corner instead of carrying on past it. The sub-goals round every corner
    // the route leaves room to cut (walkableGoals) to turns within the limit; this takes the corners it leaves none
    // (its clearance all promised, as beside a wall's corner). At full length the three 34° steps of a 90° corner
    // with no room carried the pelvis 0.45 m past it, and it came back to the path at an angle, 6.8° off 3 m on; with
    // the shorter steps 0.32 m and 3.7°. Not where the ground rises along the step by more than a ramp step's slope
    // (TerrainConfig::rampSlopeDeg), nor before a ramp within its reach: shortened there, the turning steps onto the
    // foot of the ramps preset's 1:12 ramp (the hall's corner at its foot, going up) put a toe 17 mm into the ramp.
    // Off a ramp's foot onto the level they keep within the walks' bounds (the same corner coming down, the stance
    // heel on the ramp's last centimetres: 2.0° down). Nor before a riser within the step's reach (m_levelCap): there
    // the stair planner turns the walker on the landing (Walker::planStairStep); with shortened turning steps before
    // office-small's flights the walk from room D to the mezzanine sank 5.01 mm (2.69 mm without; 2 M points) and the
    // walk from the mezzanine to the corridor passed a nosing 19.86 mm over it (3 M points; bounds 5 and 20 mm).
    if (std::abs(desired) > m_cfg.maxTurnPerStep && s.slope <= TerrainConfig{}.rampSlopeDeg * PI / 180 &&
        !std::isfinite(m_levelCap)) {
        const double a0 = arcOf(stanceFoot.sole[HEEL]);
        if (m_terrain.levelWithin(a0, a0 + stepLen + m_geo.length, std::tan(TerrainConfig{}.rampSlopeDeg * PI / 180)))
            s.cornerLen = stepLen * m_cfg.maxTurnPerStep / std::abs(desired);
    }
    // A8 splines per DOF (stance leg, pelvis orientation, upper body on the
    // stance knots; swing-foot DOF on the swing knots), towards a target posture.
    // The pelvis's rotation is splined relative to the heading.
    s.disp = m_cfg.interpolation == WalkInterpolation::Displacement;
    return true;
}

void Walker::levelSplines(LevelStep& s, const DhmPosture& target, const WalkResult& out) const {
    for (int d = 3; d < DHM_DOFS; ++d) {
        if (isSwingIkDof(d, s.sw)) continue;
        const bool swingKnots = isSwingSplineDof(d, s.sw);
        auto clip = [&](double phi) { return m_ref.value(s.stance, d, phi) + s.shift(d, phi); };
        double v0 = s.qCur[size_t(d)], v1 = target[size_t(d)];
        if (d == 3) v0 = wrapPi(v0 - s.h0), v1 = wrapPi(v1 - s.h1);
        const double c0 = m_ref.slopeAt0(s.stance, d), c1 = m_ref.slopeAt1(s.stance, d);
        // The first level step after a flight starts from the clip's own slopes: the stair gait's joint velocities at
        // its landing (the knee and ankle taking up the drop, or the lift onto the top) are not the level clip's, and
        // carried into the displacement splines they rolled the stance foot onto its toe tip at once. At the foot of
        // office-small's flight (3 M points) its heel rose 18 cm within 20 frames, the body fell onto the swing leg and
        // the swing heel went 7 cm into the bottom tread; on the synthetic flight the heel rose 7 cm through loading
        // response, 3.5 cm from the clip's slopes. Off the top of an ascent the history's slopes rose it 1.7 cm with
        // the steps' headings at mid-step, but 4.9 cm with the headings over their strides (GaitConfig::strideHeading);
        // from the clip's slopes 3.4 cm either way.
        const StepMode last = out.steps.empty() ? StepMode::Level : out.steps.back().mode;
        const bool afterStairs = last == StepMode::StairsDown || last == StepMode::StairsUp;
        const double s0 = afterStairs ? c0 : historySlope(out, d, c0);
        s.spl[size_t(d)] = swingKnots ? makeSpline(SWING_KNOTS, N_SWING, v0, s0, v1, c1, clip, c0, c1, s.disp)
                                      : makeSpline(STANCE_KNOTS, N_STANCE, v0, s0, v1, c1, clip, c0, c1, s.disp);
        s.splined[size_t(d)] = true;
    }
}

void Walker::levelTargetPosture(LevelStep& s, const WalkResult& out) const {
    // A7: the key-frame at contact of the swing foot with the pelvis turned to
    // the new heading; its stance foot as it will stand at φ = 1 (a first pass
    // over the stance towards the unsolved key-frame gives the foot's yaw).
    DhmPosture target = m_ref.postureAtPhase(s.sw, 0.0);
    {
        const DhmPosture clip1 = m_ref.postureAtPhase(s.stance, 1.0);
        for (int d = 3; d < DHM_LEG_DOF_FIRST; ++d) target[size_t(d)] = clip1[size_t(d)];
        target[3] = s.h1 + clip1[3];
    }
    // In the range the frames clamp to, so that the frames reach the posture the CCD solved (a key-frame beyond
    // it would land the swing heel off its footprint, and the heel would float through the next stance).
    for (int d = DHM_LEG_DOF_FIRST; d < DHM_DOFS; ++d)
        target[size_t(d)] = m_ref.clampToRange(d, target[size_t(d)] + s.shift(d, 1.0));
    s.target = target;
    s.keyTarget = target;
    s.footAtEnd = m_feet[s.li];
    levelSplines(s, target, out);
    bool flat = m_stanceFlat;
    DhmPosture q;
    // Frame by frame until the foot is flat, then on to φ = 1 in steps of 4 frames: the foot may pivot over its
    // forefoot before the swing foot lands.
    for (int i = 1; i <= FRAMES_PER_STEP;) {
        levelStanceFrame(s, i, s.footAtEnd, flat, q);
        i = !flat || i == FRAMES_PER_STEP ? i + 1 : std::min(i + 4, FRAMES_PER_STEP);
    }
}

// The frames join the walk and the swing foot lands: it becomes the stance foot, planted around its heel.
bool Walker::levelCommit(LevelStep& s, WalkResult& out, double t0) {
    const Side sw = s.sw;
    const PlantedFoot& stanceFoot = m_feet[s.li];
    PlantedFoot& trailFoot = m_feet[1 - s.li];
    WalkStep& st = s.st;
    for (int i = 1; i <= FRAMES_PER_STEP; ++i) {
        out.motion.frames.push_back(s.fw[size_t(i - 1)].q);
        out.stepOfFrame.push_back(st.index);
        out.phaseOfFrame.push_back(double(i) * DPHI);
        out.headingOfFrame.push_back(s.fw[size_t(i - 1)].heading);
    }
    // The first frame of the step (φ = 0) belongs to it too.
    out.stepOfFrame[st.startFrame] = st.index;
    out.phaseOfFrame[st.startFrame] = 0.0;
    st.endFrame = out.motion.frames.size() - 1;

    const DhmPose poseEnd = legPose(m_body, out.motion.frames.back());
    const auto sole = solePoints(poseEnd, sw, m_geo);
    trailFoot = plantFoot(sole, footYaw(poseEnd, sw, m_geo), HEEL, sw, m_geo, &m_query);
    Footprint fp;
    fp.side = sw;
    fp.step = st.index;
    fp.frame = st.endFrame;
    fp.heel = trailFoot.sole[HEEL];
    fp.yaw = trailFoot.yaw;
    fp.searched = s.xf;
    out.footprints.push_back(fp);
    st.length = glm::dot(glm::dvec3(fp.heel - stanceFoot.sole[HEEL]) * glm::dvec3(1, 1, 0), s.v);
    {
        // Level or ramp: the ground's slope between the two heels, along the step.
        const double rise = fp.heel.z - stanceFoot.sole[HEEL].z;
        st.slopeDeg = st.length > 0.05 ? std::atan2(rise, st.length) * 180.0 / PI : 0.0;
        const double rampDeg = TerrainConfig{}.rampSlopeDeg;
        st.mode = st.slopeDeg > rampDeg    ? StepMode::RampUp
                  : st.slopeDeg < -rampDeg ? StepMode::RampDown
                                           : StepMode::Level;
    }
    m_heading = s.h1;
    m_stance = sw;
    m_stanceFlat = false;
    st.computeSeconds = threadCpuSeconds() - t0;
    out.steps.push_back(st);
    return !s.last;
}
} // namespace host::walkdetail
