// Clip → DHM: segment frames from joint centres, the body from the clip, joint angles as Cardan angles.
#include "dhm/retarget.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace host {
namespace {

using P = DhmPoint;
using V = glm::dvec3;
using Q = glm::dquat;
constexpr double PI = 3.14159265358979323846;

size_t ix(P p) {
    return size_t(p);
}

Q frameFromAxes(const V& x, const V& y, const V& z) {
    return glm::normalize(glm::quat_cast(glm::dmat3(x, y, z)));
}

V unitOr(const V& v, const V& fallback) {
    const double l = glm::length(v);
    return l > 1e-12 ? v / l : fallback;
}
V perpTo(const V& v, const V& axis) {
    return v - glm::dot(v, axis) * axis;
}

// A segment frame with long axis z (unit) and a lateral reference (made perpendicular to z).
Q frameZY(const V& z, const V& yRef) {
    const V y = unitOr(perpTo(yRef, z), unitOr(perpTo(V(0, 1, 0), z), V(1, 0, 0)));
    return frameFromAxes(glm::cross(y, z), y, z);
}

double percentile(std::vector<double> v, double q) {
    if (v.empty()) return 0;
    const size_t k = std::min(v.size() - 1, size_t(q * double(v.size() - 1)));
    std::nth_element(v.begin(), v.begin() + long(k), v.end());
    return v[k];
}

// Fills NaN runs of each landmark by linear interpolation (C3D marker gaps), holding the ends.
Status fillGaps(ClipLandmarks& lm, const std::string& src) {
    for (int p = 0; p < DHM_POINTS; ++p) {
        if (!lm.present[size_t(p)]) continue;
        long last = -1;
        for (size_t f = 0; f < lm.frameCount; ++f) {
            const V v = lm.at(f, P(p));
            if (std::isnan(v.x) || std::isnan(v.y) || std::isnan(v.z)) continue;
            if (last < 0) {
                for (size_t g = 0; g < f; ++g) lm.at(g, P(p)) = v;
            } else if (size_t(last) + 1 < f) {
                const V a = lm.at(size_t(last), P(p));
                for (size_t g = size_t(last) + 1; g < f; ++g)
                    lm.at(g, P(p)) = glm::mix(a, v, double(g - size_t(last)) / double(f - size_t(last)));
            }
            last = long(f);
        }
        if (last < 0) {
            if (p == int(P::HipL) || p == int(P::HipR) || p == int(P::KneeL) || p == int(P::KneeR) ||
                p == int(P::AnkleL) || p == int(P::AnkleR))
                return Error::badInput(src + ": " + dhmPointInfo(P(p)).name + " has no valid sample in any frame");
            lm.present[size_t(p)] = false;
            continue;
        }
        for (size_t g = size_t(last) + 1; g < lm.frameCount; ++g) lm.at(g, P(p)) = lm.at(size_t(last), P(p));
    }
    return Ok{};
}

struct LimbIds {
    P hip, knee, ankle, toe, tip, heel;
    P sh, el, wr, hand;
    int hipDof, kneeDof, ankleDof, toeDof, shDof, elDof, wrDof;
    double side; // +1 left, −1 right
};
LimbIds limb(bool left) {
    if (left)
        return {P::HipL,  P::KneeL, P::AnkleL, P::ToeL, P::ToeTipL, P::HeelL, P::ShoulderL, P::ElbowL, P::WristL,
                P::HandL, 27,       30,        31,      33,         15,       18,           19,        1.0};
    return {P::HipR,  P::KneeR, P::AnkleR, P::ToeR, P::ToeTipR, P::HeelR, P::ShoulderR, P::ElbowR, P::WristR,
            P::HandR, 34,       37,        38,      40,         21,       24,           25,        -1.0};
}

// Calibration shared by all frames.
struct Calibration {
    // Twist references: a lateral axis fixed in the clip bone that drives each segment (skeleton clips only).
    std::array<V, DHM_POINTS> twistRef{};
    std::array<bool, DHM_POINTS> hasTwistRef{};
};

const double SIN_STRAIGHT = std::sin(5 * PI / 180), SIN_BENT = std::sin(15 * PI / 180);

// Lateral axis of a hinge's proximal segment: the hinge plane's normal when the hinge is bent, the reference when it
// is nearly straight (the plane is then ill-defined), blended in between.
V hingeLateral(const V& z, const V& distalDir, const V& ref) {
    V n = glm::cross(z, distalDir);
    const double s = glm::length(n);
    const V refP = unitOr(perpTo(ref, z), V(0, 1, 0));
    if (s < 1e-9) return refP;
    n /= s;
    if (glm::dot(n, refP) < 0) n = -n;
    const double w = std::clamp((s - SIN_STRAIGHT) / (SIN_BENT - SIN_STRAIGHT), 0.0, 1.0);
    return unitOr(w * n + (1 - w) * refP, refP);
}

struct FrameSolve {
    std::array<Q, DHM_POINTS> seg{}; // segment frames (world)
    DhmPosture posture{};
    std::array<V, 2> toeDirInShank{}; // unit direction ankle → toe joint in the shank frame (left, right)
};

class Retargeter {
  public:
    /// `chainFromBody`: aim each limb segment from the DHM's own (FK) position of its proximal joint rather than the
    /// clip's, so that an error upstream (a clavicle the DHM does not have) does not shift the whole limb.
    Retargeter(const ClipLandmarks& lm, const DhmBody& body, const Calibration& cal, bool chainFromBody)
        : m_lm(lm), m_body(body), m_cal(cal), m_chain(chainFromBody) {}

    // The lateral reference for a segment at a frame: the calibrated clip-bone axis, else `fallback`.
    V twist(size_t f, P p, const V& fallback) const {
        if (m_lm.hasRotations && m_cal.hasTwistRef[ix(p)]) return m_lm.rotationAt(f, p) * m_cal.twistRef[ix(p)];
        return fallback;
    }

    FrameSolve solve(size_t f, const FrameSolve* previous) const {
        FrameSolve s;
        s.seg.fill(Q(1, 0, 0, 0));
        s.posture.fill(0.0);
        auto& q = s.posture;
        auto at = [&](P p) { return m_lm.at(f, p); };
        auto has = [&](P p) { return m_lm.present[ix(p)]; };
        // 1. Pelvis: origin between the hips, lateral hip to hip. Forward: for marker clips sacrum to the ASIS
        // (Plug-in-Gait); for skeletons an axis fixed in the clip's pelvis bone, calibrated so that the pelvis is
        // level on average (joint centres alone cannot tell the pelvis's tilt); before calibration, horizontal.
        const V origin = at(P::Pelvis);
        const V py = unitOr(at(P::HipL) - at(P::HipR), V(0, 1, 0));
        V fwd = glm::cross(py, V(0, 0, 1));
        if (!m_lm.pelvisForward.empty())
            fwd = m_lm.pelvisForward[f];
        else if (m_lm.hasRotations && m_cal.hasTwistRef[ix(P::Pelvis)])
            fwd = m_lm.rotationAt(f, P::Pelvis) * m_cal.twistRef[ix(P::Pelvis)];
        const V px = unitOr(perpTo(fwd, py), glm::cross(py, V(0, 0, 1)));
        const V pz = glm::cross(px, py);
        s.seg[ix(P::Pelvis)] = frameFromAxes(px, py, pz);
        q[0] = origin.x, q[1] = origin.y, q[2] = origin.z;
        setCardan(q, 3, s.seg[ix(P::Pelvis)], V(0, 0, 1), V(0, 1, 0), V(1, 0, 0));

        // 2. Spine and neck.
        const Q pelvis = s.seg[ix(P::Pelvis)];
        Q thorax = pelvis, lumbar = pelvis;
        if (has(P::Lumbar) && has(P::Thorax) && has(P::Neck)) {
            const V tz = unitOr(at(P::Neck) - at(P::Thorax), pelvis * V(0, 0, 1));
            const V tyRef = has(P::ShoulderL) && has(P::ShoulderR) ? at(P::ShoulderL) - at(P::ShoulderR)
                                                                   : twist(f, P::Thorax, pelvis * V(0, 1, 0));
            thorax = frameZY(tz, tyRef);
            const V lz = unitOr(at(P::Thorax) - at(P::Lumbar), tz);
            lumbar = frameZY(lz, twist(f, P::Lumbar, pelvis * V(0, 1, 0) + thorax * V(0, 1, 0)));
            thorax = frameZY(tz, tyRef);
            setJoint(q, P::Lumbar, pelvis, lumbar);
            setJoint(q, P::Thorax, lumbar, thorax);
            if (has(P::Head)) {
                const V nz = unitOr(at(P::Head) - at(P::Neck), tz);
                const Q neck = frameZY(nz, twist(f, P::Neck, thorax * V(0, 1, 0)));
                setJoint(q, P::Neck, thorax, neck);
                s.seg[ix(P::Neck)] = neck;
            } else {
                s.seg[ix(P::Neck)] = thorax;
            }
        }
        s.seg[ix(P::Lumbar)] = lumbar;
        s.seg[ix(P::Thorax)] = thorax;

        for (bool left : {true, false}) {
            const LimbIds L = limb(left);
            // 3. Leg: hip (3 DOF) puts the knee and the ankle exactly; the knee is a hinge.
            const V hz = unitOr(at(L.hip) - at(L.knee), pelvis * V(0, 0, 1));
            const V shankDir = unitOr(at(L.ankle) - at(L.knee), -hz);
            V thighRef = twist(f, L.hip, pelvis * V(0, 1, 0));
            if (const auto& tl = m_lm.thighLateral[left ? 0 : 1]; !tl.empty() && std::isfinite(tl[f].x))
                thighRef = tl[f];
            const V hy = hingeLateral(hz, shankDir, thighRef);
            const Q thigh = frameFromAxes(glm::cross(hy, hz), hy, hz);
            setJoint(q, L.hip, pelvis, thigh);
            const V sl = glm::conjugate(thigh) * (at(L.knee) - at(L.ankle));
            const double knee = std::atan2(sl.x, sl.z);
            q[size_t(L.kneeDof)] = knee;
            const Q shank = thigh * glm::angleAxis(knee, dhmDofInfo(L.kneeDof).axis);
            // 4. Ankle (2 DOF) puts the toe joint on its clip position.
            Q foot = shank;
            if (has(L.toe)) {
                const V d = glm::normalize(glm::conjugate(shank) * (at(L.toe) - at(L.ankle)));
                s.toeDirInShank[left ? 0 : 1] = d;
                const V fdir = glm::normalize(m_body.offset[ix(L.toe)]);
                const V a1 = dhmDofInfo(L.ankleDof).axis, a2 = dhmDofInfo(L.ankleDof + 1).axis;
                const double hint = previous ? previous->posture[size_t(L.ankleDof + 1)] : 0.0;
                const TwoAxisSolution t = solveTwoAxis(a1, a2, fdir, d, hint);
                q[size_t(L.ankleDof)] = t.theta1;
                q[size_t(L.ankleDof + 1)] = t.theta2;
                foot = shank * glm::angleAxis(t.theta1, a1) * glm::angleAxis(t.theta2, a2);
                // 5. Toe (1 DOF) turns the toe tip towards its clip position.
                if (has(L.tip)) {
                    const V dt = glm::conjugate(foot) * (at(L.tip) - at(L.toe));
                    const V g = m_body.offset[ix(L.tip)];
                    q[size_t(L.toeDof)] = std::atan2(dt.z, dt.x) - std::atan2(g.z, g.x);
                }
            }
            s.seg[ix(L.hip)] = thigh;
            s.seg[ix(L.knee)] = shank;
            s.seg[ix(L.ankle)] = foot;
            // 6. Arm: shoulder (3 DOF) and elbow hinge, wrist (2 DOF) towards the hand.
            if (has(L.sh) && has(L.el) && has(L.wr)) {
                V shP = at(L.sh);
                if (m_chain) shP = at(P::Thorax) + thorax * m_body.offset[ix(L.sh)];
                const V az = unitOr(shP - at(L.el), -(thorax * V(0, 0, 1)));
                const V elP = m_chain ? shP - az * glm::length(m_body.offset[ix(L.el)]) : at(L.el);
                const V faDir = unitOr(at(L.wr) - elP, -az);
                const V ay = hingeLateral(az, faDir, twist(f, L.sh, thorax * V(0, 1, 0)));
                const Q upper = frameFromAxes(glm::cross(ay, az), ay, az);
                setJoint(q, L.sh, thorax, upper);
                const V fl = glm::conjugate(upper) * (elP - at(L.wr));
                const double elbow = std::atan2(-fl.x, fl.z);
                q[size_t(L.elDof)] = elbow;
                const Q fore = upper * glm::angleAxis(elbow, dhmDofInfo(L.elDof).axis);
                s.seg[ix(L.sh)] = upper;
                s.seg[ix(L.el)] = fore;
                s.seg[ix(L.wr)] = fore;
                if (has(L.hand)) {
                    const V wrP = m_chain ? elP + fore * m_body.offset[ix(L.wr)] : at(L.wr);
                    const V d = glm::normalize(glm::conjugate(fore) * (at(L.hand) - wrP));
                    const V a1 = dhmDofInfo(L.wrDof).axis, a2 = dhmDofInfo(L.wrDof + 1).axis;
                    const TwoAxisSolution t = solveTwoAxis(a1, a2, glm::normalize(m_body.offset[ix(L.hand)]), d, 0.0);
                    q[size_t(L.wrDof)] = t.theta1;
                    q[size_t(L.wrDof + 1)] = t.theta2;
                    s.seg[ix(L.wr)] = fore * glm::angleAxis(t.theta1, a1) * glm::angleAxis(t.theta2, a2);
                }
            }
        }
        return s;
    }

  private:
    static void setCardan(DhmPosture& q, int first, const Q& r, const V& a1, const V& a2, const V& a3) {
        const V a = decomposeCardan(r, a1, a2, a3);
        q[size_t(first)] = a.x, q[size_t(first + 1)] = a.y, q[size_t(first + 2)] = a.z;
    }
    static void setJoint(DhmPosture& q, P joint, const Q& parent, const Q& child) {
        const int d = dhmPointInfo(joint).firstDof;
        setCardan(q, d, glm::conjugate(parent) * child, dhmDofInfo(d).axis, dhmDofInfo(d + 1).axis,
                  dhmDofInfo(d + 2).axis);
    }

    const ClipLandmarks& m_lm;
    const DhmBody& m_body;
    const Calibration& m_cal;
    bool m_chain;
};

// Mean of a point's offset in its parent segment's frame over all frames.
V meanOffset(const ClipLandmarks& lm, const std::vector<FrameSolve>& solves, const std::vector<size_t>& samples, P p,
             P parentSeg, P parentPoint) {
    V sum(0);
    for (size_t i = 0; i < samples.size(); ++i)
        sum += glm::conjugate(solves[i].seg[ix(parentSeg)]) * (lm.at(samples[i], p) - lm.at(samples[i], parentPoint));
    return sum / double(std::max<size_t>(1, samples.size()));
}

} // namespace

RetargetReport measureRetargetError(const DhmMotion& motion, const ClipLandmarks& lm) {
    RetargetReport r;
    double sum = 0;
    size_t n = 0;
    std::array<double, DHM_POINTS> per{};
    for (int p = 0; p < DHM_POINTS; ++p) r.compared[size_t(p)] = lm.present[size_t(p)];
    const size_t frames = std::min(motion.frames.size(), lm.frameCount);
    for (size_t f = 0; f < frames; ++f) {
        const DhmPose pose = dhmForwardKinematics(motion.body, motion.frames[f]);
        for (int p = 0; p < DHM_POINTS; ++p) {
            if (!r.compared[size_t(p)]) continue;
            const double e2 =
                glm::dot(pose.position[size_t(p)] - lm.at(f, P(p)), pose.position[size_t(p)] - lm.at(f, P(p)));
            sum += e2;
            per[size_t(p)] += e2;
            r.maxError = std::max(r.maxError, std::sqrt(e2));
            ++n;
        }
    }
    for (int p = 0; p < DHM_POINTS; ++p) {
        if (r.compared[size_t(p)]) {
            ++r.pointsCompared;
            r.rmsPerPoint[size_t(p)] = std::sqrt(per[size_t(p)] / double(std::max<size_t>(1, frames)));
        }
    }
    r.rmsError = n ? std::sqrt(sum / double(n)) : 0;
    return r;
}

namespace {

// The heights the feet come down to (5th percentiles, robust to single bad samples) and the floor under them.
struct FootLevels {
    bool hasToes = false; ///< the clip has both toe joints
    double ankleLow = 0, toeLow = 0;
    double floorZ = 0;
};

// 1. Floor: the feet's lowest points (5th percentile, robust to single bad samples).
FootLevels footLevels(const RetargetConfig& cfg, const ClipLandmarks& lm) {
    const size_t F = lm.frameCount;
    std::vector<double> toeZ, ankleZ, tipZ, heelZ;
    const bool hasToes = lm.present[ix(P::ToeL)] && lm.present[ix(P::ToeR)];
    for (size_t f = 0; f < F; ++f)
        for (bool left : {true, false}) {
            const LimbIds L = limb(left);
            ankleZ.push_back(lm.at(f, L.ankle).z);
            if (hasToes) toeZ.push_back(lm.at(f, L.toe).z);
            if (lm.present[ix(L.tip)]) tipZ.push_back(lm.at(f, L.tip).z);
            if (lm.present[ix(L.heel)]) heelZ.push_back(lm.at(f, L.heel).z);
        }
    const double ankleLow = percentile(ankleZ, 0.05);
    const double toeLow = hasToes ? percentile(toeZ, 0.05) : ankleLow;
    double floorZ = cfg.floorHeight;
    if (std::isnan(floorZ)) {
        // The lowest of the foot points (heel markers and toe tips sit about a marker radius or a sole above it).
        floorZ = std::min(toeLow, ankleLow);
        if (!tipZ.empty()) floorZ = std::min(floorZ, percentile(tipZ, 0.05));
        if (!heelZ.empty()) floorZ = std::min(floorZ, percentile(heelZ, 0.05));
        if (!lm.present[ix(P::HeelL)] && tipZ.empty()) floorZ = std::min(floorZ, toeLow - 0.015);
    }
    return {hasToes, ankleLow, toeLow, floorZ};
}

// The mean distance between two landmarks over the clip's frames.
double meanDistance(const ClipLandmarks& lm, P a, P b) {
    double s = 0;
    for (size_t f = 0; f < lm.frameCount; ++f) s += glm::length(lm.at(f, a) - lm.at(f, b));
    return s / double(lm.frameCount);
}

// 2. The body: a first guess from anthropometry (the height from the legs, or the subject's given height), with the
// neutral foot the clip shows.
Result<DhmBody> firstGuessBody(const Clip& clip, const ClipLandmarks& lm, const FootLevels& lv, double& heightEst) {
    auto meanDist = [&](P a, P b) { return meanDistance(lm, a, b); };
    const double ankleLow = lv.ankleLow, toeLow = lv.toeLow, floorZ = lv.floorZ;
    const bool hasToes = lv.hasToes;
    const double legL = 0.5 * (meanDist(P::HipL, P::KneeL) + meanDist(P::KneeL, P::AnkleL) +
                               meanDist(P::HipR, P::KneeR) + meanDist(P::KneeR, P::AnkleR));
    const double ankleH = std::max(0.02, ankleLow - floorZ);
    heightEst = (legL + ankleH) / 0.530;
    if (clip.subject.height && *clip.subject.height > 0.5 && *clip.subject.height < 2.5)
        heightEst = *clip.subject.height;
    heightEst = std::clamp(heightEst, 0.6, 2.4);
    auto bodyR = dhmBodyFromHeight(heightEst);
    if (!bodyR) return bodyR.error().withContext(clip.source);
    DhmBody body = *bodyR;
    for (bool left : {true, false}) {
        const LimbIds L = limb(left);
        if (hasToes) {
            // Neutral foot: toe joint ahead of and below the ankle by the heights seen when the foot is flat.
            const double len = meanDist(L.ankle, L.toe);
            const double sinB = std::clamp((ankleLow - toeLow) / len, -0.8, 0.8);
            body.offset[ix(L.toe)] = V(len * std::sqrt(1 - sinB * sinB), 0, -len * sinB);
        }
    }
    return body;
}

// Neutral foot splay: the toe joint's median sideways angle in the shank frame, so that the subtalar inversion
// centres on 0 instead of absorbing a constant toe-out.
void splayToes(const std::vector<FrameSolve>& solves, const std::vector<size_t>& samples, DhmBody& body) {
    for (bool left : {true, false}) {
        const LimbIds L = limb(left);
        std::vector<double> psi;
        for (size_t i = 0; i < samples.size(); ++i) {
            const V d = solves[i].toeDirInShank[left ? 0 : 1];
            psi.push_back(std::atan2(d.y, std::max(1e-6, d.x)));
        }
        const double ps = percentile(psi, 0.5);
        V& o = body.offset[ix(L.toe)];
        const double horiz = std::hypot(o.x, o.y);
        o = V(horiz * std::cos(ps), horiz * std::sin(ps), o.z);
    }
}

// 3. The clip-bone twist axes (skeleton clips), calibrated on the first pass's segment frames.
void calibrateTwists(const ClipLandmarks& lm, const std::vector<FrameSolve>& solves, const std::vector<size_t>& samples,
                     Calibration& cal) {
    auto calibrate = [&](P p, auto&& wanted, auto&& use) {
        V sum(0);
        int n = 0;
        for (size_t i = 0; i < samples.size(); ++i) {
            if (!use(i)) continue;
            sum += glm::conjugate(lm.rotationAt(samples[i], p)) * wanted(i);
            ++n;
        }
        if (n > 0 && glm::length(sum) > 1e-9) {
            cal.twistRef[ix(p)] = glm::normalize(sum);
            cal.hasTwistRef[ix(p)] = true;
        }
    };
    for (bool left : {true, false}) {
        const LimbIds L = limb(left);
        const int kd = L.kneeDof, ed = L.elDof;
        calibrate(
            L.hip, [&](size_t f) { return solves[f].seg[ix(L.hip)] * V(0, 1, 0); },
            [&](size_t f) { return std::abs(solves[f].posture[size_t(kd)]) > 20 * PI / 180; });
        if (lm.present[ix(L.sh)] && lm.present[ix(L.el)])
            calibrate(
                L.sh, [&](size_t f) { return solves[f].seg[ix(L.sh)] * V(0, 1, 0); },
                [&](size_t f) { return std::abs(solves[f].posture[size_t(ed)]) > 20 * PI / 180; });
    }
    // Pelvis: the mean horizontal forward direction, as an axis of the clip's pelvis bone.
    calibrate(
        P::Pelvis, [&](size_t i) { return solves[i].seg[ix(P::Pelvis)] * V(1, 0, 0); }, [](size_t) { return true; });
    if (lm.present[ix(P::Lumbar)]) {
        calibrate(
            P::Lumbar, [&](size_t f) { return solves[f].seg[ix(P::Lumbar)] * V(0, 1, 0); },
            [](size_t) { return true; });
        calibrate(
            P::Neck, [&](size_t f) { return solves[f].seg[ix(P::Thorax)] * V(0, 1, 0); }, [](size_t) { return true; });
    }
}

// 4. The body's offsets are the clip's mean geometry in the segment frames. Points on a segment's long axis do
// not depend on the twist references, so the first pass's frames serve (the heel, which does, comes last).
void fitBodyOffsets(const ClipLandmarks& lm, const std::vector<FrameSolve>& solves, const std::vector<size_t>& samples,
                    const FootLevels& lv, DhmBody& body) {
    const size_t F = lm.frameCount;
    auto meanDist = [&](P a, P b) { return meanDistance(lm, a, b); };
    const double toeLow = lv.toeLow;
    const double ankleH = std::max(0.02, lv.ankleLow - lv.floorZ);
    auto setOffset = [&](P p, P parentSeg, P parentPoint) {
        if (lm.present[ix(p)] && lm.present[ix(parentPoint)])
            body.offset[ix(p)] = meanOffset(lm, solves, samples, p, parentSeg, parentPoint);
    };
    if (lm.present[ix(P::Lumbar)] && lm.present[ix(P::Thorax)] && lm.present[ix(P::Neck)]) {
        setOffset(P::Lumbar, P::Pelvis, P::Pelvis);
        setOffset(P::Thorax, P::Lumbar, P::Lumbar);
        setOffset(P::Neck, P::Thorax, P::Thorax);
        setOffset(P::Head, P::Neck, P::Neck);
    }
    for (bool left : {true, false}) {
        const LimbIds L = limb(left);
        setOffset(L.hip, P::Pelvis, P::Pelvis);
        setOffset(L.knee, L.hip, L.hip);
        setOffset(L.ankle, L.knee, L.knee);
        if (lm.present[ix(L.tip)]) {
            const double len = meanDist(L.tip, L.toe);
            std::vector<double> tz;
            for (size_t f = 0; f < F; ++f) tz.push_back(lm.at(f, L.tip).z);
            const double sinG = std::clamp((toeLow - percentile(tz, 0.05)) / len, -0.8, 0.8);
            body.offset[ix(L.tip)] = V(len * std::sqrt(1 - sinG * sinG), 0, -len * sinG);
        }
        if (!lm.present[ix(L.heel)]) {
            // Heel 0.2 foot lengths behind the ankle on the sole (anthropometry.cpp); foot length from the toe joint.
            const double footL = std::max(0.05, body.offset[ix(L.toe)].x / 0.53);
            body.offset[ix(L.heel)] = V(-0.2 * footL, 0, -ankleH);
        }
        if (lm.present[ix(L.sh)] && lm.present[ix(L.el)] && lm.present[ix(L.wr)]) {
            setOffset(L.sh, P::Thorax, P::Thorax);
            setOffset(L.el, L.sh, L.sh);
            setOffset(L.wr, L.el, L.el);
            if (lm.present[ix(L.hand)]) body.offset[ix(L.hand)] = V(0, 0, -meanDist(L.hand, L.wr));
        }
    }
}

// The heel markers (C3D) are fixed in the foot frame of the final pass.
void fitHeelMarkers(const ClipLandmarks& lm, const std::vector<DhmPosture>& frames, DhmBody& body) {
    const size_t F = lm.frameCount;
    for (bool left : {true, false}) {
        const LimbIds L = limb(left);
        if (!lm.present[ix(L.heel)]) continue;
        V sum(0);
        for (size_t f = 0; f < F; ++f) {
            const DhmPose pose = dhmForwardKinematics(body, frames[f]);
            sum += glm::conjugate(pose.rotation[ix(L.ankle)]) * (lm.at(f, L.heel) - pose.position[ix(L.ankle)]);
        }
        body.offset[ix(L.heel)] = sum / double(F);
    }
}

// How often and how far the joint angles leave their range of motion.
void countRangeExcess(const DhmMotion& motion, RetargetReport& report) {
    std::array<double, DHM_DOFS> worst{};
    for (const auto& q : motion.frames) {
        const auto e = dhmRangeExcess(q);
        bool any = false;
        for (int d = 6; d < DHM_DOFS; ++d) {
            if (e[size_t(d)] > 1e-9) any = true;
            worst[size_t(d)] = std::max(worst[size_t(d)], e[size_t(d)]);
        }
        if (any) ++report.framesOutsideRange;
    }
    const long wd = std::max_element(worst.begin(), worst.end()) - worst.begin();
    if (worst[size_t(wd)] > 0) report.worstDofOutsideRange = dhmDofInfo(int(wd)).name;
}

} // namespace

Result<RetargetResult> retargetClip(Context& ctx, const RetargetConfig& cfg, const Clip& clip) {
    ScopedTimer timer(ctx, "retarget");
    auto lmr = clipLandmarks(clip);
    if (!lmr) return lmr.error();
    ClipLandmarks lm = std::move(*lmr);
    if (lm.frameCount < 2)
        return Error::badInput(clip.source + ": the clip needs at least 2 frames, it has " +
                               std::to_string(lm.frameCount));
    WS_TRY(fillGaps(lm, clip.source));
    const size_t F = lm.frameCount;

    // 1. Floor.
    const FootLevels levels = footLevels(cfg, lm);
    lm.floorHeight = levels.floorZ;

    // 2. The body: a first guess from anthropometry, then the clip's own segment geometry.
    double heightEst = 0;
    auto bodyR = firstGuessBody(clip, lm, levels, heightEst);
    if (!bodyR) return bodyR.error();
    DhmBody body = std::move(*bodyR);
    Calibration cal;

    // 3. First pass: segment frames with fallback twist references; then calibrate the clip-bone twist axes.
    // Calibration and mean offsets need no more than a few hundred frames: long clips are sampled evenly.
    std::vector<size_t> samples;
    for (size_t f = 0, stride = std::max<size_t>(1, F / 240); f < F; f += stride) samples.push_back(f);
    std::vector<FrameSolve> solves(samples.size());
    {
        Retargeter r0(lm, body, cal, false);
        for (size_t i = 0; i < samples.size(); ++i) solves[i] = r0.solve(samples[i], i ? &solves[i - 1] : nullptr);
    }
    if (levels.hasToes) splayToes(solves, samples, body);
    if (lm.hasRotations) calibrateTwists(lm, solves, samples, cal);

    // 4. The body's offsets from the clip's mean geometry.
    if (ctx.isCancelled()) return Error::cancelled();
    fitBodyOffsets(lm, solves, samples, levels, body);
    body.soleHeight = std::max(0.02, levels.ankleLow - levels.floorZ);
    char buf[160];
    std::snprintf(buf, sizeof buf, "segment lengths of clip %s (height about %.2f m)", clip.name.c_str(), heightEst);
    body.source = buf;
    // The toe and hand directions the solver aimed with were the first-pass body's; solve once more with the final
    // offsets so that FK reproduces the clip.
    Retargeter r2(lm, body, cal, true);
    RetargetResult out;
    out.motion.frames.resize(F);
    FrameSolve prev;
    for (size_t f = 0; f < F; ++f) {
        prev = r2.solve(f, f ? &prev : nullptr);
        out.motion.frames[f] = prev.posture;
    }
    fitHeelMarkers(lm, out.motion.frames, body);
    out.motion.body = body;
    out.motion.frameTime = lm.frameTime;
    out.motion.name = clip.name;
    out.motion.source = clip.source;

    // 5. Report: joint-position error and range-of-motion excursions.
    out.report = measureRetargetError(out.motion, lm);
    countRangeExcess(out.motion, out.report);
    char msg[200];
    std::snprintf(msg, sizeof msg,
                  "%s: retargeted %zu frames onto the DHM, joint-position RMS %.2f mm, max %.2f mm over %d points",
                  clip.name.c_str(), F, out.report.rmsError * 1000, out.report.maxError * 1000,
                  out.report.pointsCompared);
    ctx.debug(msg);
    out.landmarks = std::move(lm);
    return out;
}

} // namespace host
