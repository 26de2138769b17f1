// The level step's swing leg: the swing ankle's path (A9), the swing frames after toe-off and the clearance lift.
#include "walk/level_step.h"

namespace host::walkdetail {

namespace {
// The vault's re-placement holds the body by the walk points beneath as well as by the plants on ground sloped less
// than this along the step (radians, 1°: the bound below which the flat stance foot twists and the ramp shift moves
// nothing, level_stance.cpp).
constexpr double VAULT_GROUND_MAX_SLOPE = 0.017453292519943295;
} // namespace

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
    // Each frame's lowest sample height as last measured, and whether the frame has stayed as it was since (the lift
    // changes only the frames it lifts or re-places: the others are not measured again).
    std::array<double, FRAMES_PER_STEP> lowest{};
    std::array<bool, FRAMES_PER_STEP> measured{};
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
        if (!c.measured[size_t(i - 1)]) {
            c.lowest[size_t(i - 1)] = lowestSample(s, w, want, c, i);
            c.measured[size_t(i - 1)] = true;
        }
        const double lowest = c.lowest[size_t(i - 1)];
        if (lowest > 1e8) continue;
        if (mid) c.minClear = std::min(c.minClear, lowest);
        if (lowest < want) {
            c.shortfall[size_t(i - 1)] = want - lowest + 0.0005;
            any = true;
        }
    }
    return any;
}

// The height of frame i's lowest swing sample above the walk points beneath it (c.lowestOf receives which sample), or
// 1e9 where none lies over walk points; a sample more than `want` above groundTop is not looked up.
double Walker::lowestSample(const LevelStep& s, const FrameWork& w, double want, LevelClearance& c, int i) const {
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
    return lowest;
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
            c.measured[size_t(i - 1)] = false;
            c.liftOf[size_t(i - 1)] += e;
            c.lift = std::max(c.lift, c.liftOf[size_t(i - 1)]);
            by = liftFrame(s, i, foot, size_t(c.lowestOf[size_t(i - 1)]), e, prevVault);
        }
        if (by > 0 || vaultedBefore) {
            // The body rises on the stance leg (or stands on the foot as the vault left it): re-place it, the
            // swing leg's joints kept.
            c.measured[size_t(i - 1)] = false;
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
                // The vault rolls the held foot over its forefoot off the clip's own rocker: the sole points stand on
                // the ground, and hold the body, by the walk points beneath as well as by their plants (standOnFoot's
                // `ground`; a plant may lie a few millimetres under those points, where the metrics see the contact).
                // Only here: the same rule in every flat stance frame (standFlat) changed where a 34° turning step's
                // stance foot ended on office-small (3 M points, mezzanine to the rooms), the next step's trailing leg
                // could not hold its ball and the foot slid 17 mm.
                // On ground sloped 1° or more along the step (a ramp) the plants stay the one reference: there the
                // highest walk point within 3 cm lies up to 5 mm above the slope's plane the plants are on (1:6), and
                // holding the vaulted body by it lifted a 1:6 descent's soles 5.2 mm off the ramp.
                const WalkPointQuery* ground = std::abs(s.slope) < VAULT_GROUND_MAX_SLOPE ? &m_query : nullptr;
                moved = standOnFoot(m_body, x, s.stance, foot, m_geo, w.stanceFlat, nullptr, ground);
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
                    moved = standOnFoot(m_body, x, s.stance, foot, m_geo, true, nullptr, ground);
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

} // namespace host::walkdetail
