// The level step of the micro level (A6-A9 on one walk surface, see walk.h): locomotion vector and footprint
// search, target posture, stance and swing splines, the trailing foot pinned until toe-off, the clearance lift.
#include "walk/legs.h"
#include "walk/reference.h"
#include "walk/spline.h"
#include "walk/walker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace host::walkdetail {

namespace {

constexpr double PI = 3.14159265358979323846;
const double STANCE_KNOTS[] = {0, 0.4, 0.5, 0.6, 1};
const double SWING_KNOTS[] = {0, 0.2, 0.4, 0.6, 0.8, 0.9, 1};
constexpr int N_STANCE = 5, N_SWING = 7;
// The heel lands no higher than HEEL_RISE above the highest walk point within HEEL_RISE_RADIUS of its footprint
// (metres; in the walk metrics' band, 0.3 m below and 0.15 m above). The footprint's height is the mean of the search
// cylinder's 10 cm: on a scanned floor whose points scatter by ±5 mm the mean lay 3.6 mm above the points around the
// heel, the leg's residual added 1.6 mm, and the heel stood 5.2 mm above them from contact until the forefoot came down
// (the ramps preset, hall east to the 1:12 platform and back, level step 20, twisting stance foot, stride headings).
// The radius is the metrics' 3 cm and half a centimetre for the leg's residual: at 3 cm a heel capped 3 mm lower
// landed within 3 cm of a point 1 cm higher that lay further from its footprint, and sank 6.8 mm (the office, 8,12,0
// to 4,2,0, twisting).
constexpr double HEEL_RISE = 0.003;
constexpr double HEEL_RISE_RADIUS = 0.035;

// The flat stance foot twists (WalkConfig::stanceFootTwist) on ground sloped less than this along the step (radians,
// 1°: a floor's unevenness, below which the ramp shift moves nothing either). On a ramp it holds its yaw: a sparse
// ramp's walk points lie 10-25 cm apart, a turned plant over none keeps the height it had, and the twist moved the
// forefoot plants up to 2 cm under the slope (the ramps preset's 1:12 ramp: the trailing toe tip 16.7 mm into it).
constexpr double TWIST_MAX_SLOPE = 0.017453292519943295;
// The trailing foot's pin corrections fade out over this much phase after toe-off.
constexpr double TOE_OFF_FADE = 0.12;

// Whether a flight begins beyond a gap in the walk points at arc s0 (height z): walk points within `radius` of the
// trajectory (a sample every 10 cm from 0.2 m to 2 m on) at the terrain profile's height ± 0.25 m, where the profile
// lies over 0.25 m from z (beyond the band that Walker::walkSurfaceResumes asks in: a riser's drop or more). At 2 M
// points office-small's top landing has no walk points for about 10 cm before the flight's head; the probe's discs
// passed 4 cm from the top tread's lone point and the next tread lay 0.32 m down, and the walk down from the mezzanine
// stopped there (with the twisting stance foot, which reaches the landing's edge on other footprints).
bool flightBeyondGap(const Polyline& path, const Terrain& terrain, const WalkPointQuery& query, double s0, double z,
                     double radius, double footLength) {
    // The sole must lie on the level before the flight's first riser (flat ground is assumed under it).
    for (double s = s0; s <= s0 + footLength; s += 0.01)
        if (std::abs(terrain.heightAt(s) - z) > TerrainConfig{}.minRiser) return false;
    for (double s = s0 + 0.2; s <= std::min(path.length(), s0 + 2.0); s += 0.1) {
        const double planned = terrain.heightAt(s);
        if (std::abs(planned - z) <= 0.25) continue;
        glm::dvec3 p = path.at(s);
        p.z = planned;
        if (query.surfaceHeight(p, radius, 0.25, 0.25)) return true;
    }
    return false;
}
// Metres of arc either side of a riser where the terrain profile reads the riser's face rather than the ground
// beside it: the strip's half-length (1.5 cm), the 5-sample median (2 cm) and a sample between profile points (1 cm)
// add up to 4.5 cm.
constexpr double RISER_BLUR = 0.05;

glm::dvec3 rotZ(const glm::dvec3& v, double a) {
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

double evalSpline(const StepSpline& sp, double phi, double clipValue) {
    return sp.displacement ? clipValue + sp.s.value(phi) : sp.s.value(phi);
}

bool isSwingSplineDof(int d, Side swing) {
    return d == dof(DhmDof::HipLRotation, swing) || d == dof(DhmDof::KneeLFlexion, swing) ||
           d == dof(DhmDof::AnkleLDorsiflexion, swing) || d == dof(DhmDof::AnkleLInversion, swing) ||
           d == dof(DhmDof::ToeLExtension, swing);
}
bool isSwingIkDof(int d, Side swing) {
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
double cycleWindow(double c, double centre, double half) {
    double d = std::abs(c - centre);
    d = std::min(d, 1.0 - d); // the cycle wraps
    if (d >= half) return 0.0;
    const double w = std::cos(0.5 * PI * d / half);
    return w * w;
}
// The shift (radians) of DOF d of a leg at gait-cycle phase c (0 at its heel strike, stance to about 0.6) on a slope.
double rampShift(int d, Side leg, double c, double slopeRad) {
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

// Where no centre lets the sole rest flat, one whose sole stands level beside a hole is taken before the step's own
// on a level floor (FootprintSearchConfig::levelFallback); on a ramp, or next to one within the centres tried and a
// foot's length of arc, no sole stands level and the step's own centre stays.
bool noRampNear(const Terrain& terrain, double arc, const FootprintSearchConfig& cfg, double footLength) {
    const double reach = cfg.maxShifts * cfg.shiftStep;
    return terrain.levelWithin(arc - reach, arc + reach + footLength,
                               std::tan(TerrainConfig{}.rampSlopeDeg * M_PI / 180));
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
    double turn = wrapPi(std::atan2(v.y, v.x) - m_heading);
    turn = std::clamp(turn, -m_cfg.maxTurnPerStep, m_cfg.maxTurnPerStep);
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
        // Flat: the ball or the toe tip has come within 2 mm of the walk points
        // beneath (or mid-stance is reached).
        const auto sole = solePoints(p, stance, m_geo);
        if (anchor != HEEL || phi >= 0.6 || sole[BALL].z - foot.sole[BALL].z < 0.002 ||
            sole[TIP].z - foot.sole[TIP].z < 0.002)
            flat = true;
        return p;
    }
    return standFlat(q, stance, foot, frame, m_cfg.stanceFootTwist && std::abs(s.slope) < TWIST_MAX_SLOPE);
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

// Where the key-frame posture itself puts the swing heel (its natural
// landing, with the stance foot as it will stand): the clip's own step. The
// stride's change to the clip's moves it along v; the step width, when given,
// replaces its lateral offset.
void Walker::levelNaturalLanding(const LevelStep& s, double& along, double& side) const {
    along = s.stepLen, side = s.lateral;
    DhmPosture x = s.keyTarget;
    const DhmPose p = placeOnStance(m_body, x, s.stance, s.footAtEnd, m_geo, true);
    glm::dvec3 d = solePoints(p, s.sw, m_geo)[HEEL] - m_feet[s.li].sole[HEEL];
    d.z = 0;
    along = glm::dot(d, s.v) + 0.5 * (m_ref.stride - m_ref.ref->strideLength * m_ref.bodyScale);
    if (std::isnan(m_cfg.stepWidth)) side = glm::dot(d, s.nrm);
    if (m_cfg.exactStride) along = s.stepLen;
    if (s.last) along = std::min(along, s.stepLen);
    // Before a riser the toe stays short of it (the next step climbs or descends it); a step that turns on a landing
    // before a flight may land beside the stance heel for that (Walker::planStairStep), otherwise 5 cm at least.
    along = std::min(along, m_levelCap - m_geo.length);
    along = std::max(along, std::min(0.05, m_levelCap - m_geo.length));
}

// The swing foot lands heel first: where the target posture puts its ball or toe tip below the walk surface under it
// (a step shortened before a riser bends the swing leg's knee and hip to reach a nearer footprint, and the foot, its
// ankle at the key-frame's angle, came down toe first: Bandai's masculine walk put the ball 5-10 mm into the floor
// before the office-like flight), the swing ankle dorsiflexes by the angle that lifts it onto the surface about the
// heel, and the target is solved again with it.
void Walker::levelHeelFirst(LevelStep& s, double minHeel) {
    if (!s.found || s.residual > m_cfg.maxReachError) return;
    const int ankle = dof(DhmDof::AnkleLDorsiflexion, s.sw);
    for (int pass = 0; pass < 2; ++pass) {
        const DhmPose p = placeOnStance(m_body, s.target, s.stance, s.footAtEnd, m_geo, true);
        const auto sole = solePoints(p, s.sw, m_geo);
        double need = 0;
        for (int n : {BALL, TIP}) {
            const glm::dvec3 at(sole[size_t(n)].x, sole[size_t(n)].y, s.xf.z);
            const auto g = m_query.localSurfaceHeight(at, 0.03, 0.05, 0.05);
            const double arm = glm::length(glm::dvec2(sole[size_t(n)] - sole[HEEL]));
            if (!g || arm < 0.02) continue;
            const double depth = *g - sole[size_t(n)].z;
            if (depth > 1e-4) need = std::max(need, std::asin(std::min(1.0, depth / arm)));
        }
        if (need <= 0) return;
        DhmPosture q = s.target;
        q[size_t(ankle)] = m_ref.clampToRange(ankle, q[size_t(ankle)] + need);
        int sweeps = 0;
        const double res = solveTarget(q, s.stance, s.footAtEnd, s.xf, sweeps, minHeel);
        s.st.ccdSweeps += sweeps;
        if (res > m_cfg.maxReachError) return;
        s.target = q, s.residual = res;
    }
}

Status Walker::levelFootprint(LevelStep& s, const Polyline& path, WalkResult& out) {
    const PlantedFoot& stanceFoot = m_feet[s.li];
    WalkStep& st = s.st;
    const glm::dvec3 v = s.v, xc = s.xc;
    double along = 0, side = 0;
    levelNaturalLanding(s, along, side);
    FootprintSearchConfig footprintCfg = m_cfg.footprint;
    // The cylinder holds a walk point wherever the floor was scanned: at least three quarters of a voxel across, on a
    // coarse model (a sparse scan's voxel follows its point spacing) as on a fine one.
    footprintCfg.radius = std::max(footprintCfg.radius, 0.75 * m_query.grid().voxelSize());
    // Whether the walk surface goes on beyond a gap is asked within the metrics' 3 cm of the trajectory, or half a
    // voxel's diagonal where the walk points lie further apart (one centroid per 14 cm cell at office-small's default
    // density): a 3 cm disc every 10 cm along the path missed the top landing's few walk points and the flight's
    // treads beyond them, and the walk from the mezzanine down to room D stopped on the landing (unchanged at cells up
    // to 4.2 cm).
    const double resumeRadius = std::max(0.03, M_SQRT1_2 * m_query.grid().voxelSize());
    // Where the search found nothing, the walk surface goes on beyond the gap at the gap's height, or a flight begins
    // beyond it. (Where it found walk points off the step's own centre before a flight, they stand: reset for a flat
    // step across the gap, mezzanine to room D's step onto the top landing went 0.64 m and its first steps down
    // floated 155 mm.)
    const auto resumes = [&](const glm::dvec3& c) {
        return walkSurfaceResumes(path, c, resumeRadius) ||
               flightBeyondGap(path, m_terrain, m_query, arcOf(c), c.z, resumeRadius, m_geo.length);
    };
    const double window = TerrainConfig{}.minRiser - 0.005;
    footprintCfg.stepUp = std::min(footprintCfg.stepUp, window);
    footprintCfg.stepDown = std::min(footprintCfg.stepDown, window);
    double minHeel = -std::numeric_limits<double>::infinity(); // the lowest the heel may land (HEEL_SINK)
    for (int attempt = 0; attempt < 4; ++attempt) {
        const double len = along * (1.0 - 0.2 * attempt);
        glm::dvec3 centre = stanceFoot.sole[HEEL] + v * len + s.nrm * side;
        // The search looks at the height of the walked surface there (a ramp rises under it), in a window that
        // stops short of a stair's riser (the stair steps take those). Before a riser the height is the level room's:
        // a centre beside a sharp corner of the path projects past it (the office's top landing turns 80° 27 cm
        // before its first riser; a walker 40 cm beside the flight line searched at the first tread's height, found
        // the tread 16 cm down and could not reach it, step after step, and the walk stalled).
        double arcC = arcOf(glm::dvec3(centre.x, centre.y, stanceFoot.sole[HEEL].z));
        if (std::isfinite(m_levelCap)) arcC = std::min(arcC, arcOf(stanceFoot.sole[HEEL]) + m_levelCap);
        centre.z = m_terrain.heightAt(arcC);
        footprintCfg.levelFallback =
            m_cfg.footprint.levelFallback && noRampNear(m_terrain, arcC, footprintCfg, m_geo.length);
        s.found = m_query.searchFootprint(centre, v, m_geo.length, footprintCfg);
        // Where the search had to move off the step's own centre to find walk points at all (its cylinder holds none),
        // the centre lies in a gap, and the gap's edge is no better a place to stand: up to the search's 24 cm short of
        // the step. The shortened step moved the next stance's pelvis back over the trailing foot, which slid 37 mm
        // (office-small at 2 M points, the blind disc under scanner S7). The floor is taken to go on there, as where
        // the search finds nothing.
        if (s.found && s.found->shift != 0.0 &&
            !m_query.surfaceHeight(centre, std::max(footprintCfg.radius, GAP_RADIUS), footprintCfg.stepDown,
                                   footprintCfg.stepUp) &&
            walkSurfaceResumes(path, centre, resumeRadius))
            s.found.reset();
        if (!s.found && resumes(centre)) {
            // A gap in the scanned walk surface (floor hidden under furniture, a scan shadow) that the route
            // crosses: the floor is taken to go on at the stance foot's height.
            FootprintCandidate flat;
            flat.centroid = centre;
            s.found = flat;
            st.fallback = "no walk points in the search cylinder (a gap in the walk surface); flat ground assumed "
                          "at the stance foot's height";
        }
        if (!s.found) {
            st.fallback = "no walk points in the search cylinder; shorter step tried";
            continue;
        }
        s.xf = s.found->centroid;
        // The heel sinks no deeper than HEEL_SINK below the walk points within the walk metrics' 3 cm of it (in the
        // subset's band, its cluster gap either side of the centroid). The centroid is the mean of the whole 10 cm
        // cylinder: where the floor is uneven near the heel (by a wall, a riser) the points beside it lie above it, and
        // before the office's flight a point 4.4 mm above the floor lay 1 cm from a heel the mean put 1.8 mm below the
        // floor there. Where the mean is near the points around the heel (a floor's scan noise) the heel keeps it: put
        // on the highest point near it, the heel stood clear of the others and did not touch down.
        minHeel = -std::numeric_limits<double>::infinity();
        if (s.found->pointsInSubset > 0)
            if (const auto h = m_query.surfaceHeight(s.xf, 0.03, footprintCfg.clusterGap, footprintCfg.clusterGap)) {
                s.xf.z = std::max(s.xf.z, *h - HEEL_SINK);
                if (const auto top = m_query.surfaceHeight(s.xf, HEEL_RISE_RADIUS, 0.3, 0.15))
                    s.xf.z = std::min(s.xf.z, std::max(*top + HEEL_RISE, *h - HEEL_SINK));
                // The landing goes no lower than that below the local surface, the metrics' measure (on a level
                // floor the highest point; on a slope the plane under the heel, which the highest point 3 cm up a
                // 1:6 ramp lies 5 mm above: held up to it, the heel floated over the ramp).
                minHeel = m_query.localSurfaceHeight(s.xf, 0.03, footprintCfg.clusterGap, footprintCfg.clusterGap, *h) -
                          HEEL_SINK;
            }
        // A step longer than 1.1 leg lengths (fast adult walking reaches about 0.9)
        // counts as out of reach.
        const double reach = glm::length(glm::dvec2(s.xf - stanceFoot.sole[HEEL]));
        if (reach > 1.1 * m_body.legLength(s.sw) && attempt < 3) {
            st.fallback = "target posture unreachable (step " + std::to_string(reach) +
                          " m longer than 1.1 leg lengths); "
                          "shorter step tried";
            continue;
        }
        s.target = s.keyTarget;
        s.residual = solveTarget(s.target, s.stance, s.footAtEnd, s.xf, st.ccdSweeps, minHeel);
        if (s.residual <= m_cfg.maxReachError) break;
        st.fallback = "target posture unreachable (" + std::to_string(s.residual) + " m off); shorter step tried";
    }
    // A step the search lengthened so that the whole sole rests on one height (the last step off a ramp, moved on 12
    // cm onto the floor beyond its foot: 0.76 m on 1:6 going down) may leave the swing leg short of it, within
    // maxReachError: 14.4 mm, and the heel landed that high above its footprint. Where the footprint at the step's own
    // centre (the sole across the ramp's foot) is reached better, the step lands there (`test_walk_ramps` 1:6 down,
    // mid-step headings: float 8.6 mm without this, 4.0 mm with it).
    if (s.found && s.found->shift > 0 && s.residual > 0.005) {
        FootprintSearchConfig c0 = footprintCfg;
        c0.maxShifts = 0;
        glm::dvec3 centre = s.found->centroid - v * s.found->shift;
        centre.z = m_terrain.heightAt(arcOf(glm::dvec3(centre.x, centre.y, stanceFoot.sole[HEEL].z)));
        if (auto f0 = m_query.searchFootprint(centre, v, m_geo.length, c0)) {
            glm::dvec3 xf = f0->centroid;
            double mh = -std::numeric_limits<double>::infinity();
            if (f0->pointsInSubset > 0)
                if (const auto h = m_query.surfaceHeight(xf, 0.03, c0.clusterGap, c0.clusterGap)) {
                    xf.z = std::max(xf.z, *h - HEEL_SINK);
                    if (const auto top = m_query.surfaceHeight(xf, HEEL_RISE_RADIUS, 0.3, 0.15))
                        xf.z = std::min(xf.z, std::max(*top + HEEL_RISE, *h - HEEL_SINK));
                    mh = m_query.localSurfaceHeight(xf, 0.03, c0.clusterGap, c0.clusterGap, *h) - HEEL_SINK;
                }
            DhmPosture q = s.keyTarget;
            int sweeps = 0;
            const double res = solveTarget(q, s.stance, s.footAtEnd, xf, sweeps, mh);
            st.ccdSweeps += sweeps;
            if (res < s.residual) s.found = f0, s.xf = xf, s.target = q, s.residual = res, minHeel = mh;
        }
    }
    if (!s.found) {
        st.fallback =
            "walk stopped: no walk points ahead of (" + std::to_string(xc.x) + ", " + std::to_string(xc.y) + ")";
        m_ctx.warn("walk: " + st.fallback);
        out.metrics.fallbacks++;
        return Error::badInput("step " + std::to_string(st.index) +
                               ": the footprint search found no walk points "
                               "within " +
                               std::to_string(footprintCfg.radius) + " m of the next footprint ahead of (" +
                               std::to_string(xc.x) + ", " + std::to_string(xc.y) + ", " + std::to_string(xc.z) + ")");
    }
    if (s.residual > m_cfg.maxReachError) {
        st.fallback = "target posture unreachable after shorter steps; nearest "
                      "reachable posture used (" +
                      std::to_string(s.residual) + " m off)";
        m_ctx.warn("walk: step " + std::to_string(st.index) + ": " + st.fallback);
    }
    if (!s.found->flat && st.fallback.empty())
        st.fallback = "no footprint within reach lets the sole rest on one height; the largest subset was taken";
    if (!st.fallback.empty()) out.metrics.fallbacks++;
    levelHeelFirst(s, minHeel);
    s.minHeel = minHeel;
    st.pointsInCylinder = s.found->pointsInCylinder, st.pointsInSubset = s.found->pointsInSubset;
    st.subsets = s.found->subsets, st.searchShift = s.found->shift, st.ikResidual = s.residual;
    s.poseT = placeOnStance(m_body, s.target, s.stance, s.footAtEnd, m_geo, true);
    levelSplines(s, s.target, out);
    return Ok{};
}

void Walker::levelSwingPath(LevelStep& s, const WalkResult& out) const {
    const Side stance = s.stance, sw = s.sw;
    // A9: the swing ankle relative to the pelvis in the heading frame.
    const glm::dvec3 rel0 = rotZ(s.poseCur.position[size_t(pt(DhmPoint::AnkleL, sw))] - s.poseCur.position[0], -s.h0);
    const glm::dvec3 rel1 = rotZ(s.poseT.position[size_t(pt(DhmPoint::AnkleL, sw))] - s.poseT.position[0], -s.h1);
    const glm::dvec3 cs0 = m_ref.relAnkleSlopeAt0(stance, sw), cs1 = m_ref.relAnkleSlopeAt1(stance, sw);
    const glm::dvec3 hs0 = historyAnkleSlope(out, sw, cs0);
    for (int c = 0; c < 3; ++c) {
        auto clip = [&](double phi) { return m_ref.relAnkle(stance, sw, phi)[c]; };
        s.ankleSpl[size_t(c)] =
            makeSpline(SWING_KNOTS, N_SWING, rel0[c], hs0[c], rel1[c], cs1[c], clip, cs0[c], cs1[c], s.disp);
    }
    s.phiTo = m_ref.toeOff[s.li];
    const int pinDofs[PIN_DOFS] = {dof(DhmDof::HipLFlexion, sw),   dof(DhmDof::HipLAbduction, sw),
                                   dof(DhmDof::KneeLFlexion, sw),  dof(DhmDof::AnkleLDorsiflexion, sw),
                                   dof(DhmDof::ToeLExtension, sw), dof(DhmDof::HipLRotation, sw)};
    std::copy(pinDofs, pinDofs + PIN_DOFS, s.pinDofs);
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
// reach its footprint is not taken.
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
}

// Frames: the stance leg and pelvis first, then (levelSwingFrames) the swing leg on its path.
void Walker::levelStanceFrames(LevelStep& s) {
    const Side stance = s.stance, sw = s.sw;
    PlantedFoot& stanceFoot = m_feet[s.li];
    PlantedFoot& trailFoot = m_feet[1 - s.li];
    const double phiTo = s.phiTo;
    auto& fw = s.fw;
    glm::dvec3 pinAtToeOff(0.0);
    std::array<double, PIN_DOFS> deltaAtToeOff{};
    for (int i = 1; i <= FRAMES_PER_STEP; ++i) {
        const double phi = double(i) * DPHI;
        FrameWork& w = fw[size_t(i - 1)];
        DhmPosture q;
        w.heading = s.h0 + s.turn * phi;
        const double yawBefore = stanceFoot.yaw;
        w.pose = levelStanceFrame(s, i, stanceFoot, m_stanceFlat, q);
        w.footTurn = wrapPi(stanceFoot.yaw - yawBefore);
        w.pivoted = !std::isnan(stanceFoot.pivotYaw);
        glm::dvec3 rel;
        for (int c = 0; c < 3; ++c) rel[c] = evalSpline(s.ankleSpl[size_t(c)], phi, m_ref.relAnkleAt(stance, sw, i)[c]);
        w.path = w.pose.position[0] + rotZ(rel, w.heading);
        w.q = q;
        w.stanceFoot = stanceFoot;
        w.stanceFlat = m_stanceFlat;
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

// The swing leg after toe-off: its pin corrections (fading), the stride's knee adaptation, IK onto its path.
void Walker::levelSwingFrames(LevelStep& s) {
    const Side stance = s.stance, sw = s.sw;
    PlantedFoot& trailFoot = m_feet[1 - s.li];
    const double phiTo = s.phiTo;
    const int* pinDofs = s.pinDofs;
    const double swingLen = std::max(0.05, 1.0 - phiTo);
    s.wA = phiTo + 0.15 * swingLen, s.wB = 1.0 - 0.15 * swingLen;
    // Stride adaptation of the swing knee: its flexion above the swing's lowest
    // value grows with the stride ratio.
    const int kneeSw = dof(DhmDof::KneeLFlexion, sw);
    double kneeLow = 1e9;
    for (int i = 0; i <= 20; ++i)
        kneeLow = std::min(kneeLow, m_ref.value(stance, kneeSw, phiTo + (1 - phiTo) * i / 20.0));
    auto kneeExcursion = [&](int frame) { return std::max(0.0, m_ref.valueAt(stance, kneeSw, frame) - kneeLow); };
    const double kneeGain =
        m_cfg.speedAdaptation
            ? 0.0
            : (m_ref.scale >= 1 ? m_cfg.swingKneeGain : m_cfg.swingKneeGainShorter) * (m_ref.scale - 1.0);
    for (int i = 1; i <= FRAMES_PER_STEP; ++i) {
        const double phi = double(i) * DPHI;
        FrameWork& w = s.fw[size_t(i - 1)];
        if (w.pinned) continue;
        DhmPosture& q = w.q;
        q[size_t(pinDofs[2])] += w.delta[2] + kneeGain * kneeExcursion(i) * s.bump(phi);
        q[size_t(pinDofs[3])] += w.delta[3];
        q[size_t(pinDofs[4])] += w.delta[4];
        q[size_t(pinDofs[5])] += w.delta[5];
        q = dhmLegIk(m_body, q, sw, w.path + w.pin, nullptr, true).posture;
        // While the pin fades the foot rolls off its toe tip: a sole point that the faded correction would push
        // below its plant's height rises onto it (the toe tip sank up to 7 mm into the office floor here).
        if (phi - phiTo < TOE_OFF_FADE) {
            DhmPose p = w.pose;
            updateLeg(m_body, q, sw, p);
            const auto sp = solePoints(p, sw, m_geo);
            bool sinks = false;
            for (int n = 0; n < 3; ++n) sinks |= trailFoot.sole[size_t(n)].z - sp[size_t(n)].z > 1e-4;
            if (sinks) pinLeg(q, sw, w.pose, trailFoot, true);
        }
    }
}
// The clearance lift's per-frame state across its passes.
struct LevelClearance {
    double groundTop = 0; // metres: walk points between the two footprints lie below this
    std::array<double, FRAMES_PER_STEP> shortfall{}, liftOf{};
    std::array<int, FRAMES_PER_STEP> lowestOf{}; // the lowest swing sample of each frame
    double minClear = 1e9, lift = 0;
};

// Clearance: the swing sole keeps minClearance above the walk points in mid-swing and never sinks from toe-off
// to contact. Where it would not, the foot is lifted by the least weighted change of the swing hip's and knee's
// flexion and the stance ankle's plantarflexion (the minimum-norm step along the lowest sole point's height
// gradient), so the lift costs as little hip and knee difference to the clip as it can: the stance foot rises
// onto its forefoot (vaulting, as people with little swing clearance do), the swing hip takes most of the rest
// in late swing, where the leg reaches forward, the knee in mid-swing, where it hangs. The lift profile is
// smooth: each frame's shortfall spreads over ±12 frames (a cos² window) and eases in after toe-off and out
// before contact. (Lifting the swing knee alone bent it up to 20° off the clip on clips whose own foot passes
// within a few millimetres of the floor.) Next to a riser (the last step before a flight, the first after one) the
// swing leg's share lifts the foot straight up over its path instead (liftFrame), so that it neither reaches over the
// riser ahead nor back over the one behind.
void Walker::levelClearance(LevelStep& s) {
    const PlantedFoot& stanceFoot = m_feet[s.li];
    const PlantedFoot& trailFoot = m_feet[1 - s.li];
    LevelClearance c;
    c.groundTop = std::max({stanceFoot.sole[HEEL].z, trailFoot.sole[TIP].z, s.xf.z}) + 0.06;
    {
        // Within 0.35 m of a riser along the path (the foot's length beyond its sole points, and then some): the
        // last step before a flight, the first after one.
        const auto landing = solePoints(s.poseT, s.sw, m_geo);
        for (size_t i = 0; i + 1 < m_terrain.segments.size() && !s.holdAnkle; ++i) {
            if (m_terrain.riserAfter[i] == 0.0) continue;
            const double at = m_terrain.segments[i].s1;
            for (int k = 0; k < 3 && !s.holdAnkle; ++k)
                s.holdAnkle = std::abs(arcOf(trailFoot.sole[size_t(k)]) - at) < 0.35 ||
                              std::abs(arcOf(landing[size_t(k)]) - at) < 0.35;
        }
    }
    constexpr int PASSES = 10; // the last one only measures
    for (int pass = 0; pass < PASSES; ++pass) {
        const bool any = measureShortfall(s, c);
        if (!any || pass + 1 == PASSES) break;
        liftSwing(s, c);
    }
    // The next step's trailing foot is the stance foot as the last frame stood on it (the vault re-places the
    // frames on their own copies: the first placement's plants put the ball 1.3 mm from where it had touched).
    m_feet[s.li] = s.fw[FRAMES_PER_STEP - 1].stanceFoot;
    s.st.clearanceLift = c.lift;
    s.st.toeOffPhase = s.phiTo;
    s.st.minClearance = c.minClear;
}

// The lowest swing sole point of each frame and its shortfall; whether any frame falls short.
bool Walker::measureShortfall(const LevelStep& s, LevelClearance& c) const {
    bool any = false;
    c.minClear = 1e9;
    for (int i = 1; i <= FRAMES_PER_STEP; ++i) {
        const double phi = double(i) * DPHI;
        const FrameWork& w = s.fw[size_t(i - 1)];
        c.shortfall[size_t(i - 1)] = 0;
        if (w.pinned) continue;
        const bool mid = phi >= s.wA && phi <= s.wB;
        if (!mid && (phi <= s.phiTo + 0.02 || phi >= 0.98)) continue;
        const double want = mid ? m_cfg.minClearance : 0.0;
        DhmPose p = w.pose;
        updateLeg(m_body, w.q, s.sw, p);
        const auto samples = swingSamples(p, s.sw);
        double lowest = 1e9;
        for (int n = 0; n < int(samples.size()); ++n) {
            const glm::dvec3& sp = samples[size_t(n)];
            // Walk points between the two footprints lie at most a threshold's height above both; a sole point
            // well above that needs no look-up.
            double h = sp.z - c.groundTop;
            if (sp.z <= c.groundTop + want) {
                // Only walk points up to groundTop count: higher ones belong to the next riser, which the level
                // step's footprint stays short of (its toe 3 cm before it), not to the floor this foot swings over.
                const auto g = ground(sp, 0.3, std::clamp(c.groundTop - sp.z, 0.0, 0.15));
                if (!g) continue;
                h = sp.z - *g;
            }
            // Next to a riser a sole point may reach past it: under the tread beyond, it is inside the step. (A
            // clip whose toe swings forward past where it lands and rises toe up, Bandai's masculine walk, put
            // the toe tip 5.5 cm inside the office's first step, over walk points the floor's look-up leaves out.)
            if (s.holdAnkle)
                if (const auto t = ground(sp, 0.0, 0.25); t && *t > c.groundTop) h = std::min(h, sp.z - *t);
            if (h < lowest) lowest = h, c.lowestOf[size_t(i - 1)] = n;
        }
        if (lowest > 1e8) continue;
        if (mid) c.minClear = std::min(c.minClear, lowest);
        if (lowest < want) {
            c.shortfall[size_t(i - 1)] = want - lowest + 0.0005;
            any = true;
        }
    }
    return any;
}

// The smooth lift that covers every shortfall, and the joint step that gives it. The stance foot's state
// runs through the frames in order: once a frame has vaulted, the later ones stand on the foot as the
// vaulted frames left it (a vault can bring the toe tip down where the first placement did not).
void Walker::liftSwing(LevelStep& s, LevelClearance& c) const {
    constexpr int SPREAD = 12;
    PlantedFoot running = s.fw[0].stanceFoot;
    bool vaultedBefore = false;
    double prevVault = 0;
    for (int i = 1; i <= FRAMES_PER_STEP; ++i) {
        FrameWork& w = s.fw[size_t(i - 1)];
        if (w.pinned) {
            running = w.stanceFoot;
            continue;
        }
        PlantedFoot foot = w.stanceFoot;
        if (vaultedBefore) {
            for (int n = 0; n < 3; ++n) {
                foot.touched[size_t(n)] = running.touched[size_t(n)];
                if (running.touched[size_t(n)]) foot.sole[size_t(n)] = running.sole[size_t(n)];
            }
            foot.carrier = running.carrier;
            // A flat foot's yaw runs through the re-placed frames as its plants do: the frame before's as
            // re-placed, turned by what the first placement turned it in this frame (a pivot over the forefoot).
            if (w.stanceFlat) foot.yaw = running.yaw + w.footTurn;
        }
        double e = 0;
        const double bi = s.bump(double(i) * DPHI);
        for (int j = std::max(1, i - SPREAD); j <= std::min(FRAMES_PER_STEP, i + SPREAD); ++j) {
            if (c.shortfall[size_t(j - 1)] <= 0) continue;
            const double cw = std::cos(0.5 * PI * double(j - i) / double(SPREAD + 1));
            // A frame's shortfall over its own lift weight spreads to its neighbours by theirs. Next to a riser the
            // spread lifts no frame by more than the shortfall itself: a heel 5 mm under the floor just before
            // contact, where the weight is small, lifted the frames 10 cm before it by 4.7 cm. (On open floor
            // the level walks keep the lift they were validated with.)
            const double bj = std::max(0.05, s.bump(double(j) * DPHI));
            e = std::max(e, c.shortfall[size_t(j - 1)] * cw * cw * (s.holdAnkle ? std::min(1.0, bi / bj) : bi / bj));
        }
        double by = 0;
        if (e > 0) {
            c.liftOf[size_t(i - 1)] += e;
            c.lift = std::max(c.lift, c.liftOf[size_t(i - 1)]);
            by = liftFrame(s, i, foot, size_t(c.lowestOf[size_t(i - 1)]), e, prevVault);
        }
        if (by > 0 || vaultedBefore) {
            // The body rises on the stance leg (or stands on the foot as the vault left it): re-place it, the
            // swing leg's joints kept.
            const int ankleSt = dof(DhmDof::AnkleLDorsiflexion, s.stance);
            w.vault += by;
            DhmPosture x = w.q;
            x[size_t(ankleSt)] = m_ref.clampToRange(ankleSt, x[size_t(ankleSt)] - by);
            DhmPose moved;
            if (!std::isnan(foot.twistTo)) {
                // A foot that twisted in this frame twists again from the frame before as re-placed, about the point
                // that carries it on the vaulted body (stanceFootTwist): the vault may hand the load to another.
                PlantedFoot before = foot;
                before.sole = running.sole, before.touched = running.touched, before.carrier = running.carrier;
                before.yaw = running.yaw, before.twistedAbout = running.twistedAbout;
                moved = twistStanceFoot(x, s.stance, before, foot.twistTo);
                foot = before;
            } else {
                const PlantedFoot unmoved = foot;
                const DhmPosture x0 = x;
                moved = standOnFoot(m_body, x, s.stance, foot, m_geo, w.stanceFlat);
                // The first placement's pivot turned the foot about its one forefoot point on the ground; on the
                // vaulted body the heel or the other forefoot point may be on the ground too, and turning the foot
                // there drags it: the turn swings that point off its plant, and once it is the deepest the foot
                // jumps back onto it (the office's held stance foot slid its ball 1.6 mm so). The foot holds the
                // frame before's yaw then.
                if (vaultedBefore && w.pivoted && w.footTurn != 0 && !pivotsOnForefoot(moved, s.stance, foot)) {
                    foot = unmoved;
                    foot.yaw = running.yaw;
                    foot.pivotYaw = foot.pivotClipYaw = std::numeric_limits<double>::quiet_NaN();
                    x = x0;
                    moved = standOnFoot(m_body, x, s.stance, foot, m_geo, true);
                }
            }
            w.stanceFoot = foot;
            w.path += glm::dvec3(x[0] - w.q[0], x[1] - w.q[1], x[2] - w.q[2]);
            w.q = x;
            w.pose = moved;
        }
        vaultedBefore = vaultedBefore || w.vault > 0;
        prevVault = w.vault;
        running = foot;
    }
}

// One frame's minimum-norm joint step that raises its lowest swing sole point `low` by e: the swing hip's and
// knee's flexion change in the frame's posture; returns the stance ankle's share (radians of vault) for the caller to
// apply.
double Walker::liftFrame(LevelStep& s, int frame, const PlantedFoot& foot, size_t low, double e,
                         double prevVault) const {
    FrameWork& w = s.fw[size_t(frame - 1)];
    // The vault's weight in the minimum-norm step: a degree of stance-ankle plantarflexion costs 1/4 of a degree of
    // hip or knee flexion (the ankles are not among the joints whose fidelity to the clip matters most).
    constexpr double VAULT_WEIGHT = 16.0, MAX_VAULT = 0.15, MAX_VAULT_RATE = 0.01;
    const Side stance = s.stance, sw = s.sw;
    const int jd[2] = {s.pinDofs[0], s.pinDofs[2]};
    DhmPose p = w.pose;
    updateLeg(m_body, w.q, sw, p);
    const double z0 = swingSamples(p, sw)[low].z;
    // Gradients of the lowest sole point's height: swing hip and knee flexion, and the stance ankle's
    // plantarflexion, which raises the body over the stance forefoot (vaulting).
    double grad[3], along[2], up[2];
    const double h = 1e-3;
    const glm::dvec3 f(std::cos(w.heading), std::sin(w.heading), 0);
    const size_t ankle = size_t(pt(DhmPoint::AnkleL, sw));
    const glm::dvec3 a0 = p.position[ankle];
    for (int j = 0; j < 2; ++j) {
        DhmPosture x = w.q;
        x[size_t(jd[j])] += h;
        updateLeg(m_body, x, sw, p);
        grad[j] = (swingSamples(p, sw)[low].z - z0) / h;
        along[j] = glm::dot(p.position[ankle] - a0, f) / h;
        up[j] = (p.position[ankle].z - a0.z) / h;
    }
    // The vault only once the stance heel has lifted off by itself (fully from 5 mm up), by 0.01 rad a
    // frame more than the frame before and to 0.15 rad at most: its share grows continuously from zero
    // instead of the body jumping onto the forefoot. The body stands on its forefoot then:
    // plantarflexion turns the foot toe-down about the ankle and the body rises by the carrying point's
    // lever in front of the ankle.
    const auto soleSt = solePoints(w.pose, stance, m_geo);
    const double heelUp = soleSt[HEEL].z - foot.sole[HEEL].z;
    const double vaultRoom = std::max(0.0, std::min(MAX_VAULT, prevVault + MAX_VAULT_RATE) - w.vault);
    const int carrier = soleSt[BALL].z - foot.sole[BALL].z <= soleSt[TIP].z - foot.sole[TIP].z ? BALL : TIP;
    grad[2] = glm::length(glm::dvec2(soleSt[size_t(carrier)] - w.pose.position[size_t(pt(DhmPoint::AnkleL, stance))]));
    // A room of less than MIN_VAULT_ROOM is none: the vault's full weight would take nearly all of the step and give
    // none of the rise (such a room is left where the frame before vaulted a few microradians more in a later pass;
    // with the stance foot twisting, HC040A's first step then kept 8.8 mm of the 11 mm clearance after all passes).
    constexpr double MIN_VAULT_ROOM = 1e-4;
    const double wt[3] = {1.0, 1.0,
                          VAULT_WEIGHT * smoothstep(heelUp / 0.005) * (vaultRoom > MIN_VAULT_ROOM ? 1.0 : 0.0)};
    const double g2 = wt[0] * grad[0] * grad[0] + wt[1] * grad[1] * grad[1] + wt[2] * grad[2] * grad[2];
    if (g2 < 1e-6) return 0;
    double d[2] = {wt[0] * grad[0] * e / g2, wt[1] * grad[1] * e / g2};
    if (s.holdAnkle) {
        // Next to a riser the swing leg's share of the rise lifts the foot straight up: hip and knee flexion raise the
        // ankle by it while the ankle keeps its place along the heading (the 2 × 2 step), and the ankle's
        // dorsiflexion keeps the foot's pitch (to first order), so that every sole point rises with the ankle. The
        // minimum-norm step carries the foot forward with the hip's share in late swing, where the leg reaches
        // forward: before the office's first riser 22 cm past the landing, the toe over the riser and 11 cm under
        // its tread's top; and back with the knee's after toe-off, the heel over the riser behind. Where the two
        // joints cannot hold the ankle (the knee near full extension) the minimum-norm step stays.
        const double legShare = (wt[0] * grad[0] * grad[0] + wt[1] * grad[1] * grad[1]) * e / g2;
        const double det = up[0] * along[1] - up[1] * along[0];
        if (std::abs(det) > 0.05 * (std::hypot(up[0], up[1]) * std::hypot(along[0], along[1]) + 1e-9))
            d[0] = legShare * along[1] / det, d[1] = -legShare * along[0] / det;
        auto pitchOf = [&](const DhmPosture& x) {
            updateLeg(m_body, x, sw, p);
            const auto so = solePoints(p, sw, m_geo);
            return std::atan2(so[TIP].z - so[HEEL].z, glm::length(glm::dvec2(so[TIP] - so[HEEL])));
        };
        const int ank = s.pinDofs[3];
        const double pitch0 = pitchOf(w.q);
        for (int j = 0; j < 2; ++j) w.q[size_t(jd[j])] = m_ref.clampToRange(jd[j], w.q[size_t(jd[j])] + d[j]);
        const double pitch1 = pitchOf(w.q);
        DhmPosture x = w.q;
        x[size_t(ank)] += h;
        const double dp = (pitchOf(x) - pitch1) / h;
        if (std::abs(dp) > 0.1) w.q[size_t(ank)] = m_ref.clampToRange(ank, w.q[size_t(ank)] - (pitch1 - pitch0) / dp);
    } else {
        for (int j = 0; j < 2; ++j) w.q[size_t(jd[j])] = m_ref.clampToRange(jd[j], w.q[size_t(jd[j])] + d[j]);
    }
    return std::min(vaultRoom, wt[2] * grad[2] * e / g2);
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
