// The stair gait mode of the micro level: one step from one tread to the next (see walk.h, "Stairs"). This part
// runs the step's stages in order and holds its target posture (A7) and its commit; the stance leg's solves lie in
// stair_stance.cpp, the stance frames and the trailing foot in stair_trailing.cpp, the swing in stair_swing.cpp.
#include "walk/stair_step.h"
#include "walk/terrain.h"
#include "walk/walker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace host::walkdetail {

namespace {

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

// Whether the terrain profile has a foot's sole point at `s` metres along the path on the level segment `i` the
// stance foot's pivot stands on, at the plant's height z: a level (a landing, a floor: longer than the foot and 25 cm,
// sloped less than a ramp step, TerrainConfig::rampSlopeDeg), its height there within the rest test's 2 cm of z, the
// point at least the rest test's 3 cm short of each riser that bounds the segment (nearer a riser, a point with no
// walk point within 3 cm may lie over the nosing: the walk points tell).
bool onLevelOfPivot(const Terrain& T, size_t i, double s, double z, double footLength) {
    const GroundSegment& g = T.segments[i];
    const double s0 = g.s0 + (i > 0 && T.riserAfter[i - 1] != 0.0 ? 0.03 : 0.0);
    const double s1 = g.s1 - (i + 1 < T.segments.size() && T.riserAfter[i] != 0.0 ? 0.03 : 0.0);
    const double level = std::tan(TerrainConfig{}.rampSlopeDeg * M_PI / 180.0);
    return g.length() >= footLength + 0.25 && std::abs(g.slope) < level && s >= s0 && s <= s1 &&
           std::abs(g.zAt(s) - z) <= 0.02;
}

} // namespace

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
    // after a forefoot landing), keeping its yaw. The ball does not where it lies over no surface while the heel rests
    // on its own (a walk point within 3 cm and 5 mm of it; the 5 mm is chosen, not tuned on these walks): after a turn
    // at the head of a flight going down, a level step's foot can stand with its heel on the landing and its forefoot
    // over the first tread, the ball drooping 11 mm below the landing in the air, and the foot laid flat about that
    // ball put its heel 11 mm into the landing. (The ball's walk points alone do not tell: a forefoot landing's ball
    // can lie over a gap in a scan's walk points, and taken about its raised heel the foot went 140 mm into
    // office-small's treads.)
    {
        const auto sole = solePoints(S.poseCur, S.stance, m_geo);
        const bool ballInAir = !m_query.surfaceHeight(sole[BALL], 0.03, 0.02, 0.02) &&
                               m_query.surfaceHeight(sole[HEEL], 0.03, 0.005, 0.005).has_value();
        S.sf.pivot = sole[BALL].z < sole[HEEL].z - 0.002 && !ballInAir ? BALL : HEEL;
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
        // Over the tread: a walk point within the walk metrics' 3 cm and 2 cm of the plant's height. On a level
        // (a landing, the top floor) the terrain profile tells where its risers are: a sole point on the pivot's
        // level short of them rests on it, walk points or none. A gap in the walk points there is a part of the
        // floor the scan did not see (a station's blind cone), not a nosing: read as one, the held stance foot of the
        // first stair step down from the office's upper landing (sixteen stations: its ball and toe tip over S15's
        // cone, 24 and 20 cm short of the head riser) was held at its heel while the shank leaned, and its forefoot
        // went 142 mm into the landing.
        const size_t pivotSeg = size_t(m_terrain.segmentAt(arcOf(S.sf.pivotAt)));
        for (int k = 0; k < 3; ++k) {
            glm::dvec3 x = sole[size_t(k)];
            x.z = S.sf.pivotAt.z;
            S.sf.rests[size_t(k)] =
                k == S.sf.pivot || m_query.surfaceHeight(x, 0.03, 0.02, 0.02).has_value() ||
                onLevelOfPivot(m_terrain, pivotSeg, arcOf(sole[size_t(k)]), S.sf.pivotAt.z, m_geo.length);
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
