// Sole points, planted feet, the stance rocker and the analytic leg IK.
#include "walk/legs.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace host::walkdetail {
namespace {
const glm::dvec3 UP(0, 0, 1);

// The leg chain's joints, from the skeleton's tables once: parent, DOF and axes of each point of the left leg
// (the right leg's are the mirrored points, 6 later, and its DOF 7 later).
struct LegChain {
    struct Link {
        int point, parent, firstDof, dofCount;
        glm::dvec3 axis[3];
    };
    Link left[6], right[6];
    LegChain() {
        for (int s = 0; s < 2; ++s)
            for (int k = 0; k < 6; ++k) {
                Link& l = (s == 0 ? left : right)[k];
                l.point = int(DhmPoint::HipL) + 6 * s + k;
                const auto& pi = dhmPointInfo(DhmPoint(l.point));
                l.parent = int(pi.parent), l.firstDof = pi.firstDof, l.dofCount = pi.dofCount;
                for (int d = 0; d < l.dofCount; ++d) l.axis[d] = dhmDofInfo(l.firstDof + d).axis;
            }
    }
};
const LegChain& legChain() {
    static const LegChain chain;
    return chain;
}

// Whether two values have the same bits (a remembered result is reused only for the very inputs it came from).
template <class T> bool sameBits(const T& a, const T& b) {
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// Each link's rotation from its DOF, remembered per thread with the angles it came from: the solvers pose one leg
// many times a frame while changing few of its angles, and a remembered rotation is the one recomputing would give.
// Each DOF's half-angle sine and cosine are remembered too: a link whose angles changed recomputes only those of the
// DOFs that changed (a solver's step in one hip angle, the stance hip's rotation turned to a yaw).
struct LinkRotation {
    double angle[3] = {NAN, NAN, NAN};
    double sn[3] = {NAN, NAN, NAN}, cs[3] = {NAN, NAN, NAN};
    glm::dquat r{1, 0, 0, 0};
};
void poseLeg(const DhmBody& body, const DhmPosture& q, const LegChain::Link* links, DhmPose& pose) {
    thread_local LinkRotation remembered[2][6];
    LinkRotation* memo = remembered[links == legChain().left ? 0 : 1];
    for (int k = 0; k < 6; ++k) {
        const auto& l = links[k];
        const size_t i = size_t(l.point), p = size_t(l.parent);
        pose.position[i] = pose.position[p] + pose.rotation[p] * body.offset[i];
        if (l.dofCount == 0) {
            pose.rotation[i] = pose.rotation[p];
            continue;
        }
        LinkRotation& m = memo[k];
        bool same = true;
        for (int d = 0; d < l.dofCount; ++d) same = same && m.angle[d] == q[size_t(l.firstDof + d)];
        if (!same) {
            glm::dquat r(1, 0, 0, 0);
            for (int d = 0; d < l.dofCount; ++d) {
                const double a = q[size_t(l.firstDof + d)];
                if (!sameBits(a, m.angle[d])) {
                    const double h = 0.5 * a;
                    m.sn[d] = std::sin(h), m.cs[d] = std::cos(h), m.angle[d] = a;
                }
                const double sn = m.sn[d];
                r = r * glm::dquat(m.cs[d], sn * l.axis[d].x, sn * l.axis[d].y, sn * l.axis[d].z);
            }
            m.r = r;
        }
        pose.rotation[i] = pose.rotation[p] * m.r;
    }
}
} // namespace

DhmPose legPose(const DhmBody& body, const DhmPosture& q) {
    DhmPose pose;
    pose.position[0] = glm::dvec3(q[0], q[1], q[2]);
    // The pelvis's rotation (its DOF 3-5), remembered per thread with the angles it came from, as the legs' are.
    thread_local bool pelvisKnown = false;
    thread_local std::array<double, 3> pelvisAngles{};
    thread_local glm::dquat pelvisRotation{1, 0, 0, 0};
    const std::array<double, 3> angles{q[3], q[4], q[5]};
    if (!pelvisKnown || !sameBits(angles, pelvisAngles))
        pelvisKnown = true, pelvisAngles = angles, pelvisRotation = dhmJointRotation(q, DhmPoint::Pelvis);
    pose.rotation[0] = pelvisRotation;
    poseLeg(body, q, legChain().left, pose);
    poseLeg(body, q, legChain().right, pose);
    return pose;
}

void updateLeg(const DhmBody& body, const DhmPosture& q, Side side, DhmPose& pose) {
    poseLeg(body, q, side == Side::Left ? legChain().left : legChain().right, pose);
}

FootGeometry footGeometry(const DhmBody& body) {
    FootGeometry g;
    DhmPosture q{};
    const DhmPose pose = dhmForwardKinematics(body, q);
    const glm::dvec3 heel = pose.position[size_t(DhmPoint::HeelL)];
    const glm::dvec3 toe = pose.position[size_t(DhmPoint::ToeL)];
    const bool hasTip = glm::length(body.offset[size_t(DhmPoint::ToeTipL)]) > 1e-6;
    const glm::dvec3 tip = hasTip ? pose.position[size_t(DhmPoint::ToeTipL)] : toe;
    double sole = pose.position[size_t(DhmPoint::AnkleL)].z - body.soleHeight;
    if (!(body.soleHeight > 0)) sole = std::min({heel.z, toe.z, tip.z});
    for (auto& l : g.lift) {
        l[HEEL] = std::max(0.0, heel.z - sole);
        l[BALL] = std::max(0.0, toe.z - sole);
        l[TIP] = std::max(0.0, tip.z - sole);
    }
    g.offset[HEEL] = glm::dvec2(0);
    g.offset[BALL] = glm::dvec2(toe.x - heel.x, toe.y - heel.y);
    g.offset[TIP] = glm::dvec2(tip.x - heel.x, tip.y - heel.y);
    g.length = std::max(0.05, glm::length(g.offset[TIP]));
    g.neutralYaw = std::atan2(g.offset[BALL].y, g.offset[BALL].x);
    return g;
}

std::array<glm::dvec3, 3> solePoints(const DhmPose& pose, Side side, const FootGeometry& g) {
    const auto P = [&](DhmPoint p) { return size_t(pt(p, side)); };
    const double* lift = g.lift[side == Side::Left ? 0 : 1];
    return {pose.position[P(DhmPoint::HeelL)] - lift[HEEL] * (pose.rotation[P(DhmPoint::HeelL)] * UP),
            pose.position[P(DhmPoint::ToeL)] - lift[BALL] * UP,
            pose.position[P(DhmPoint::ToeTipL)] - lift[TIP] * (pose.rotation[P(DhmPoint::ToeTipL)] * UP)};
}

double footYaw(const DhmPose& pose, Side side, const FootGeometry& g) {
    const glm::dvec3 d =
        pose.position[size_t(pt(DhmPoint::ToeL, side))] - pose.position[size_t(pt(DhmPoint::HeelL, side))];
    // Mirror the neutral offset for the right foot (its y is the left's negated).
    const double neutral = side == Side::Left ? g.neutralYaw : -g.neutralYaw;
    return wrapPi(std::atan2(d.y, d.x) - neutral);
}

PlantedFoot plantFoot(const std::array<glm::dvec3, 3>& sole, double yaw, int fixedPoint, Side side,
                      const FootGeometry& g, const WalkPointQuery* ground) {
    PlantedFoot f;
    f.yaw = yaw;
    const double c = std::cos(yaw), s = std::sin(yaw);
    // The right foot's layout is the left's mirrored in y.
    const double mirror = side == Side::Left ? 1.0 : -1.0;
    auto rot = [&](glm::dvec2 o) {
        o.y *= mirror;
        return glm::dvec3(c * o.x - s * o.y, s * o.x + c * o.y, 0.0);
    };
    const glm::dvec3 heel = sole[size_t(fixedPoint)] - rot(g.offset[fixedPoint]);
    for (int i = 0; i < 3; ++i) {
        glm::dvec3 p = i == fixedPoint ? sole[size_t(i)] : heel + rot(g.offset[i]);
        if (i != fixedPoint) {
            p.z = sole[size_t(fixedPoint)].z;
            if (ground) {
                // The highest walk point within 3 cm and 5 cm of the fixed point's height; where there is none, the
                // local surface (a slope's plane) where a walk point lies within 5 cm (a coarse model's points lie
                // up to two voxels apart) and within what a walk surface up to 20° (a ramp) drops or rises over the
                // distance from the fixed point, with a centimetre for noise. On a 1:6 ramp the toe tip lies 4.4 cm
                // below the heel and a heel resting a few millimetres high put the points under it outside ±5 cm;
                // planted at the heel's height, the tip then carried the foot and the body 5 cm above the ramp (the
                // ramps scene at 2M points, voxel 3.2 cm: the step after the 1:6 ramp's head going down), and on the
                // 1:12 ramp a tip 2 cm high where no point lay within a voxel of it left the next heel 13.5 mm above
                // its footprint. A voxel's reach (the default scan's 9 cm) took points too far away: 19.5 mm deep.
                // On a slope the highest point within 3 cm lies above the surface under p by up to the slope times
                // 3 cm (5 mm on 1:6: with the steps' headings over their strides the stance foot of every other step
                // stood that high on its toe tip, float 5.7 mm). The plant comes three quarters of the way down to
                // the local surface (WalkPointQuery::localSurfaceHeight, the plane of the walk points about p; on a
                // level floor the highest point itself). Planted on the plane itself, the heel and tip of a stance
                // foot on the 1:12 ramp rested on one surface and its loaded point slid 23.7 mm mid-ramp going down
                // (mid-step headings); halfway down, the stance ankle's shift on the 1:6 ramp left its bounds
                // (`test_walk_ramps`, stride headings). At three quarters the ramp walks slip 0.2-2.3 mm with either
                // heading (0.1-4.3 mm on the highest point).
                auto h = ground->surfaceHeight(p, 0.03, 0.05, 0.05);
                if (h) *h += 0.75 * (ground->localSurfaceHeight(p, 0.03, 0.05, 0.05, *h) - *h);
                if (!h) {
                    const double band =
                        std::max(0.05, 0.36397 * glm::length(glm::dvec2(p - sole[size_t(fixedPoint)])) + 0.01);
                    h = ground->localSurfaceHeight(p, 0.05, band, band);
                    // Within a centimetre below the fixed point's height, or 5 mm above it (a level floor with a
                    // gap in its points), the foot lies level at that height, as it did before. A surface higher than
                    // that is a ramp's foot the plant lies over: the ramps preset at its default density, whose
                    // 1:12 ramp's first line of walk points lay 4.5 cm from the toe tip of a foot on the hall floor
                    // before it, left the tip level with the heel 6.5 mm under the ramp; the foot rolled onto that tip
                    // in the next step and sank 5.8 mm into the ramp (the twisting stance foot, stride headings).
                    if (h && *h - p.z < 0.005 && *h - p.z > -0.01) h.reset();
                }
                if (h) p.z = *h;
            }
        }
        f.sole[size_t(i)] = p;
    }
    f.touched[size_t(fixedPoint)] = true;
    f.carrier = fixedPoint;
    return f;
}

namespace {
// The stance hip's rotation that keeps the foot's yaw, on a pose of q at the origin.
void correctStanceYaw(const DhmBody& body, DhmPosture& q, Side stance, double yaw, const FootGeometry& g,
                      DhmPose& pose);
} // namespace

DhmPose standOnFoot(const DhmBody& body, DhmPosture& q, Side stance, PlantedFoot& foot, const FootGeometry& g,
                    bool correctYaw, int* anchor, const WalkPointQuery* ground) {
    q[0] = q[1] = q[2] = 0;
    DhmPose pose = legPose(body, q);
    if (correctYaw) correctStanceYaw(body, q, stance, foot.yaw, g, pose);
    restOnFootTracked(pose, q, stance, foot, g, anchor, ground);
    return pose;
}

int deepestSolePoint(const PlantedFoot& foot, const std::array<glm::dvec3, 3>& sole, double& rise) {
    int best = 0;
    rise = -1e300;
    for (int i = 0; i < 3; ++i) {
        const double z = foot.sole[size_t(i)].z - sole[size_t(i)].z;
        if (z > rise + 1e-12) rise = z, best = i;
    }
    return best;
}

void restOnFootTracked(DhmPose& pose, DhmPosture& q, Side stance, PlantedFoot& foot, const FootGeometry& g, int* anchor,
                       const WalkPointQuery* ground) {
    const auto sole = solePoints(pose, stance, g);
    double bestZ = 0;
    const int best = deepestSolePoint(foot, sole, bestZ);
    // The point the foot twisted about holds it horizontally while it stays on the ground in this placement (a vault
    // that rolls the foot onto its toe tip lifts it: the deepest point holds then).
    const int t = foot.twistedAbout;
    const bool twistHolds =
        t >= 0 && foot.touched[size_t(t)] && sole[size_t(t)].z + bestZ - foot.sole[size_t(t)].z < TOUCH_BAND;
    int h = twistHolds ? t : foot.touched[size_t(best)] ? best : foot.carrier;
    auto pelvisOn = [&](int k) {
        return glm::dvec3(foot.sole[size_t(k)].x - sole[size_t(k)].x, foot.sole[size_t(k)].y - sole[size_t(k)].y,
                          bestZ);
    };
    glm::dvec3 pelvis = pelvisOn(h);
    // One height reference for the foot's contacts: a point is on the ground within the contact band of its plant's
    // height, or of the highest walk point within 3 cm beneath it as the walk metrics find it (a plant may lie a few
    // millimetres under that point: plantFoot lays it three quarters of the way to the local plane), and the touched
    // point the metrics load holds the body horizontally. On office-small (2 M points, mezzanine to room D) the vault
    // rolled a held stance foot onto its toe tip, the deepest point against its plant, while the ball, its plant
    // 2.4 mm under the highest walk point, stood up to 2.8 mm above that plant: on the ground and the lowest point by
    // the metrics, free by the walker's rule, it moved 0.87 mm about the tip (and 0.74 mm more coming down).
    std::array<double, 3> over{1e9, 1e9, 1e9}; // height over the walk points beneath (the metrics' reference)
    if (ground) {
        for (int i = 0; i < 3; ++i)
            if (const auto gz = ground->contactHeight(sole[size_t(i)] + pelvis))
                over[size_t(i)] = sole[size_t(i)].z + bestZ - *gz;
        std::array<double, 3> load{1e9, 1e9, 1e9};
        for (int i = 0; i < 3; ++i)
            if (foot.touched[size_t(i)]) load[size_t(i)] = over[size_t(i)];
        if (const int l = loadedSolePoint(load); !twistHolds && l >= 0 && l != h) pelvis = pelvisOn(h = l);
    }
    q[0] = pelvis.x, q[1] = pelvis.y, q[2] = pelvis.z;
    for (auto& p : pose.position) p += pelvis;
    // Points that come within the contact band touch down where they are; points that rise above it have left the
    // ground and will touch down afresh.
    for (int i = 0; i < 3; ++i) {
        const glm::dvec3 at = sole[size_t(i)] + pelvis;
        const bool onPlant = at.z - foot.sole[size_t(i)].z < TOUCH_BAND,
                   inBand = onPlant || over[size_t(i)] < TOUCH_BAND;
        // On the ground by the walk points only: its plant is no lower than those points or the point itself.
        if (!onPlant && inBand)
            foot.sole[size_t(i)].z = std::max(foot.sole[size_t(i)].z, std::min(at.z, at.z - over[size_t(i)]));
        if (foot.touched[size_t(i)]) {
            if (!inBand && i != best) foot.touched[size_t(i)] = false;
        } else if (inBand) {
            foot.sole[size_t(i)].x = at.x, foot.sole[size_t(i)].y = at.y;
            foot.touched[size_t(i)] = true;
        }
    }
    foot.carrier = best;
    if (anchor) *anchor = best;
}

DhmPose placeOnStance(const DhmBody& body, DhmPosture& q, Side stance, const PlantedFoot& foot, const FootGeometry& g,
                      bool correctYaw, int* anchor) {
    q[0] = q[1] = q[2] = 0;
    DhmPose pose = legPose(body, q);
    if (correctYaw) correctStanceYaw(body, q, stance, foot.yaw, g, pose);
    restOnStance(pose, q, stance, foot, g, anchor);
    return pose;
}

namespace {
void correctStanceYaw(const DhmBody& body, DhmPosture& q, Side stance, double yaw, const FootGeometry& g,
                      DhmPose& pose) {
    // The hip's internal rotation is its last DOF, so a change δ turns the whole leg below it about the thigh's
    // rotation axis a (world). The foot's heel-to-ball vector d turns with it: d(δ) = d∥ + cos δ d⊥ + sin δ (a × d⊥).
    // Its yaw is the target where it is normal to n = (−sin ψ, cos ψ, 0) and points along f = (cos ψ, sin ψ, 0):
    // A cos δ + B sin δ = C, solved exactly; of the two roots, the one pointing forward with the smaller turn.
    const int rot = dof(DhmDof::HipLRotation, stance);
    if (std::abs(wrapPi(footYaw(pose, stance, g) - yaw)) <= 1e-7) return;
    const glm::dvec3 a = glm::normalize(pose.rotation[size_t(pt(DhmPoint::HipL, stance))] * dhmDofInfo(rot).axis);
    const glm::dvec3 d =
        pose.position[size_t(pt(DhmPoint::ToeL, stance))] - pose.position[size_t(pt(DhmPoint::HeelL, stance))];
    const double psi = yaw + (stance == Side::Left ? g.neutralYaw : -g.neutralYaw);
    const glm::dvec3 n(-std::sin(psi), std::cos(psi), 0), f(std::cos(psi), std::sin(psi), 0);
    const glm::dvec3 par = glm::dot(a, d) * a, perp = d - par, w = glm::cross(a, perp);
    const double A = glm::dot(n, perp), B = glm::dot(n, w), C = -glm::dot(n, par), r = std::hypot(A, B);
    if (!(r > 1e-12) || std::abs(C) > r) return; // the foot cannot reach that yaw by the hip's rotation
    const double phi = std::atan2(B, A), delta = std::acos(C / r);
    double best = 0;
    bool found = false;
    for (const double t : {wrapPi(phi + delta), wrapPi(phi - delta)}) {
        const double forward = glm::dot(f, par + std::cos(t) * perp + std::sin(t) * w);
        if (forward > 0 && (!found || std::abs(t) < std::abs(best))) best = t, found = true;
    }
    if (!found) return;
    q[size_t(rot)] += best;
    updateLeg(body, q, stance, pose);
}
} // namespace

void restOnStance(DhmPose& pose, DhmPosture& q, Side stance, const PlantedFoot& foot, const FootGeometry& g,
                  int* anchor) {
    const auto sole = solePoints(pose, stance, g);
    double bestZ = 0;
    const int best = deepestSolePoint(foot, sole, bestZ);
    const glm::dvec3 pelvis = foot.sole[size_t(best)] - sole[size_t(best)];
    q[0] = pelvis.x, q[1] = pelvis.y, q[2] = pelvis.z;
    for (auto& p : pose.position) p += pelvis;
    if (anchor) *anchor = best;
}

void holdFootYaw(const DhmBody& body, DhmPosture& q, Side side, double yaw, const FootGeometry& g, DhmPose& pose) {
    correctStanceYaw(body, q, side, yaw, g, pose);
}

} // namespace host::walkdetail
