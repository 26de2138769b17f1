// The stair step's swing (A9, see stairs.cpp): the swing foot reached by analytic IK, the swing ankle's path, its
// frames and the clearance lift over the nosings.
#include "walk/stair_step.h"
#include "walk/walker.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace host::walkdetail {

namespace {

constexpr double PI = 3.14159265358979323846;
// Metres ahead of a toe tip at toe-off within which a riser is the swing's first to clear (stairSwingPath): twice the
// walk metrics' 3 cm reach, a chosen margin (the office's toe tips leave their treads 1-6 cm behind the riser ahead).
constexpr double RISER_AHEAD = 0.06;

} // namespace

// Where a flat foot's ankle and toe joint lie relative to its heel sole point at yaw ψ.
void Walker::flatFootJoints(Side side, const glm::dvec3& heel, double yaw, glm::dvec3& ankle, glm::dvec3& toe) const {
    const int s = side == Side::Left ? 0 : 1;
    const double c = std::cos(yaw), sn = std::sin(yaw);
    auto rot = [&](const glm::dvec3& v) { return glm::dvec3(c * v.x - sn * v.y, sn * v.x + c * v.y, v.z); };
    ankle = heel + rot(m_neutralAnkle[s]);
    toe = heel + rot(m_neutralToe[s]);
}

// The swing leg reaching its footprint: the foot at yaw ψ, flat with its heel sole point at `heel`, or pitched toe
// down by `pitch` radians about its toe joint (a forefoot landing, the ball where the flat foot's would be). Analytic
// IK, with the hip's rotation turned until the foot's yaw is the footprint's. Returns the ankle's miss (metres).
double Walker::reachFoot(DhmPosture& q, Side side, const DhmPose& pelvisPose, const glm::dvec3& heel, double yaw,
                         double pitch) const {
    glm::dvec3 ankle, toe;
    flatFootJoints(side, heel, yaw, ankle, toe);
    if (pitch != 0) {
        // About the toe joint: the ball sole point lies straight below it, so that turning about the sole point
        // moved the joint forward by the sole's depth times the pitch's sine, and the ball and the flattened toes
        // with it (8 mm going up the office's flight at 25°, the toe tip then within the walk metrics' 3 cm of the
        // next riser).
        const double sn = std::sin(yaw), c = std::cos(yaw);
        const glm::dvec3 axis(-sn, c, 0); // the foot's left: a positive turn about it lowers the toe
        const glm::dquat r = glm::angleAxis(pitch, axis);
        ankle = toe + r * (ankle - toe);
    }
    // The hip's rotation turns the foot to the footprint's yaw (closed form, then the leg reaches the foot again),
    // within 0.6 rad of where it started; a round that turns the foot away is undone.
    const int rot = dof(DhmDof::HipLRotation, side);
    const double rot0 = q[size_t(rot)];
    const DhmPosture start = q;
    // Two ways to turn the hip, and the better result kept: the closed-form hold (exact where the leg's other angles
    // stay), and steps of the yaw error itself (internal rotation turns a left foot clockwise, a right foot
    // anticlockwise), which converge where re-reaching the foot moves the thigh's axis a lot.
    double bestErr = 1e9, bestOff = 1e9;
    DhmPosture best = q;
    for (int way = 0; way < 2; ++way) {
        DhmPosture x = start;
        double lastOff = 1e9;
        for (int it = 0; it < 8; ++it) {
            const LegIkResult r = dhmLegIk(m_body, x, side, ankle, &toe);
            DhmPose p = pelvisPose;
            updateLeg(m_body, r.posture, side, p);
            const double dy = wrapPi(yaw - footYaw(p, side, m_geo));
            if (std::abs(dy) >= lastOff) break;
            lastOff = std::abs(dy);
            // A better yaw counts only while the leg still reaches the foot as well (1 mm).
            if (lastOff < bestOff && r.ankleError <= std::max(bestErr, 0.001)) {
                bestOff = lastOff, bestErr = r.ankleError, best = r.posture;
            }
            if (lastOff < 1e-3) break;
            x = r.posture;
            if (way == 0)
                holdFootYaw(m_body, x, side, yaw, m_geo, p);
            else
                x[size_t(rot)] += side == Side::Left ? -dy : dy;
            x[size_t(rot)] = m_ref.clampToRange(rot, std::clamp(x[size_t(rot)], rot0 - 0.6, rot0 + 0.6));
        }
    }
    q = best;
    return bestErr;
}

// A9, the swing ankle's path: from where the foot left its tread to above the highest nosing it passes (by
// nosingClearance, with the foot's own depth below the ankle), over the footprint, and down onto it.
void Walker::stairSwingPath(StairStep& S) {
    const Side sw = S.sw;
    const DhmPose& poseT = S.poses[FRAMES_PER_STEP - 1];
    const glm::dvec3 A0 = S.poses[size_t(S.iTo - 1)].position[size_t(pt(DhmPoint::AnkleL, sw))];
    const glm::dvec3 A3 = poseT.position[size_t(pt(DhmPoint::AnkleL, sw))];
    S.ankleAtContact = A3;
    // Off a landing down onto the first tread the first knot lies 70 % of the way (the foot near the landing's edge
    // by 40 % of the swing, while the stance leg still holds the pelvis high): at 45 % the foot crossed the edge
    // later, the pelvis lower, and the swing hip flexed to 45 degrees clearing it (people's peak 31 ± 4).
    glm::dvec3 P1 = A0 + (S.stepOffLanding ? 0.7 : 0.45) * (A3 - A0), P2 = A3 + 0.25 * (A0 - A3);
    double zTop = -1e300, zTop2 = -1e300;
    {
        double sa = arcOf(solePoints(S.poses[size_t(S.iTo - 1)], sw, m_geo)[BALL]);
        double sb = arcOf(solePoints(poseT, sw, m_geo)[TIP]);
        if (sa > sb) std::swap(sa, sb);
        // Going down, the highest surface under the sole where the path's first knot holds the ankle (12 cm behind
        // it to 25 cm ahead): the tread the foot leaves lies a riser above the one it passes over there, and the
        // first knot held at the height of the tread left put the ankle 11 cm above where it left it, the knee
        // folding to 124° (people's peaks 87 ± 6°). The clearance lift still keeps every nosing's clearance.
        // The second knot, over the footprint going down, by the surface under the sole there the same way: held
        // at the first knot's height, it kept the ankle over a tread 37 cm above its contact where the swing
        // passed over a landing's edge (the first knot over the landing, the footprint two risers below it), and
        // the knee folded to 122 degrees dropping it in the last fifth of the swing.
        // Off a landing onto its first tread, from the heel on (7 cm behind the ankle): the landing's edge, 6 cm
        // behind the heel, held the ankle 12 cm over the landing above the footprint, the knee folding under the hip
        // to 86 degrees and the hip to 54 (44 now; people's peak 31 ± 4); the clearance lift clears the edge.
        // A landing between two flights, or the top floor going down (S.offLanding): there the second knot also
        // follows the surface under the sole over the footprint. Held at the top floor's height, it kept the trailing
        // foot's ankle over the first tread while the body went down, the knee folding to 116.0 degrees on its way
        // to the second tread (people's peak 87 ± 6).
        double sa2 = sa, sb2 = sb;
        if (!S.up) {
            const double s1 = arcOf(P1), s2 = arcOf(A3);
            const double behind = S.offLanding && S.plan.ontoTread ? 0.07 : 0.12;
            sa2 = std::max(sa, s2 - behind), sb2 = std::min(sb, s2 + 0.25);
            sa = std::max(sa, s1 - 0.12), sb = std::min(sb, s1 + 0.25);
        }
        for (double x = sa; x <= sb + 1e-9; x += 0.02) zTop = std::max(zTop, m_terrain.heightAt(x));
        for (double x = sa2; x <= sb2 + 1e-9; x += 0.02) zTop2 = std::max(zTop2, m_terrain.heightAt(x));
        if (!(zTop > -1e299)) zTop = std::max(S.plan.heel.z, m_feet[S.stance == Side::Left ? 0 : 1].sole[HEEL].z);
        // Going up, the foot passes over nothing higher than the surface it lands on: with its toe tip within the
        // profile's 2 cm of the next riser (the last tread below a landing), the landing's height was taken, and
        // the knee folded to 102 degrees lifting the ankle over it (people's peak 86 ± 5).
        if (S.up) zTop = std::min(zTop, S.plan.heel.z);
        // Only where the foot leaves a landing or lands off a tread: between treads the knot stays (lowered there,
        // the clearance lift took the swing ankle to -44 degrees plantarflexion).
        if (!(zTop2 > -1e299) || S.up || (S.plan.ontoTread && !S.offLanding)) zTop2 = zTop;
    }
    const double ankleAboveSole = m_neutralAnkle[sw == Side::Left ? 0 : 1].z;
    const double zOver = zTop + m_cfg.nosingClearance + ankleAboveSole + (S.stepOffLanding ? 0.0 : 0.03);
    // Going up, the ankle reaches the first knot halfway through the swing: by 40 % of it, the foot rose over the
    // nosing while it was still behind the hip, the knee folding to 99° (people's peak 86 ± 5°).
    const double p1 = S.phiOff + (S.up ? 0.5 : 0.4) * (1 - S.phiOff);
    S.p2 = S.phiOff + 0.8 * (1 - S.phiOff);
    // Going down, the foot leaves its tread over the nosing ahead, and the first knot holds the ankle no higher than
    // where it left: 3 cm above, it stayed at the height of the tread left while the body went down and forward, and
    // the knee folded to 102° (people's peak 87 ± 6°).
    // Onto a landing's level there is no tread below to reach for: held at the height of the tread left, the foot
    // stayed there while it went 0.4 m on, the hip flexing to 65 degrees (people's peak 31 ± 4).
    P1.z = std::max({zOver,
                     S.up                                    ? A0.z + 0.03
                     : S.plan.ontoTread && !S.stepOffLanding ? A0.z
                                                             : A3.z + 0.03,
                     A3.z + 0.03});
    P2.z = std::max(A3.z + 0.04, std::min(P1.z, zTop2 + m_cfg.nosingClearance + ankleAboveSole + 0.03));
    // Going down, the foot is over its footprint before it drops below the nosing it passed, so that the heel keeps
    // the footprint's distance from the riser behind on the way down.
    if (!S.up) P2.x = A3.x, P2.y = A3.y;
    const double t[4] = {S.phiOff, p1, S.p2, 1.0};
    for (int c = 0; c < 3; ++c) {
        const double y[4] = {A0[c], P1[c], P2[c], A3[c]};
        S.path[size_t(c)] = ClampedSpline(t, y, 4, 0.0, 0.0);
    }
    // Going up, a toe that leaves its tread just behind the riser ahead rises in front of it before it goes forward:
    // a knot a tenth of the way through the swing (where the mid-swing clearance check begins; at 8 % or 12 % the
    // office ascents kept within too) holds the ankle over its toe-off place, at the height where the flat foot's sole
    // would clear the terrain within RISER_AHEAD of the toe tip by nosingClearance (no higher than the first knot; none
    // where the ankle left higher than that). The knee and hip flex to lift it, the ankle on the stair gait's curve.
    // Without it the path rose little in the swing's first tenth while the foot went forward, and where the toe tip
    // left its tread at the walk metrics' 3 cm from the walk points of the tread ahead, it came within them a frame or
    // two after toe-off still a riser below them: the clearance lift raised the foot 15-20 cm in two or three frames,
    // straight up with the knee folding to 78 degrees and the hip at 28, and keeping the foot's pitch took the ankle
    // to its range, 20 degrees (the office's ascents: 21.6 from the joint positions; people's peak 13.9 ± 2.9).
    if (S.up) {
        const glm::dvec3 tip0 = solePoints(S.poses[size_t(S.iTo - 1)], sw, m_geo)[TIP];
        const double s0 = arcOf(tip0);
        double zAhead = -1e300;
        for (double x = s0; x <= s0 + RISER_AHEAD + 1e-9; x += 0.01) zAhead = std::max(zAhead, m_terrain.heightAt(x));
        const double zE = std::min(P1.z, zAhead + m_cfg.nosingClearance + ankleAboveSole);
        if (zE > A0.z) {
            const double tE[5] = {S.phiOff, S.phiOff + 0.1 * (1 - S.phiOff), p1, S.p2, 1.0};
            for (int c = 0; c < 3; ++c) {
                const double y[5] = {A0[c], c == 2 ? zE : A0[c], P1[c], P2[c], A3[c]};
                S.path[size_t(c)] = ClampedSpline(tE, y, 5, 0.0, 0.0);
            }
        }
    }
    // Going down onto a tread the first knot holds the ankle at the height it left from, but the spline through it
    // (level from toe-off, falling after it) rises above that height in between, and the swing knee folded to
    // 101.35 degrees at φ 0.72 of every mid-flight step with the steps' headings over their strides (99.9 with the
    // mid-step headings; people's peak 87 ± 6, 2.5 SD 101.25). The knot comes down by the spline's overshoot, no
    // lower than the nosing's clearance, until the spline stays within 2 mm of the height left: 100.6 and 99.3
    // degrees. (The clearance lift still raises the toe over the nosing of the tread it leaves.)
    if (!S.up && S.plan.ontoTread && !S.plan.ontoLevel) {
        for (int it = 0; it < 4; ++it) {
            double zMax = -1e300;
            for (int i = S.iTo; i <= FRAMES_PER_STEP; ++i) zMax = std::max(zMax, S.path[2].value(double(i) * DPHI));
            const double over = zMax - A0.z, z1 = std::max(zOver, P1.z - over);
            if (over < 0.002 || z1 >= P1.z - 1e-4) break;
            P1.z = z1, P2.z = std::min(P2.z, std::max(A3.z + 0.04, P1.z));
            const double y[4] = {A0.z, P1.z, P2.z, A3.z};
            S.path[2] = ClampedSpline(t, y, 4, 0.0, 0.0);
        }
    }
}

// A9, one swing frame: hip and knee by analytic IK along the path, the ankle's dorsiflexion on the stair gait's swing
// curve (displaced from toe-off over the first quarter step of the swing and to the target over the last), the other
// DOF blended from toe-off to the target.
void Walker::stairSwingFrame(StairStep& S, int i) {
    const Side sw = S.sw;
    const int hipSw = dof(DhmDof::HipLFlexion, sw), kneeSw = dof(DhmDof::KneeLFlexion, sw);
    const int ankSw = dof(DhmDof::AnkleLDorsiflexion, sw);
    const DhmPosture& a0 = S.atToeOff;
    const DhmPosture& a1 = S.target;
    const double phi = double(i) * DPHI;
    DhmPosture q = S.frames[size_t(i - 1)];
    const double u = smoothstep((phi - S.phiOff) / (1 - S.phiOff));
    const double ua = smoothstep((phi - S.phiOff) / 0.25), ub = smoothstep((phi - 0.75) / 0.25);
    const double c = 0.5 + 0.5 * phi, cTo = 0.5 + 0.5 * S.phiOff;
    const StairJoint A = StairJoint::AnkleDorsiflexion;
    q[size_t(ankSw)] =
        S.G(A, c) + (1 - ua) * (a0[size_t(ankSw)] - S.G(A, cTo)) + ub * (a1[size_t(ankSw)] - S.G(A, 1.0));
    // Going down onto the stance foot's level (the landing's first level step, the foot from the tread behind): the
    // ankle goes from toe-off to its flat landing. On the stair gait's curve it plantarflexed for a tread's forefoot
    // landing, the toe 10 cm down over the landing, and the clearance lift that raised it flexed the hip to 53
    // degrees. So does the step onto a landing or the floor below a flight, which lands flat too (a step-to join keeps
    // the curve): on the curve its toe went down over the last tread's nosing, the clearance lift raised the foot by
    // 0.14 m on the office's flight (0.26 m on the analytic one) keeping the foot's pitch, and the ankle plantarflexed
    // to -40.8 degrees (people's peak -29.1 ± 4.5).
    if (!S.up && (S.plan.ontoLevel || S.stepOffLanding || (!S.plan.ontoTread && !S.plan.join)))
        q[size_t(ankSw)] = a0[size_t(ankSw)] + u * (a1[size_t(ankSw)] - a0[size_t(ankSw)]);
    for (int d : {dof(DhmDof::HipLAbduction, sw), dof(DhmDof::HipLRotation, sw), dof(DhmDof::AnkleLInversion, sw),
                  dof(DhmDof::ToeLExtension, sw), hipSw, kneeSw})
        q[size_t(d)] = a0[size_t(d)] + u * (a1[size_t(d)] - a0[size_t(d)]);
    glm::dvec3 a(S.path[0].value(phi), S.path[1].value(phi), S.path[2].value(phi));
    // The spline may dip below the footprint's height before it sets down: the ankle comes down onto it.
    if (phi > S.p2) a.z = std::max(a.z, S.ankleAtContact.z);
    if (i == FRAMES_PER_STEP) a = S.ankleAtContact;
    DhmPose p = S.poses[size_t(i - 1)];
    // Off a landing down onto the first tread the foot stays level over the landing (toe no lower than the heel) until
    // 40 % of the swing, coming to the blend's angle by 80 %: pitched toe down there for its forefoot landing, its toe
    // tip was the sole's lowest point over the landing and the clearance lift raised the foot 11 cm, the swing hip
    // flexing to 48 degrees (people's peak 31 ± 4).
    const double keepLevel =
        S.stepOffLanding ? 1 - smoothstep((phi - S.phiOff - 0.4 * (1 - S.phiOff)) / (0.4 * (1 - S.phiOff))) : 0.0;
    auto levelFoot = [&](DhmPosture& x) {
        if (keepLevel <= 0) return;
        DhmPose pl = p;
        auto tilt = [&](double v) {
            x[size_t(ankSw)] = v;
            updateLeg(m_body, x, sw, pl);
            const auto sp = solePoints(pl, sw, m_geo);
            return sp[TIP].z - sp[HEEL].z;
        };
        const double blend = x[size_t(ankSw)];
        double x0 = blend, f0 = tilt(x0), x1 = x0 + 0.05, f1 = tilt(x1);
        for (int it = 0; it < 6 && std::abs(f1) > 1e-5 && std::abs(f1 - f0) > 1e-12; ++it) {
            const double x2 = m_ref.clampToRange(ankSw, x1 - std::clamp(f1 * (x1 - x0) / (f1 - f0), -0.1, 0.1));
            x0 = x1, f0 = f1, x1 = x2, f1 = tilt(x1);
        }
        x[size_t(ankSw)] = std::max(blend, blend + keepLevel * (x1 - blend));
    };
    const double rise = i == FRAMES_PER_STEP ? 0.0 : S.raise[size_t(i - 1)];
    if (rise > 0) {
        // The clearance rise lifts the foot straight up: bending the knee further to raise the ankle tips the foot
        // toe down with it, and a toe that was the lowest point stayed where it was however far the ankle rose (the
        // lift then grew pass by pass without clearing it). The ankle keeps the foot's pitch of the path below.
        DhmPosture q0 = dhmLegIk(m_body, q, sw, a).posture;
        levelFoot(q0);
        DhmPose p0 = p;
        updateLeg(m_body, q0, sw, p0);
        const auto s0 = solePoints(p0, sw, m_geo);
        const double want = s0[TIP].z - s0[HEEL].z;
        q = dhmLegIk(m_body, q0, sw, a + glm::dvec3(0, 0, rise)).posture;
        auto pitchErr = [&](double v) {
            q[size_t(ankSw)] = v;
            updateLeg(m_body, q, sw, p);
            const auto sp = solePoints(p, sw, m_geo);
            return sp[TIP].z - sp[HEEL].z - want;
        };
        // Secant steps of at most 0.1 rad, the best angle met kept: where no angle quite keeps the pitch (the error
        // has a shallow minimum 0.2 mm above it), the steps ran off to the ankle's range, and going down the flight
        // below a landing the swing ankle jumped to -48.5 degrees for one frame in every other step (people's peak
        // -29 ± 5).
        double x0 = q[size_t(ankSw)], f0 = pitchErr(x0), x1 = x0 + 0.05, f1 = pitchErr(x1);
        double best = std::abs(f1) < std::abs(f0) ? x1 : x0, bestErr = std::min(std::abs(f0), std::abs(f1));
        for (int it = 0; it < 6 && std::abs(f1) > 1e-5 && std::abs(f1 - f0) > 1e-12; ++it) {
            const double x2 = m_ref.clampToRange(ankSw, x1 - std::clamp(f1 * (x1 - x0) / (f1 - f0), -0.1, 0.1));
            x0 = x1, f0 = f1, x1 = x2, f1 = pitchErr(x1);
            if (std::abs(f1) < bestErr) best = x1, bestErr = std::abs(f1);
        }
        if (x1 != best) pitchErr(best);
        // Going up onto a landing's level or the top floor's, no further dorsiflexed than on the path below
        // (keeping the pitch there took the ankle to 21.5 degrees stepping from the last tread onto the landing, and
        // from the last tread onto the top floor; people's peak 14 ± 3): the passes after lift the toe the rest of
        // the way. (At the top the toe once caught the top floor's nosing, 19 mm, while the step onto the top
        // floor landed flat; since it lands on its forefoot the contact bounds hold.)
        if (S.up && S.plan.ontoLevel) q[size_t(ankSw)] = std::min(q[size_t(ankSw)], q0[size_t(ankSw)]);
    } else {
        q = dhmLegIk(m_body, q, sw, a).posture;
        levelFoot(q);
    }
    updateLeg(m_body, q, sw, p);
    S.frames[size_t(i - 1)] = q;
    S.poses[size_t(i - 1)] = p;
}

// Clearance: where a sole sample passes closer than nosingClearance to a tread in mid-swing (or below one near its
// ends, up to the frame before contact), the path rises there by the shortfall, spread smoothly over ten frames either
// side and never beyond the shortfall itself, to nothing at toe-off and at contact; the frames are solved again.
void Walker::stairClearance(StairStep& S) {
    const Side sw = S.sw;
    double minClear = 1e9, lift = 0;
    // A sample's surface: the highest walk point within 3 cm, or, where the walk points lie further apart than that
    // (14.3 cm voxels: office-small at its default density), the highest of the terrain's segments (its treads, the
    // risers between them) within the same 3 cm along the path. Without it no sample of most stair swings found a
    // surface in mid-swing, the step's clearance read 0 and no lift could see the nosing it passed.
    // Only in mid-swing: near contact (and toe-off) a sample is measured against the surface at its own place. Going
    // up, a toe tip 1-3 cm short of the next riser with no walk point within 3 cm (walk points stopping short of the
    // riser) read the tread above 3 cm on as its ground, and the foot was lifted a whole riser just before contact
    // (the office's ascents: knee 109°, hip 73°); the footprint already keeps the sole off that riser.
    auto lowestOf = [&](const DhmPose& p, bool widen) {
        double lo = 1e9;
        for (const auto& x : swingSamples(p, sw)) {
            if (const auto g = m_query.surfaceHeight(x, 0.03, 0.4, 0.4)) {
                lo = std::min(lo, x.z - *g);
                continue;
            }
            if (m_terrain.segments.empty()) continue;
            const double a = arcOf(x);
            double g = -1e300;
            for (const double d : {-0.03, 0.0, 0.03}) {
                if (!widen && d != 0.0) continue;
                const GroundSegment& seg = m_terrain.segments[size_t(m_terrain.segmentAt(a + d))];
                g = std::max(g, seg.zAt(std::clamp(a + d, seg.s0, seg.s1)));
            }
            if (x.z - g <= 0.4 && g - x.z <= 0.4) lo = std::min(lo, x.z - g);
        }
        return lo;
    };
    auto bump = [&](double phi) { return std::sin(PI * std::clamp((phi - S.phiOff) / (1 - S.phiOff), 0.0, 1.0)); };
    // Each frame's lowest point, measured again only where the pass before re-solved the frame.
    std::array<double, FRAMES_PER_STEP> lowest{};
    std::array<bool, FRAMES_PER_STEP> stale{};
    stale.fill(true);
    // Passes of measure-and-lift, the last one only measuring. A walk that converged within fewer stops there; with
    // the twisting stance foot (WalkConfig::stanceFootTwist) the swing foot of the first stair step going down leaves
    // a foot turned out by the clip's toe-out, and 8 passes left it 0.2 mm short of a 5 cm nosing clearance.
    constexpr int PASSES = 12;
    for (int pass = 0; pass < PASSES; ++pass) {
        std::array<double, FRAMES_PER_STEP> shortfall{};
        bool any = false;
        minClear = 1e9;
        for (int i = S.iTo + 1; i < FRAMES_PER_STEP; ++i) {
            const double phi = double(i) * DPHI;
            const bool mid = phi >= S.phiOff + 0.1 && phi <= 0.9;
            if (stale[size_t(i - 1)]) lowest[size_t(i - 1)] = lowestOf(S.poses[size_t(i - 1)], mid);
            stale[size_t(i - 1)] = false;
            const double lo = lowest[size_t(i - 1)];
            if (lo > 1e8) continue;
            const double want = mid ? m_cfg.nosingClearance : 0.0;
            if (mid) minClear = std::min(minClear, lo);
            if (lo < want) shortfall[size_t(i - 1)] = want - lo + 0.001, any = true;
        }
        if (!any || pass + 1 == PASSES) break;
        constexpr int SPREAD = 10;
        for (int i = S.iTo + 1; i < FRAMES_PER_STEP; ++i) {
            double e = 0;
            const double bi = bump(double(i) * DPHI);
            for (int j = std::max(S.iTo + 1, i - SPREAD); j <= std::min(FRAMES_PER_STEP - 1, i + SPREAD); ++j) {
                if (shortfall[size_t(j - 1)] <= 0) continue;
                const double cc = std::cos(0.5 * PI * double(j - i) / double(SPREAD + 1));
                const double bj = std::max(1e-3, bump(double(j) * DPHI));
                e = std::max(e, shortfall[size_t(j - 1)] * cc * cc * std::min(1.0, bi / bj));
            }
            if (e <= 0) continue;
            S.raise[size_t(i - 1)] = std::min(0.3, S.raise[size_t(i - 1)] + e);
            lift = std::max(lift, S.raise[size_t(i - 1)]);
            stairSwingFrame(S, i);
            stale[size_t(i - 1)] = true;
        }
    }
    S.st.clearanceLift = lift;
    S.st.minClearance = minClear > 1e8 ? 0.0 : minClear;
    S.st.toeOffPhase = S.phiOff;
}

} // namespace host::walkdetail
