// The stance foot once it is flat on the ground: its yaw held by the stance hip's rotation, or pivoting about its one
// point on the ground as it rolls over the forefoot (the method: docs/design/walk.md, "Forefoot pivot").
#include "walk/walker.h"

#include <cmath>

namespace host::walkdetail {

void Walker::prepareClipFootYaw() {
    for (Side lead : {Side::Left, Side::Right}) {
        const size_t l = size_t(WalkReference::li(lead));
        for (int i = 0; i <= FRAMES_PER_STEP; ++i) {
            DhmPosture q{};
            for (int d = 3; d < DHM_DOFS; ++d) q[size_t(d)] = m_ref.valueAt(lead, d, i);
            m_clipFootYaw[l][size_t(i)] = footYaw(legPose(m_body, q), lead, m_geo); // q[3] is relative to the heading
        }
    }
}

// The clip's stance foot turns while it rolls over its forefoot (by 5-15° between heel rise and toe-off on
// the Bandai clips); a foot whose yaw is held there bends the stance hip's rotation away from the clip's by as much.
// With the heel and the other forefoot point clear of the ground, the one point left on it is a pivot: the foot's
// yaw follows the clip's change since the pivot began (relative to the heading, so the heading's turn stays with the
// hip), and that point keeps its place.
DhmPose Walker::standFlat(DhmPosture& q, Side stance, PlantedFoot& foot, int frame) const {
    const double clipYaw = m_clipFootYaw[size_t(WalkReference::li(stance))][size_t(frame)];
    // One forefoot point carries, the heel and the other are clear of their plants.
    auto pivots = [&](const DhmPose& p, const PlantedFoot& f) {
        const int c = f.carrier, other = c == BALL ? TIP : BALL;
        const auto sole = solePoints(p, stance, m_geo);
        return (c == BALL || c == TIP) && f.touched[size_t(c)] && sole[HEEL].z - f.sole[HEEL].z > PIVOT_CLEAR &&
               sole[size_t(other)].z - f.sole[size_t(other)].z > PIVOT_CLEAR;
    };
    // The points off the ground will touch down where the pivot has turned them: on the walk points beneath them
    // then, not at the height their plant had in the flat foot's layout.
    auto replant = [&](const DhmPose& p, PlantedFoot& f) {
        const auto sole = solePoints(p, stance, m_geo);
        for (int i = 0; i < 3; ++i)
            if (i != f.carrier)
                if (const auto g = m_query.surfaceHeight(sole[size_t(i)], 0.03, 0.05, 0.05)) f.sole[size_t(i)].z = *g;
    };
    int twistedAbout = -1; // the sole point the foot twisted about in this frame, or -1
    if (m_cfg.stanceFootTwist && std::isnan(foot.pivotYaw)) {
        // Flat on the floor, the foot twists about the sole point that carries it as the clip's foot turns since it
        // came flat (relative to the heading, so the heading's turn stays with the hip): the carrier keeps its
        // place, the other plants turn about it and rest on the walk points beneath.
        if (std::isnan(foot.twistYaw)) {
            foot.twistYaw = foot.yaw, foot.twistClipYaw = clipYaw;
        } else {
            const double yaw = foot.twistYaw + wrapPi(clipYaw - foot.twistClipYaw), by = wrapPi(yaw - foot.yaw);
            // About the point on the ground: the sole point lowest above the walk points beneath it (the heel
            // early in stance, the ball once the heel rises), as the foot stands with its yaw held.
            int about = -1;
            if (std::abs(by) > 1e-9) {
                DhmPosture x = q;
                PlantedFoot held = foot;
                const auto sole = solePoints(standOnFoot(m_body, x, stance, held, m_geo, true), stance, m_geo);
                double lowest = 1e9;
                for (int i : {HEEL, BALL, TIP}) {
                    const auto g = m_query.surfaceHeight(sole[size_t(i)], 0.03, 0.05, 0.05);
                    const double h = sole[size_t(i)].z - (g ? *g : held.sole[size_t(i)].z);
                    if (h < lowest - 1e-4) lowest = h, about = i;
                }
            }
            if (about >= 0) {
                const glm::dvec3 c = foot.sole[size_t(about)];
                const double cs = std::cos(by), sn = std::sin(by);
                for (int i = 0; i < 3; ++i) {
                    if (i == about) continue;
                    glm::dvec3& p = foot.sole[size_t(i)];
                    const glm::dvec3 r = p - c;
                    p = glm::dvec3(c.x + cs * r.x - sn * r.y, c.y + sn * r.x + cs * r.y, p.z);
                    if (const auto g = m_query.surfaceHeight(p, 0.03, 0.05, 0.05)) p.z = *g;
                }
                foot.yaw = yaw;
                twistedAbout = about;
            }
        }
    }
    if (!std::isnan(foot.pivotYaw)) {
        // Pivoting since the frame before: turned as the clip's foot has turned since the pivot began, while that
        // still leaves one point on the ground.
        DhmPosture x = q;
        PlantedFoot turned = foot;
        turned.yaw = turned.pivotYaw + wrapPi(clipYaw - turned.pivotClipYaw);
        const DhmPose p = standOnFoot(m_body, x, stance, turned, m_geo, true);
        if (pivots(p, turned)) {
            replant(p, turned);
            foot = turned;
            q = x;
            return p;
        }
        foot.pivotYaw = foot.pivotClipYaw = std::numeric_limits<double>::quiet_NaN(); // held at the last yaw
    }
    const DhmPose p = standOnFoot(m_body, q, stance, foot, m_geo, true);
    if (twistedAbout >= 0) {
        // The plants follow the foot as it now stands (its yaw as the hip reached it), so that the body does not
        // jump when the carrier passes from one point to another.
        const auto sole = solePoints(p, stance, m_geo);
        for (int i = 0; i < 3; ++i)
            if (i != twistedAbout)
                foot.sole[size_t(i)].x = sole[size_t(i)].x, foot.sole[size_t(i)].y = sole[size_t(i)].y;
    }
    if (pivots(p, foot)) {
        foot.pivotYaw = foot.yaw, foot.pivotClipYaw = clipYaw;
        replant(p, foot);
    }
    return p;
}

} // namespace host::walkdetail
