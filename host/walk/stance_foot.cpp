// The stance foot once it is flat on the ground: its yaw held by the stance hip's rotation, or pivoting about its one
// point on the ground as it rolls over the forefoot (the method: docs/design/walk.md, "Forefoot pivot").
#include "walk/walker.h"

#include <algorithm>
#include <cmath>
#include <vector>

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

// The heights of a pose's stance sole points above the walk points beneath them as the walk metrics find them
// (computeWalkMetrics' look-up), metres; a point over no walk points (a gap in the scan) is not on the ground there.
std::array<double, 3> Walker::soleHeights(const DhmPose& p, Side stance) const {
    const auto sole = solePoints(p, stance, m_geo);
    std::array<double, 3> h{};
    for (int i : {HEEL, BALL, TIP}) {
        const auto g = m_query.contactHeight(sole[size_t(i)]);
        h[size_t(i)] = g ? sole[size_t(i)].z - *g : std::numeric_limits<double>::infinity();
    }
    return h;
}

// Before the stance foot comes flat, its forefoot plants are read at the flat foot's layout place (plantFoot), and a
// point that touches down keeps that height where it touches, a few millimetres off that place. There the highest walk
// point within 3 cm may differ by centimetres: on office-small (3 M points, room C to room D with the twisting stance
// foot) one walk point 2.8 cm above the floor lay 30 mm from the layout place of a stance toe tip and over 31 mm from
// where the tip touched down; the tip's plant kept its height, the foot came flat on it, pivoted about it and stood
// 5-28 mm above the floor through its stance. A touched forefoot plant more than the contact band above the walk points
// beneath its sole point as the walk metrics find them (soleHeights) is lowered onto them. Returns whether one was.
// The heel's plant is its footprint's, and a flat foot's plants stay as its touch-down left them: with the heel's
// lowered too, the held walk corridor to mezzanine went from 3.0 to 5.0 mm penetration (two steps up the flight).
bool Walker::lowerRaisedPlants(const DhmPose& p, Side stance, PlantedFoot& foot) const {
    const auto sole = solePoints(p, stance, m_geo);
    const auto h = soleHeights(p, stance);
    bool lowered = false;
    for (int i : {BALL, TIP}) {
        if (!foot.touched[size_t(i)] || !std::isfinite(h[size_t(i)])) continue;
        const double ground = sole[size_t(i)].z - h[size_t(i)];
        if (foot.sole[size_t(i)].z - ground > TOUCH_BAND) foot.sole[size_t(i)].z = ground, lowered = true;
    }
    return lowered;
}

// A level stance foot's heel plant is its footprint and its ball and tip plants the walk points near their layout
// places; a point with no walk point within the metrics' 3 cm (a coarse model's points lie a voxel apart) was planted
// at the heel's height, off the line of the others: on office-small at its default density the ball's walk point lay
// 2.1 mm above the heel's and the tip's plants, and the flat foot rocked ball -> tip -> heel. Such a point's plant lies
// on one sole line fitted (least squares along the foot) to the heel's plant and the top layer of the walk points
// under the foot (its length, the metrics' 3 cm either side), where the fit holds (two places along the foot at least
// 3 cm apart, points within 4 mm of the line) and is level (tilted under 2.5 degrees, the local plane's level rule,
// WalkPointQuery::localSurfaceHeight): across a ramp's foot the line through floor and ramp points fitted within 4 mm
// and put a toe tip over no walk point under the 1:6 ramp (the ramps scene, 17.5 mm penetration). A line, not a plane:
// the heel, ball and tip lie nearly on one line, so the points' spread across the foot does not constrain a plane's
// roll. The pin leg's guard (HEEL_SINK) and lowerRaisedPlants read only points over walk points, so they keep these
// plants as they are.
void Walker::planeMissingPlants(PlantedFoot& foot) const {
    std::array<bool, 3> missing{};
    bool any = false;
    for (int i : {BALL, TIP}) {
        missing[size_t(i)] = !m_query.contactHeight(foot.sole[size_t(i)]);
        any = any || missing[size_t(i)];
    }
    if (!any) return;
    const glm::dvec3 heel = foot.sole[HEEL];
    glm::dvec2 f(foot.sole[TIP].x - heel.x, foot.sole[TIP].y - heel.y);
    const double len = glm::length(f);
    if (!(len > 0.05)) return;
    f /= len;
    const glm::dvec2 c = glm::dvec2(heel) + 0.5 * len * f;
    // The top layer: within a 20-degree slope over the foot's length of the heel's plant, a centimetre for noise.
    const double band = 0.36397 * (len + 0.03) + 0.01;
    std::vector<glm::dvec2> s{{0.0, heel.z}}; // (along the foot from the heel, height)
    const auto& g = m_query.grid();
    g.forEachInStrip(c.x, c.y, f.x, f.y, 0.5 * len + 0.03, 0.03, heel.z - band, heel.z + band, [&](uint32_t k) {
        const glm::vec3& q = g.point(k);
        s.push_back({(double(q.x) - heel.x) * f.x + (double(q.y) - heel.y) * f.y, double(q.z)});
    });
    double su = 0, sz = 0, suu = 0, suz = 0, lo = 1e9, hi = -1e9;
    for (const auto& v : s)
        su += v.x, sz += v.y, suu += v.x * v.x, suz += v.x * v.y, lo = std::min(lo, v.x), hi = std::max(hi, v.x);
    const double n = double(s.size());
    const double den = n * suu - su * su;
    if (s.size() < 2 || hi - lo < 0.03 || !(den > 1e-12)) return;
    const double b = (n * suz - su * sz) / den, a = (sz - b * su) / n;
    if (std::abs(b) > 0.0437) return;
    for (const auto& v : s)
        if (std::abs(a + b * v.x - v.y) > 0.004) return;
    for (int i : {BALL, TIP}) {
        if (!missing[size_t(i)] || foot.touched[size_t(i)]) continue;
        const glm::dvec3& p = foot.sole[size_t(i)];
        foot.sole[size_t(i)].z = a + b * ((p.x - heel.x) * f.x + (p.y - heel.y) * f.y);
    }
}

// Flat on the floor, the foot twists about the sole point that carries it: that point keeps its place, the other
// plants turn about it and rest on the walk points beneath. Which point carries is the walk metrics' rule
// (loadedSolePoint) on the pose the turned foot reaches, not on the pose before the turn: on a scanned floor a flat
// foot's heel and ball lie within a fraction of a millimetre of the walk points, and the walk points beneath a turned
// plant may be that much higher or lower than beneath the plant before, which hands the load from one point to the
// other. A turn about a point that then does not carry drags the one that does over the floor (0.3-0.9 mm a frame on
// the office). So the turn is tried about each point that may carry, the one that carries the foot held at its yaw
// first, and the first whose turned pose it carries is taken; where none carries its own turn, the foot holds its yaw
// in this frame and catches up with the clip's turn in a later one.
//
// Every placement here is standOnFoot's on the same posture: the legs posed at the origin, the stance hip's rotation
// turned to the held yaw or to `to`, then the body rested on the plants. The first two stages are the same for each
// placement at one yaw, so they run once per yaw and each placement rests a copy (the same values as standOnFoot's).
DhmPose Walker::twistStanceFoot(DhmPosture& q, Side stance, PlantedFoot& foot, double to) const {
    foot.twistTo = to;
    const double by = wrapPi(to - foot.yaw);
    DhmPosture atOrigin = q;
    atOrigin[0] = atOrigin[1] = atOrigin[2] = 0;
    const DhmPose origin = legPose(m_body, atOrigin);
    // The posture and pose at the origin with the foot's yaw held at `yaw` (standOnFoot's correctYaw).
    auto yawed = [&](double yaw, DhmPosture& x, DhmPose& p) {
        x = atOrigin, p = origin;
        holdFootYaw(m_body, x, stance, yaw, m_geo, p);
    };
    DhmPosture heldAt;
    DhmPose heldAtPose;
    yawed(foot.yaw, heldAt, heldAtPose);
    // standOnFoot(m_body, x, stance, f, m_geo, true) for x = q and f's yaw that of `at`.
    auto stand = [&](const DhmPosture& at, const DhmPose& atPose, DhmPosture& x, PlantedFoot& f) {
        x = at;
        DhmPose p = atPose;
        restOnFootTracked(p, x, stance, f, m_geo);
        return p;
    };
    DhmPosture held;
    PlantedFoot heldFoot = foot;
    heldFoot.twistedAbout = -1;
    DhmPose heldPose = stand(heldAt, heldAtPose, held, heldFoot);
    if (std::abs(by) <= 1e-9) {
        foot = heldFoot, q = held;
        return heldPose;
    }
    auto h = soleHeights(heldPose, stance);
    int first = loadedSolePoint(h);
    if (first < 0) first = int(std::min_element(h.begin(), h.end()) - h.begin());
    // The point that carries may not have touched down yet: its plant is the height read where the turn left it, and
    // the walk points beneath it where it now is may lie higher. On office-small (3 M points, room A to room C) the
    // ball of a foot twisting about its heel moved 0.1 mm between two frames, the metrics' look-up under it took a
    // walk point 5.5 mm above the floor at the edge of its 3 cm disc, and the foot, turned about the ball at its plant
    // on the floor, stood 2.6-5.5 mm under that point. Such a plant is raised onto the walk points beneath it (up to
    // 5 cm; a few passes, each raising one plant, as the load may pass to another).
    for (int pass = 0; pass < 3; ++pass) {
        const double below = -h[size_t(first)];
        if (heldFoot.touched[size_t(first)] || !(below > TOUCH_BAND && below < 0.05)) break;
        foot.sole[size_t(first)].z += below;
        heldFoot = foot, heldFoot.twistedAbout = -1;
        heldPose = stand(heldAt, heldAtPose, held, heldFoot);
        h = soleHeights(heldPose, stance);
        first = loadedSolePoint(h);
        if (first < 0) first = int(std::min_element(h.begin(), h.end()) - h.begin());
    }
    std::array<int, 3> order{first, first == HEEL ? BALL : HEEL, first == TIP ? BALL : TIP};
    if (h[size_t(order[2])] < h[size_t(order[1])]) std::swap(order[1], order[2]);
    DhmPosture turnedAt;
    DhmPose turnedAtPose;
    bool turnedYawed = false;
    for (const int about : order) {
        if (about != first && !(heldFoot.touched[size_t(about)] && h[size_t(about)] < TOUCH_BAND)) continue;
        PlantedFoot turned = foot;
        const glm::dvec3 c = turned.sole[size_t(about)];
        const double cs = std::cos(by), sn = std::sin(by);
        for (int i = 0; i < 3; ++i) {
            if (i == about) continue;
            glm::dvec3& pl = turned.sole[size_t(i)];
            const glm::dvec3 r = pl - c;
            pl = glm::dvec3(c.x + cs * r.x - sn * r.y, c.y + sn * r.x + cs * r.y, pl.z);
            if (const auto g = m_query.surfaceHeight(pl, 0.03, 0.05, 0.05)) pl.z = *g;
        }
        turned.yaw = to;
        turned.twistedAbout = about;
        if (!turnedYawed) yawed(to, turnedAt, turnedAtPose), turnedYawed = true;
        DhmPosture x;
        const DhmPose p = stand(turnedAt, turnedAtPose, x, turned);
        const int loaded = loadedSolePoint(soleHeights(p, stance));
        if (loaded != about && !(loaded < 0 && about == first)) continue;
        // The plants follow the foot as it now stands (its yaw as the hip reached it), so that the body does not
        // jump when the load passes from one point to another.
        const auto sole = solePoints(p, stance, m_geo);
        for (int i = 0; i < 3; ++i)
            if (i != about) turned.sole[size_t(i)].x = sole[size_t(i)].x, turned.sole[size_t(i)].y = sole[size_t(i)].y;
        foot = turned, q = x;
        return p;
    }
    foot = heldFoot, q = held;
    return heldPose;
}

bool Walker::pivotsOnForefoot(const DhmPose& p, Side stance, const PlantedFoot& f) const {
    const int c = f.carrier, other = c == BALL ? TIP : BALL;
    const auto sole = solePoints(p, stance, m_geo);
    return (c == BALL || c == TIP) && f.touched[size_t(c)] && sole[HEEL].z - f.sole[HEEL].z > PIVOT_CLEAR &&
           sole[size_t(other)].z - f.sole[size_t(other)].z > PIVOT_CLEAR;
}

// The clip's stance foot turns while it rolls over its forefoot (by 5-15° between heel rise and toe-off on
// the Bandai clips); a foot whose yaw is held there bends the stance hip's rotation away from the clip's by as much.
// With the heel and the other forefoot point clear of the ground, the one point left on it is a pivot: the foot's
// yaw follows the clip's change since the pivot began (relative to the heading, so the heading's turn stays with the
// hip), and that point keeps its place.
DhmPose Walker::standFlat(DhmPosture& q, Side stance, PlantedFoot& foot, int frame, bool twist) const {
    const double clipYaw = m_clipFootYaw[size_t(WalkReference::li(stance))][size_t(frame)];
    auto pivots = [&](const DhmPose& p, const PlantedFoot& f) { return pivotsOnForefoot(p, stance, f); };
    // The points off the ground will touch down where the pivot has turned them: on the walk points beneath them
    // then, not at the height their plant had in the flat foot's layout.
    auto replant = [&](const DhmPose& p, PlantedFoot& f) {
        const auto sole = solePoints(p, stance, m_geo);
        for (int i = 0; i < 3; ++i)
            if (i != f.carrier)
                if (const auto g = m_query.surfaceHeight(sole[size_t(i)], 0.03, 0.05, 0.05)) f.sole[size_t(i)].z = *g;
    };
    foot.twistTo = std::numeric_limits<double>::quiet_NaN();
    if (!std::isnan(foot.pivotYaw)) {
        // Pivoting since the frame before: turned as the clip's foot has turned since the pivot began, while that
        // still leaves one point on the ground.
        DhmPosture x = q;
        PlantedFoot turned = foot;
        turned.yaw = turned.pivotYaw + wrapPi(clipYaw - turned.pivotClipYaw);
        turned.twistedAbout = -1; // on its pivot
        const DhmPose p = standOnFoot(m_body, x, stance, turned, m_geo, true);
        if (pivots(p, turned)) {
            replant(p, turned);
            foot = turned;
            q = x;
            return p;
        }
        foot.pivotYaw = foot.pivotClipYaw = std::numeric_limits<double>::quiet_NaN(); // held at the last yaw
    } else if (twist && std::isnan(foot.twistYaw)) {
        foot.twistYaw = foot.yaw, foot.twistClipYaw = clipYaw;
    } else if (twist) {
        // Flat on the floor, the foot twists as the clip's foot turns since it came flat (relative to the heading,
        // so the heading's turn stays with the hip).
        const DhmPose p = twistStanceFoot(q, stance, foot, foot.twistYaw + wrapPi(clipYaw - foot.twistClipYaw));
        if (pivots(p, foot)) {
            foot.pivotYaw = foot.yaw, foot.pivotClipYaw = clipYaw;
            replant(p, foot);
        }
        return p;
    }
    foot.twistedAbout = -1;
    DhmPose p = standOnFoot(m_body, q, stance, foot, m_geo, true);
    if (pivots(p, foot)) {
        foot.pivotYaw = foot.yaw, foot.pivotClipYaw = clipYaw;
        replant(p, foot);
    }
    return p;
}

} // namespace host::walkdetail
