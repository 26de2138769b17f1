// The micro level's walk, step by step (see walk.h for the method): its start on the storey walked, the choice of
// each step's mode from the terrain (a stair step where a riser comes within reach, else a level step,
// level_step.cpp; stairs.cpp), the end at the goal or with the reason, and the inputs checked.
#include "walk/walk.h"

#include "walk/legs.h"
#include "walk/reference.h"
#include "walk/spline.h"
#include "walk/walker.h"

#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace host {

using namespace walkdetail;

namespace walkdetail {
void computeWalkMetrics(WalkResult& walk, const GaitReference& reference, const WalkPointQuery& ground,
                        const FootGeometry& geo);
}

namespace walkdetail {

void Walker::prepareNeutralFoot() {
    // The foot laid flat: the neutral posture's foot turned about its heel until the lower of ball and toe tip lies at
    // the heel's height (the calibrated sole points need not lie in one plane in the neutral posture).
    const DhmPosture zero{};
    const DhmPose p = legPose(m_body, zero);
    for (Side s : {Side::Left, Side::Right}) {
        const auto sole = solePoints(p, s, m_geo);
        const int i = s == Side::Left ? 0 : 1;
        const glm::dvec3 low = sole[BALL].z <= sole[TIP].z ? sole[BALL] : sole[TIP];
        const glm::dvec3 d = low - sole[HEEL];
        const double along = std::hypot(d.x, d.y);
        const double pitch = std::atan2(-d.z, along);                     // toe up by this much lays the foot flat
        const glm::dvec3 axis = glm::normalize(glm::dvec3(d.y, -d.x, 0)); // the foot's right: + turns the toe up
        const glm::dquat r = glm::angleAxis(pitch, axis);
        auto flat = [&](const glm::dvec3& x) { return r * (x - sole[HEEL]); };
        m_neutralAnkle[i] = flat(p.position[size_t(pt(DhmPoint::AnkleL, s))]);
        m_neutralToe[i] = flat(p.position[size_t(pt(DhmPoint::ToeL, s))]);
        m_neutralBall[i] = flat(sole[BALL]);
        m_neutralTip[i] = flat(sole[TIP]);
    }
}

double Walker::arcOf(const glm::dvec3& p) const {
    return m_floor->projectNear(p, m_arc - 1.5, m_arc + 3.0);
}

Status Walker::start(const Polyline& path, const Polyline& floorLine, WalkResult& out) {
    m_floor = &floorLine;
    m_arc = 0;
    m_terrain = analyseTerrain(TerrainConfig{}, floorLine, m_query);
    m_stance = m_cfg.firstLeading;
    const glm::dvec3 s0 = path.p.front();
    const glm::dvec3 ahead = path.at(std::min(path.length(), m_ref.stride));
    m_heading = std::atan2(ahead.y - s0.y, ahead.x - s0.x);
    DhmPosture q = m_ref.postureAtPhase(m_stance, 0.0);
    q[3] = m_heading + q[3];
    q[0] = s0.x, q[1] = s0.y, q[2] = 0;
    DhmPose pose = legPose(m_body, q);
    // The leading heel rests on the walk points below; the body (and with it the
    // trailing foot, planted around its lowest sole point) moves with it.
    // The storey is the trajectory's own: the floor line's height at the start, never a surface overhead. Where the
    // scan has no walk points right under the heel (the blind spot under a scanner station), the nearest walk points
    // of that storey within 1 m give the height, and failing those the floor line itself. The feet then stand where
    // the scan saw no floor (the walk metrics count the first stance unsupported), and the start reports that as its
    // fallback: the office's truth pair from 12,6,0 starts under the station there, 0.3-0.45 m from the nearest walk
    // point.
    double dz = 0;
    {
        glm::dvec3 p = solePoints(pose, m_stance, m_geo)[HEEL];
        p.z = floorLine.p.front().z;
        std::optional<double> h = ground(p, 0.3, 0.3);
        double within = 0;
        for (double r = 0.1; !h && r <= 1.0; r += 0.15) h = m_query.surfaceHeight(p, r, 0.3, 0.3), within = r;
        if (!h)
            return Error::badInput("no walk-surface points within 1 m of the start's first heel at (" +
                                   std::to_string(p.x) + ", " + std::to_string(p.y) + ", " + std::to_string(p.z) +
                                   ") (model-local metres), on the storey the trajectory starts on");
        dz = *h - solePoints(pose, m_stance, m_geo)[HEEL].z;
        if (within > 0) {
            char buf[48];
            std::snprintf(buf, sizeof buf, "%.2f m", within);
            out.startFallback = "no walk points under the start's first heel (a gap in the walk surface, such as the "
                                "blind disc under a scanner station); the floor assumed at the height of the walk "
                                "points within " +
                                std::string(buf);
            m_ctx.warn("walk: start: " + out.startFallback);
            out.metrics.fallbacks++;
        }
    }
    for (Side s : {m_stance, other(m_stance)}) {
        auto sole = solePoints(pose, s, m_geo);
        for (auto& x : sole) x.z += dz;
        int low = HEEL;
        if (s != m_stance) {
            for (int i = 0; i < 3; ++i)
                if (sole[size_t(i)].z < sole[size_t(low)].z) low = i;
            if (const auto h = ground(sole[size_t(low)], 0.3, 0.3)) sole[size_t(low)].z = *h;
        }
        m_feet[s == Side::Left ? 0 : 1] = plantFoot(sole, footYaw(pose, s, m_geo), low, s, m_geo, &m_query);
    }
    placeOnStance(m_body, q, m_stance, m_feet[m_stance == Side::Left ? 0 : 1], m_geo, false);
    pose = legPose(m_body, q);
    pinLeg(q, other(m_stance), pose, m_feet[m_stance == Side::Left ? 1 : 0]);
    out.motion.frames.push_back(q);
    out.stepOfFrame.push_back(-1);
    out.phaseOfFrame.push_back(0.0);
    out.headingOfFrame.push_back(m_heading);
    for (Side s : {m_stance, other(m_stance)}) {
        Footprint f;
        f.side = s;
        f.step = -1;
        f.frame = 0;
        f.heel = m_feet[s == Side::Left ? 0 : 1].sole[HEEL];
        f.yaw = m_feet[s == Side::Left ? 0 : 1].yaw;
        f.searched = f.heel;
        out.footprints.push_back(f);
    }
    return Ok{};
}

// One stair footprint: the swing heel at arc length `sh` of the floor line, beside it by half the step width, on
// segment `onSeg`'s height, moved along the walking direction until the sole fits its tread; `riser` crossed.
StairPlan Walker::stairPlanAt(const Polyline& path, double sh, int onSeg, double riser) const {
    const Terrain& T = m_terrain;
    const double L = m_geo.length;
    const double sideSign = m_stance == Side::Left ? -1.0 : 1.0; // the swing foot's side
    StairPlan plan;
    // The step's heading: the floor line's direction from the stance heel to half a foot past the planned heel, the
    // way the body goes over the step. Over the 5 cm about the planned heel alone it took the graph's bends at a
    // coarse scan's flight: office-small's route at its default density turns by 40 degrees within 0.4 m at the head
    // of the lower flight, a foot put on the landing there 13 degrees off the flight, and the hip could not hold it to
    // its yaw as the body turned down the flight (the trailing foot let go at 4 % of the step, 145 mm into the
    // landing's edge).
    const double ds = std::max(0.05, 0.5 * L);
    const double sFrom = std::min(sh - ds, arcOf(m_feet[m_stance == Side::Left ? 0 : 1].sole[HEEL]));
    const glm::dvec3 a = m_floor->at(std::max(0.0, sFrom)), b = m_floor->at(std::min(path.length(), sh + ds));
    double heading = std::atan2(b.y - a.y, b.x - a.x);
    heading = m_heading + std::clamp(wrapPi(heading - m_heading), -m_cfg.maxTurnPerStep, m_cfg.maxTurnPerStep);
    const glm::dvec3 nrm(-std::sin(heading), std::cos(heading), 0);
    glm::dvec3 heel = m_floor->at(sh) + nrm * (0.5 * sideSign * m_ref.stepWidth);
    heel.z = T.segments[size_t(onSeg)].zAt(sh);
    // The sole on the tread: heel and ball over walk points of its height, and under no sole point (within the
    // 3 cm the walk metrics look) a walk point higher than the sole by more than 4 mm: not the next riser's top
    // going up, nor the tread behind going down, nor the raised points along a riser's foot. The profile puts a
    // riser within a few centimetres of its place, so the foot moves along the walking direction by up to 12 cm,
    // nearest first, until it fits; the sole then rests on the highest walk point under it.
    const glm::dvec3 f(std::cos(heading), std::sin(heading), 0);
    const int si = m_stance == Side::Left ? 1 : 0;
    auto local = [&](const glm::dvec3& v) { return f * v.x + nrm * v.y; };
    auto soleAt = [&](const glm::dvec3& h) {
        return std::array<glm::dvec3, 3>{h, h + local(m_neutralBall[si]), h + local(m_neutralTip[si])};
    };
    // The height the sole rests at, or nullopt where it does not fit. A sole point is over the tread where a walk
    // point within 2 cm of the tread's height lies within 5 cm of the heel or 3.5 cm of the ball or the toe tip;
    // the sole rests on the highest walk point within the walk metrics' 3 cm of a sole point (the wider window
    // only where none is that near). The heel's 5 cm reached the raised points along the foot of the riser
    // behind going down (3.5 cm from the heel) and a tread's high points beyond the metrics' reach going up: the
    // sole rested 4 to 5 mm above the points under heel and ball.
    // Where the walk points lie further apart than those discs are wide (one voxel centroid per 14 cm cell at
    // office-small's default density), the discs reach half a voxel's diagonal (a cell's centre to its corners,
    // where the centroids lie near their cells' centres), so that the search along the walking direction can fit the
    // foot at any lateral offset (a 3.5 cm disc covers a fifth of a 14 cm cell, and on office-small's upper flight five
    // footprints in a row found no place and took the planned one, the toe tip 3.5 cm into the next riser).
    const double spread = M_SQRT1_2 * m_query.grid().voxelSize();
    const double heelReach = std::max(0.05, spread), soleReach = std::max(0.035, spread);
    auto fits = [&](const glm::dvec3& h, bool needHeel, bool level) -> std::optional<double> {
        const auto sole = soleAt(h);
        double top = -1e300, topWide = -1e300, low = 1e300;
        bool ballNear = false;
        for (int k = 0; k < 3; ++k) {
            const auto hz = m_query.surfaceHeight(sole[size_t(k)], k == HEEL ? heelReach : soleReach, 0.02, 0.02);
            if (hz)
                topWide = std::max(topWide, *hz);
            else if (k == 1 || (k == HEEL && needHeel))
                return std::nullopt;
            if (const auto near = m_query.surfaceHeight(sole[size_t(k)], 0.03, 0.02, 0.02))
                top = std::max(top, *near), low = std::min(low, *near), ballNear = ballNear || k == BALL;
        }
        if (!(top > -1e299)) top = topWide;
        // Level: the highest walk points near the sole points lie within LEVEL_SPREAD of each other, so that the sole
        // resting on the highest floats over none of them by more (a raised point along the foot of the riser ahead
        // within the toe tip's 3 cm held the sole 6.8 mm over the points under its ball on office-small at 3 M).
        constexpr double LEVEL_SPREAD = 0.004;
        // The sole is level only where the ball, on which the stair foot lands and stands, has a walk point within
        // the metrics' 3 cm, where the discs keep their own size (the walk points no further apart than they are
        // wide): a ball whose only walk point lies between 3 and 3.5 cm, by a tread's nosing, counted as level with
        // the heel, and the foot stood on its ball 6.5 mm short of the nosing with no walk point the metrics see
        // under it (the twisting walk from office-small's mezzanine at 2 M points, 155.55 mm float on tread 3).
        if (level && top - low > LEVEL_SPREAD) return std::nullopt;
        if (level && !ballNear && soleReach <= 0.035) return std::nullopt;
        for (int k = 0; k < 3; ++k) {
            glm::dvec3 x = sole[size_t(k)];
            x.z = top;
            if (m_query.surfaceHeight(x, 0.035, -0.004, 0.35)) return std::nullopt;
        }
        return top;
    };
    // Where no place gives the heel its walk point too (a tread shorter than the foot with its margins, sparse
    // points at the nosing), the nearest place with the ball on the tread and no sole point under a higher one:
    // the heel over the nosing, as people climb, rather than the toe in the riser.
    // First where the sole's points are level under it (fits' `level`), the heel on the tread or over the nosing, then
    // anywhere.
    bool fitted = false;
    for (int pass = 0; pass < 4 && !fitted; ++pass)
        for (int k = 0; k <= 24 && !fitted; ++k) {
            const double d = 0.01 * double((k + 1) / 2) * (k % 2 ? 1.0 : -1.0);
            if (const auto top = fits(heel + f * d, pass % 2 == 0, pass < 2)) {
                heel += f * d;
                heel.z = *top;
                fitted = true;
                if (pass % 2 == 1)
                    plan.note = "no place within 12 cm lets the whole sole rest on this surface clear of the next "
                                "riser; the heel overhangs the nosing";
            }
        }
    if (!fitted) {
        plan.note = "no place within 12 cm lets the whole sole rest on this surface clear of the next riser; "
                    "the planned place taken";
        // Where the tread has too few walk points for the sole to rest on, the foot still keeps clear of the walk
        // points above it: the nearest place within the 12 cm whose sole points lie under no walk point higher by
        // more than 4 mm. The profile puts a riser within a voxel of its place (a tread the scan saw in one column of
        // cells, or none, put back between the risers found); taken at the planned place, the toe tip of a foot on
        // office-small's tread 0.80 m at its default density stood under tread 0.96 m's first walk points, 150 mm
        // into them.
        for (int k = 0; k <= 24; ++k) {
            const double d = 0.01 * double((k + 1) / 2) * (k % 2 ? 1.0 : -1.0);
            const auto sole = soleAt(heel + f * d);
            bool clear = true;
            for (const auto& p : sole) clear = clear && !m_query.surfaceHeight(p, 0.035, -0.004, 0.35).has_value();
            if (clear) {
                heel += f * d;
                if (k > 0)
                    plan.note = "no place within 12 cm lets the whole sole rest on this surface clear of the next "
                                "riser; the nearest place clear of it taken";
                break;
            }
        }
        // The planned place is at the profile's height, which can read a tread low where its walk points are sparse
        // (2.4 cm under tread 0.32 m on office-small's lower flight at its default density, one centroid per 14 cm
        // cell: the ball in the tread's walk points by as much). The sole rises onto the highest walk point within the
        // walk metrics' 3 cm of a sole point that lies above it by more than the 4 mm a fitted sole tolerates and by
        // less than half the smallest riser (one surface to the profile): the tread under it, not the next one. Where
        // the profile's segment slopes under the foot (a tread read across the cells at its back and its nosing, which
        // hold part of a riser), the sole may rise by as much as the segment's line rises over the places tried above
        // the planned one: on office-small's lower flight at its default density the planned heel lay on the line 5.1
        // cm under the walk point of tread 0.48 m 5 mm from the ball, and the ball landed that deep in the tread.
        const GroundSegment& g = T.segments[size_t(onSeg)];
        const double rise = g.zAt(std::clamp(sh + 0.12 + L, g.s0, g.s1)) - heel.z;
        const auto sole = soleAt(heel);
        double top = heel.z;
        for (const auto& p : sole)
            if (const auto hz = m_query.surfaceHeight(p, 0.03, -0.004, std::max(0.5 * TerrainConfig{}.minRiser, rise)))
                top = std::max(top, *hz);
        heel.z = top;
    }
    plan.heel = heel;
    plan.yaw = plan.heading = heading;
    plan.riser = riser;
    plan.last = path.length() - sh < 0.5 * L;
    return plan;
}

std::optional<StairPlan> Walker::planStairStep(const Polyline& path, double& levelCap) {
    levelCap = std::numeric_limits<double>::infinity();
    const Terrain& T = m_terrain;
    if (T.segments.size() < 2) return std::nullopt;
    const int li = m_stance == Side::Left ? 0 : 1;
    const PlantedFoot& sf = m_feet[li];
    const PlantedFoot& tf = m_feet[1 - li];
    const double L = m_geo.length;
    const double sHeel = arcOf(sf.sole[HEEL]);
    int seg = T.segmentAt(sHeel + 0.5 * L);
    // A stance foot whose middle lies past a riser (its toe over the edge of a landing, after a turn there) stands on
    // its heel's surface: the heel is on the height of the segment it is over, not of the tread below the toe (the
    // next stair step went from the landing to the second tread down).
    if (const int atHeel = T.segmentAt(sHeel); atHeel != seg) {
        const double zHeel = sf.sole[HEEL].z, half = 0.5 * TerrainConfig{}.minRiser;
        if (std::abs(T.segments[size_t(atHeel)].zAt(sHeel) - zHeel) < half &&
            std::abs(T.segments[size_t(seg)].zAt(sHeel + 0.5 * L) - zHeel) >= half)
            seg = atHeel;
    }
    const double minLevel = 0.25; // metres: the shortest level step worth taking before a riser
    const GroundSegment& g = T.segments[size_t(seg)];
    // The trailing foot stands across a riser from the stance foot (the step after the top or the bottom of a
    // flight): the swing leg leaves its tread as on the stairs, for a footprint on the stance foot's surface.
    // Only a riser between the two feet counts: on a ramp the feet of one step differ by its slope times the step
    // (5 cm on 1:12, 11 cm on 1:6), and taking that for a riser walked every other step of a ramp as a stair step
    // onto the level, with the sole at a tread's height on the slope (penetration up to 8 cm).
    double dzFeet = sf.sole[HEEL].z - tf.sole[BALL].z;
    {
        // The trailing heel and the stance ball: each well inside its tread (a ball or heel may stand within the
        // profile's few centimetres of a riser).
        const int segTrail = T.segmentAt(arcOf(tf.sole[HEEL])), segStance = T.segmentAt(arcOf(sf.sole[BALL]));
        bool riserBetween = false;
        for (int i = std::min(segTrail, segStance); i < std::max(segTrail, segStance); ++i)
            riserBetween = riserBetween || T.riserAfter[size_t(i)] != 0.0;
        if (!riserBetween) dzFeet = 0;
    }
    // The level room before a riser ends 5 cm short of it: the 3 cm around a sole point in which a walk point counts
    // as under it, and the 2 cm by which the profile may place a riser early or late.
    const double roomEnd = size_t(seg) + 1 < T.segments.size() && T.riserAfter[size_t(seg)] != 0.0
                               ? g.s1 - 0.05
                               : std::numeric_limits<double>::infinity();
    // Going down, a landing between two flights: a level longer than the foot and a level step, with a flight down
    // either side of it.
    auto landingDown = [&](int i) {
        return i > 0 && size_t(i) + 1 < T.segments.size() && T.riserAfter[size_t(i) - 1] < 0.0 &&
               T.riserAfter[size_t(i)] < 0.0 && T.segments[size_t(i)].length() >= L + minLevel;
    };
    // On such a landing the last foot stands at the room's end, so that the step off it is a stair step (its
    // footprint the foot's length and the edge's margins ahead of the stance heel, about 0.35 m, plus the room the
    // stance foot leaves): a level step is worth taking there down to 10 cm of room (chosen, not tuned on these
    // walks). With the 25 cm of other levels, the office's 1.22 m landing left its last foot 21 cm short of the room's
    // end after the 0.64 m step across it, the step off reached 0.575 m ahead of the stance heel, the swing foot
    // travelling 1.215 m from the landing's back, and the swing hip flexed to 41.8 degrees (people's peak 31.2 ± 3.6).
    const double minRoom = landingDown(seg) ? 0.1 : minLevel;
    if (roomEnd - L >= sHeel + minRoom) {
        levelCap = roomEnd - sHeel;
        // The landing's level steps (both feet on it) share the room left evenly, as few as a level step each (half
        // the stride) allows, so that the last one is no shorter than it must be.
        const double room = roomEnd - L - sHeel;
        if (landingDown(seg) && std::abs(dzFeet) < 0.8 * TerrainConfig{}.minRiser)
            levelCap = L + room / std::max(1.0, std::ceil(room / (0.5 * m_ref.stride) - 1e-9));
        if (std::abs(dzFeet) >= 0.8 * TerrainConfig{}.minRiser) {
            const double along = std::min(0.5 * m_ref.stride, room);
            StairPlan plan = stairPlanAt(path, sHeel + along, seg, dzFeet);
            plan.ontoLevel = true;
            return plan;
        }
        return std::nullopt;
    }
    // Step-to: the trailing foot first joins the stance foot on its tread, beside it.
    if (m_cfg.stairPattern == StairPattern::StepTo && std::abs(dzFeet) >= 0.8 * TerrainConfig{}.minRiser) {
        StairPlan plan = stairPlanAt(path, sHeel, seg, dzFeet);
        plan.join = true;
        return plan;
    }
    if (size_t(seg) + 1 >= T.segments.size() || T.riserAfter[size_t(seg)] == 0.0) return std::nullopt;
    // A riser ahead and no room for a level footprint before it: the swing foot goes onto the next tread, centred on
    // it, or 5 cm past the edge of a landing or floor.
    const GroundSegment& next = T.segments[size_t(seg) + 1];
    const bool nextIsTread =
        size_t(seg) + 2 < T.segments.size() && T.riserAfter[size_t(seg) + 1] != 0.0 && next.length() < L + minLevel;
    // Going up, the toe tip stays 3.5 cm short of the next riser (the heel may reach the nosing); going down, the heel
    // stays 3.5 cm clear of the riser behind (the toe may reach the nosing).
    const bool up = T.riserAfter[size_t(seg)] > 0;
    double sh = next.s0 + 0.05;
    if (nextIsTread) sh = up ? std::max(next.s0 - 0.01, next.s1 - 0.035 - L) : next.s0 + 0.035;
    // A flight that leaves the landing in a direction the walker has not yet turned to (a tight turn just before it):
    // the stair footprint, placed at the flight's direction, lies further round than one step turns, and the swing
    // leg cannot reach it (15 cm off after a quarter turn on a top landing, the next treads' feet then 10-13 cm
    // inside theirs). While the stance foot's surface leaves room for a level step that gets on (its toe short of
    // the riser, the heel up to beside the stance heel: a turning step on the spot), the walker turns on the landing
    // first, as people do. Asking for the heel 10 cm past the stance heel left no room after a stance foot that
    // twisted as the clip's (WalkConfig::stanceFootTwist: its heel 3-4 cm further round the turn, 0.5 cm to spare
    // after a quarter turn 0.65 m before the top nosing), and the stair step then turned by 58-62° at once, its
    // footprint 8.6-12.4 cm out of reach (129.8 mm penetration on the next tread, whose foot skipped the one below).
    // The two feet stand on one level when they differ by less than a riser, as for the steps above: a stance foot
    // whose ball lies over the first tread after a turn (its toe past the top nosing) has a riser between it and the
    // trailing heel, and the few tenths of a millimetre between their heights are no riser crossed.
    if (std::abs(dzFeet) < 0.8 * TerrainConfig{}.minRiser && roomEnd - sHeel >= L) {
        // The flight's direction over a foot's length about the planned heel (over 5 cm it read the graph's bends on
        // a coarse scan, and the walker turned on the spot before office-small's lower flight until it stopped).
        const glm::dvec3 a = m_floor->at(std::max(0.0, sh - 0.5 * L)),
                         b = m_floor->at(std::min(path.length(), sh + 0.5 * L));
        if (std::abs(wrapPi(std::atan2(b.y - a.y, b.x - a.x) - m_heading)) > m_cfg.maxTurnPerStep) {
            levelCap = roomEnd - sHeel;
            return std::nullopt;
        }
    }
    StairPlan plan = stairPlanAt(path, sh, seg + 1, T.riserAfter[size_t(seg)]);
    if (next.inferred) {
        plan.heel.z = next.zAt(sh);
        plan.note = "no walk points on this tread (a scan shadow); its height inferred from the flight's risers";
    }
    // Going down onto a tread the foot lands forefoot first, toe down by about the stair gait's ankle at contact
    // (its plantarflexion less the shank's forward lean); the next step lowers the heel. Onto a landing or the floor
    // it lands flat, for the level step that follows.
    plan.ontoTread = nextIsTread;
    if (plan.riser < 0 && nextIsTread) plan.landingPitch = STAIR_LANDING_PITCH;
    return plan;
}

Result<bool> Walker::step(const Polyline& path, const Polyline& goals, WalkResult& out) {
    double levelCap = 0;
    const auto plan = planStairStep(path, levelCap);
    m_levelCap = levelCap;
    auto r = plan ? stairStep(*plan, out) : levelStep(path, goals, out);
    if (r && !out.steps.empty()) {
        const DhmPosture& q = out.motion.frames.back();
        const double floorZ = m_feet[m_stance == Side::Left ? 0 : 1].sole[HEEL].z;
        m_arc = std::max(m_arc, arcOf(glm::dvec3(q[0], q[1], floorZ)));
    }
    return r;
}

} // namespace walkdetail

const char* stepModeName(StepMode m) {
    switch (m) {
    case StepMode::StairsUp:
        return "stairs_up";
    case StepMode::StairsDown:
        return "stairs_down";
    case StepMode::RampUp:
        return "ramp_up";
    case StepMode::RampDown:
        return "ramp_down";
    default:
        return "level";
    }
}

namespace {

// 1. The inputs checked; the stride (m) and cadence (steps/min) walked, the configuration's or else the clip's.
struct WalkPace {
    double stride = 0, cadence = 0;
};
Result<WalkPace> checkWalkInputs(const WalkConfig& cfg, const Trajectory& trajectory, const GaitReference& reference) {
    if (reference.steps.empty()) return Error::badInput("the reference clip has no detected steps");
    bool hasSide[2] = {false, false};
    for (const auto& s : reference.steps) hasSide[s.leading == Side::Left ? 0 : 1] = true;
    if (!hasSide[0] || !hasSide[1])
        return Error::badInput("the reference clip needs steps led by both feet (it has " +
                               std::to_string(reference.steps.size()) + " step(s) of one foot)");
    if (reference.stepCurves[0][size_t(DhmDof::KneeLFlexion)].mean.empty())
        return Error::badInput("the reference clip has no phase curves");
    if (!(cfg.stride >= 0) || cfg.stride > 2.0)
        return Error::badInput("stride " + std::to_string(cfg.stride) + " m is outside (0, 2] m");
    const double stride = cfg.stride > 0 ? cfg.stride : reference.strideLength;
    if (!(stride > 0) || stride > 2.0)
        return Error::badInput("the reference clip's stride " + std::to_string(stride) + " m is outside (0, 2] m");
    if (cfg.stride > 0 && reference.strideLength > 0 &&
        !(cfg.stride >= STRIDE_RATIO_MIN * reference.strideLength &&
          cfg.stride <= STRIDE_RATIO_MAX * reference.strideLength)) {
        char buf[256];
        std::snprintf(buf, sizeof buf,
                      "stride %.3f m is outside the range this gait adapts to, [%.2f, %.2f] m (%.1f to %.1f times "
                      "its clip's %.2f m)",
                      cfg.stride, STRIDE_RATIO_MIN * reference.strideLength, STRIDE_RATIO_MAX * reference.strideLength,
                      STRIDE_RATIO_MIN, STRIDE_RATIO_MAX, reference.strideLength);
        return Error::badInput(buf);
    }
    if (cfg.cadence != 0 && !(cfg.cadence >= 20 && cfg.cadence <= 250))
        return Error::badInput("cadence " + std::to_string(cfg.cadence) + " steps/min is outside [20, 250]");
    const double cadence = cfg.cadence > 0 ? cfg.cadence : reference.cadence;
    if (!(cadence >= 20 && cadence <= 250))
        return Error::badInput("the reference clip's cadence " + std::to_string(cadence) + " steps/min is implausible");
    if (!std::isnan(cfg.stepWidth) && !(cfg.stepWidth >= 0 && cfg.stepWidth <= 0.6))
        return Error::badInput("step width " + std::to_string(cfg.stepWidth) + " m is outside [0, 0.6] m");
    if (!(cfg.footprint.radius > 0 && cfg.footprint.radius <= 1) || !(cfg.footprint.clusterGap > 0) ||
        !(cfg.footprint.shiftStep > 0) || cfg.footprint.maxShifts < 0 || cfg.footprint.maxShifts > 50)
        return Error::badInput("footprint search parameters out of range");
    if (!(cfg.nosingClearance >= 0 && cfg.nosingClearance <= 0.2) || cfg.stallSteps < 1 || cfg.stallSteps > 100)
        return Error::badInput("nosing clearance or stall steps out of range");
    if (cfg.ccdIterations < 1 || cfg.ccdIterations > 1000 || !(cfg.ikTolerance > 0) || !(cfg.maxReachError > 0) ||
        !(cfg.maxTurnPerStep > 0) || !(cfg.headingLateralGain >= 0 && cfg.headingLateralGain <= 1) ||
        !(cfg.minClearance >= 0 && cfg.minClearance <= 0.2) || !(cfg.swingKneeGain >= 0 && cfg.swingKneeGain <= 2) ||
        !(cfg.swingKneeGainShorter >= 0 && cfg.swingKneeGainShorter <= 2))
        return Error::badInput("IK, turn or clearance parameters out of range");
    if (trajectory.points.size() < 2) return Error::badInput("the trajectory has fewer than two points");
    for (const auto& p : trajectory.points)
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            return Error::badInput("the trajectory has a non-finite point");
    return WalkPace{stride, cadence};
}

// The sub-goals, one step apart, with every corner rounded off that turns by more than half of what a step may turn:
// such a sub-goal and its neighbours move halfway towards the mean of their own neighbours, and so on until none turns
// more (at most 500 rounds). A walker aiming at the sub-goals of a sharp corner (a 90° polyline corner: one sub-goal
// turning by 90°, where a step turns by 34° at most) swung 24° past it and came back; on the rounded path the corner
// is an arc that the steps follow, cut inside the corner as people cut it (half the limit: with 90 % of it the swing
// past a 90° corner was still 3°). Smooth trajectories (the route's, a clip's pelvis path) stay as they are. The
// sub-goals keep their arc lengths along the trajectory, by which the walk looks them up.
//
// A sub-goal moves no further than the route left room for: the trajectory's clearance beyond what it promised at its
// nearest point (a route's turn on a stair landing has none to spare: cutting it walked the flight 0.7 m off its
// line), and not at all where the path rises or falls (stairs, ramps). A trajectory without clearances (a clip's
// pelvis path) gives its sub-goals all the room they need.
Polyline walkableGoals(Polyline g, double maxTurn, const Trajectory& trajectory) {
    const size_t n = g.p.size();
    if (n < 3) return g;
    const std::vector<glm::dvec3> original = g.p;
    std::vector<double> room(n, std::numeric_limits<double>::infinity());
    const bool known = trajectory.clearance.size() == trajectory.points.size() &&
                       trajectory.promised.size() == trajectory.points.size() && !trajectory.points.empty();
    for (size_t i = 0; i < n; ++i) {
        if (known) {
            double best = std::numeric_limits<double>::infinity();
            for (size_t k = 0; k < trajectory.points.size(); ++k) {
                const glm::dvec3& q = trajectory.points[k];
                if (std::abs(q.z - g.p[i].z) > 0.5) continue;
                const double d = glm::length(glm::dvec2(q) - glm::dvec2(g.p[i]));
                if (d < best) best = d, room[i] = std::max(0.0, trajectory.clearance[k] - trajectory.promised[k]);
            }
        }
        const double dzPrev = i > 0 ? std::abs(g.p[i].z - g.p[i - 1].z) : 0.0;
        const double dzNext = i + 1 < n ? std::abs(g.p[i + 1].z - g.p[i].z) : 0.0;
        if (std::max(dzPrev, dzNext) > 0.02) room[i] = 0;
    }
    auto turnAt = [&](size_t i) {
        const glm::dvec2 a = glm::dvec2(g.p[i] - g.p[i - 1]), b = glm::dvec2(g.p[i + 1] - g.p[i]);
        return std::abs(std::atan2(a.x * b.y - a.y * b.x, glm::dot(a, b)));
    };
    for (int round = 0; round < 500; ++round) {
        bool any = false;
        std::vector<glm::dvec3> next = g.p;
        for (size_t i = 1; i + 1 < n; ++i) {
            if (turnAt(i) <= 0.5 * maxTurn) continue;
            any = true;
            for (size_t j = std::max<size_t>(1, i - 1); j <= std::min(n - 2, i + 1); ++j) {
                const glm::dvec3 mid = 0.5 * (g.p[j - 1] + g.p[j + 1]);
                next[j] = glm::dvec3(0.5 * (glm::dvec2(g.p[j]) + glm::dvec2(mid)), g.p[j].z);
                const glm::dvec2 moved = glm::dvec2(next[j]) - glm::dvec2(original[j]);
                const double len = glm::length(moved);
                if (len > room[j]) {
                    const glm::dvec2 q = glm::dvec2(original[j]) + moved * (room[j] / len);
                    next[j] = glm::dvec3(q, g.p[j].z);
                }
            }
        }
        g.p = next;
        if (!any) break;
    }
    return g;
}

// The walk-surface point under each pelvis point of the trajectory: its own floor points where it has them.
std::vector<glm::dvec3> floorPointsOf(const Trajectory& trajectory, const WalkPointGrid& grid) {
    std::vector<glm::dvec3> floorPoints = trajectory.floor;
    if (floorPoints.size() != trajectory.points.size()) {
        // A trajectory without its floor points: the floor is the highest walk surface below each pelvis point
        // (within 2 m below it, 0.3 m around it, then 1 m), or the trajectory's default pelvis height below it.
        floorPoints = trajectory.points;
        const WalkPointQuery q(grid);
        for (auto& p : floorPoints) {
            auto h = q.surfaceHeight(p, 0.3, 2.0, 0.0);
            if (!h) h = q.surfaceHeight(p, 1.0, 2.0, 0.0);
            p.z = h ? *h : p.z - TrajectoryConfig{}.pelvisHeight;
        }
    }
    return floorPoints;
}

} // namespace

Result<WalkResult> synthesiseWalk(Context& ctx, const WalkConfig& cfg, const EnvironmentModel& walkPoints,
                                  const Trajectory& trajectory, const GaitReference& reference,
                                  const DhmBody& subject) {
    // The inputs first: a bad stride costs no grid.
    WS_TRY(checkWalkInputs(cfg, trajectory, reference));
    auto grid = WalkPointGrid::build(walkPoints);
    if (!grid) return grid.error();
    return synthesiseWalk(ctx, cfg, *grid, trajectory, reference, subject);
}

Result<WalkResult> synthesiseWalk(Context& ctx, const WalkConfig& cfg, const WalkPointGrid& grid,
                                  const Trajectory& trajectory, const GaitReference& reference,
                                  const DhmBody& subject) {
    ScopedTimer timer(ctx, "micro level");
    // 1. Check the inputs.
    const auto pace = checkWalkInputs(cfg, trajectory, reference);
    if (!pace) return pace.error();
    const double stride = pace->stride, cadence = pace->cadence;

    // 2. What the walk takes from the reference, and the sole as the clip shows it.
    const WalkReference ref = prepareReference(cfg, reference, subject, stride, cadence);
    const FootGeometry geo = calibratedFootGeometry(reference, subject, ref.bodyScale);

    // 3. The trajectory as a polyline, its floor line (the walk-surface point under each pelvis position, which
    // picks the storey walked), and resampled every half stride for the sub-goals.
    const Polyline path = makePolyline(trajectory.points);
    const Polyline floorLine = makePolyline(floorPointsOf(trajectory, grid));
    if (path.length() < 0.5 * stride)
        return Error::badInput("the trajectory (" + std::to_string(path.length()) + " m) is shorter than one step (" +
                               std::to_string(0.5 * stride) + " m)");
    const Polyline goals = walkableGoals(resample(path, 0.5 * stride), cfg.maxTurnPerStep, trajectory);

    // 4. Step by step. The walk ends at the goal, or where it cannot go on (with the reason): no progress along the
    // trajectory for `stallSteps` steps, or more steps than the route can take (its length over 0.3 strides, plus
    // one step per riser on it).
    WalkResult out;
    out.motion.body = subject;
    out.motion.frameTime = ref.stepTime / FRAMES_PER_STEP;
    out.motion.name = "walk";
    out.motion.source =
        "synthesised from " + (reference.motion.name.empty() ? std::string("reference") : reference.motion.name);
    Walker walker(ctx, cfg, grid, ref, subject, geo);
    WS_TRY(walker.start(path, floorLine, out));
    int risers = 0;
    for (double r : walker.terrain().riserAfter) risers += r != 0.0;
    const int bound = int(std::ceil(path.length() / (0.3 * stride))) + risers + 2;
    const int maxSteps = cfg.maxSteps > 0 ? std::min(cfg.maxSteps, bound) : bound;
    double best = walker.progress();
    int sinceProgress = 0;
    for (int k = 0; k < maxSteps; ++k) {
        if (ctx.isCancelled()) return Error::cancelled("walk cancelled");
        auto more = walker.step(path, goals, out);
        if (!more) {
            if (out.steps.empty()) return more.error();
            out.stopReason = more.error().message;
            ctx.warn(more.error().message + "; the walk stops there");
            break;
        }
        ctx.progress("micro level", std::min(1.0, walker.progress() / path.length()));
        if (!*more) {
            out.reachedGoal = true;
            break;
        }
        if (walker.progress() > best + 0.05) {
            best = walker.progress();
            sinceProgress = 0;
        } else if (++sinceProgress >= cfg.stallSteps) {
            out.stopReason = "no progress along the trajectory for " + std::to_string(cfg.stallSteps) +
                             " steps at arc length " + std::to_string(best) + " m of " + std::to_string(path.length()) +
                             " m";
            ctx.warn("walk: " + out.stopReason);
            break;
        }
        if (k + 1 == maxSteps) {
            out.stopReason = "stopped after " + std::to_string(maxSteps) + " steps (the bound for a " +
                             std::to_string(path.length()) + " m route) before the goal";
            ctx.warn("walk: " + out.stopReason);
        }
    }
    if (!out.reachedGoal && out.stopReason.empty()) {
        out.reachedGoal = path.length() - walker.progress() < 0.5 * stride;
        if (!out.reachedGoal) out.stopReason = "the walk ended before the goal";
    }
    if (out.reachedGoal) out.stopReason.clear();
    ctx.progress("micro level", 1.0);
    computeWalkMetrics(out, reference, walker.query(), walker.geometry());
    return out;
}

} // namespace host
