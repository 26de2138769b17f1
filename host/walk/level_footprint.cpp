// The level step's footprint search: the swing heel's natural landing, the search on the walk points (with the
// gap probe before a flight), the heel-first landing and the target posture solved onto the footprint found.
#include "walk/level_step.h"

#include <string>

namespace host::walkdetail {

namespace {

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

// Where no centre lets the sole rest flat, one whose sole stands level beside a hole is taken before the step's own
// on a level floor (FootprintSearchConfig::levelFallback); on a ramp, or next to one within the centres tried and a
// foot's length of arc, no sole stands level and the step's own centre stays.
bool noRampNear(const Terrain& terrain, double arc, const FootprintSearchConfig& cfg, double footLength) {
    const double reach = cfg.maxShifts * cfg.shiftStep;
    return terrain.levelWithin(arc - reach, arc + reach + footLength,
                               std::tan(TerrainConfig{}.rampSlopeDeg * M_PI / 180));
}

// The heel's clamps on the footprint xf that a search found (f; its subset's band is clusterGap either side of the
// centroid), and the lowest the heel may then land (minHeel; -infinity where no walk point lies within 3 cm of it in
// that band). The heel sinks no deeper than HEEL_SINK below the walk points within the walk metrics' 3 cm of it (in
// the subset's band). The centroid is the mean of the whole 10 cm cylinder: where the floor is uneven near the heel
// (by a wall, a riser) the points beside it lie above it, and before the office's flight a point 4.4 mm above the
// floor lay 1 cm from a heel the mean put 1.8 mm below the floor there. Where the mean is near the points around the
// heel (a floor's scan noise) the heel keeps it: put on the highest point near it, the heel stood clear of the others
// and did not touch down. It rises no higher than HEEL_RISE over the highest walk point within HEEL_RISE_RADIUS, also
// where none lies within 3 cm in the subset's band: office-small's room C to room D (default density, twisting stance
// foot) found a footprint on a 2-point subset 14 mm over the floor, no point of it near the heel, and the heel stood
// 13.8 mm over the floor until the forefoot came down. There a top more than the search's stepDown below is another
// level (a riser down), not the floor under the heel, and is left alone.
double clampHeel(const WalkPointQuery& query, const FootprintCandidate& f, double clusterGap, double stepDown,
                 glm::dvec3& xf) {
    double minHeel = -std::numeric_limits<double>::infinity();
    if (f.pointsInSubset == 0) return minHeel;
    const auto h = query.surfaceHeight(xf, 0.03, clusterGap, clusterGap);
    if (h) xf.z = std::max(xf.z, *h - HEEL_SINK);
    if (const auto top = query.surfaceHeight(xf, HEEL_RISE_RADIUS, 0.3, 0.15)) {
        if (h)
            xf.z = std::min(xf.z, std::max(*top + HEEL_RISE, *h - HEEL_SINK));
        else if (xf.z - *top <= stepDown)
            xf.z = std::min(xf.z, *top + HEEL_RISE);
    }
    // The landing goes no lower than that below the local surface, the metrics' measure (on a level floor the highest
    // point; on a slope the plane under the heel, which the highest point 3 cm up a 1:6 ramp lies 5 mm above: held up
    // to it, the heel floated over the ramp).
    if (h) minHeel = query.localSurfaceHeight(xf, 0.03, clusterGap, clusterGap, *h) - HEEL_SINK;
    return minHeel;
}

} // namespace

// Where the key-frame posture itself puts the swing heel (its natural
// landing, with the stance foot as it will stand), with WalkConfig::heelSettle
// moved on along v by the way the clip's heel still travels before it rests
// (WalkReference::heelSettle): the clip's own step. The stride's change to the clip's moves it along v; the
// step width, when given, replaces its lateral offset.
void Walker::levelNaturalLanding(const LevelStep& s, double& along, double& side) const {
    along = s.stepLen, side = s.lateral;
    DhmPosture x = s.keyTarget;
    const DhmPose p = placeOnStance(m_body, x, s.stance, s.footAtEnd, m_geo, true);
    glm::dvec3 d = solePoints(p, s.sw, m_geo)[HEEL] - m_feet[s.li].sole[HEEL];
    d.z = 0;
    along = glm::dot(d, s.v) + (m_cfg.heelSettle ? m_ref.heelSettle : 0.0) +
            (m_cfg.forefootAdvance ? m_ref.forefootAdvance : 0.0) +
            0.5 * (m_ref.stride - m_ref.ref->strideLength * m_ref.bodyScale);
    if (std::isnan(m_cfg.stepWidth)) side = glm::dot(d, s.nrm);
    if (m_cfg.exactStride) along = s.stepLen;
    if (s.last) along = std::min(along, s.stepLen);
    along = std::min(along, s.cornerLen);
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

// Before a riser the level footprint's toe stays out of the step ahead: where the target posture puts the swing
// ball or toe tip under a walk point higher than the footprint by more than the walks' 5 mm penetration bound (within
// the walk metrics' 3 cm, up to 0.35 m above: the next tread, or a cell holding its nosing), the footprint moves back
// along the foot, a centimetre at a time up to 12 cm, to the first place whose sole is clear of it and that the
// posture reaches. The cap on the step (Walker::planStairStep) keeps the toe short of the riser where the profile
// places it, along the path; the foot's own yaw and a tread the profile reads as a slope (one centroid per 14 cm cell
// at office-small's default density, the cells by its nosing holding part of the riser) put it past the real one:
// a turning step on the spot on tread 0.48 m (room D to the mezzanine) stood with its toe tip 2 cm past the nosing,
// 58 mm under the nosing's walk point.
void Walker::levelToeShortOfStep(LevelStep& s, double minHeel) {
    if (!std::isfinite(m_levelCap) || !s.found || s.residual > m_cfg.maxReachError) return;
    constexpr double BOUND = 0.005;
    auto soleAt = [&](DhmPosture q) {
        return solePoints(placeOnStance(m_body, q, s.stance, s.footAtEnd, m_geo, true), s.sw, m_geo);
    };
    auto underStep = [&](const std::array<glm::dvec3, 3>& sole, double z) {
        for (int n : {BALL, TIP}) {
            const glm::dvec3 at(sole[size_t(n)].x, sole[size_t(n)].y, z);
            if (m_query.surfaceHeight(at, 0.03, -BOUND, 0.35)) return true;
        }
        return false;
    };
    const auto sole0 = soleAt(s.target);
    if (!underStep(sole0, s.xf.z)) return;
    glm::dvec3 back = sole0[HEEL] - sole0[TIP];
    back.z = 0;
    if (glm::length(back) < 1e-6) return;
    back /= glm::length(back);
    for (int k = 1; k <= 12; ++k) {
        const glm::dvec3 xf = s.xf + back * (0.01 * double(k));
        DhmPosture q = s.keyTarget;
        int sweeps = 0;
        const double res = solveTarget(q, s.stance, s.footAtEnd, xf, sweeps, minHeel);
        s.st.ccdSweeps += sweeps;
        if (res > m_cfg.maxReachError || underStep(soleAt(q), xf.z)) continue;
        s.xf = xf, s.target = q, s.residual = res;
        return;
    }
}

void Walker::levelFootprintBehind(LevelStep& s, const FootprintSearchConfig& cfg, double back, double& minHeel) {
    const PlantedFoot& stanceFoot = m_feet[s.li];
    FootprintSearchConfig c0 = cfg;
    c0.maxShifts = 0;
    glm::dvec3 centre = s.found->centroid - s.v * back;
    centre.z = m_terrain.heightAt(arcOf(glm::dvec3(centre.x, centre.y, stanceFoot.sole[HEEL].z)));
    if (auto f0 = m_query.searchFootprint(centre, s.v, m_geo.length, c0)) {
        glm::dvec3 xf = f0->centroid;
        const double mh = clampHeel(m_query, *f0, c0.clusterGap, c0.stepDown, xf);
        DhmPosture q = s.keyTarget;
        int sweeps = 0;
        const double res = solveTarget(q, s.stance, s.footAtEnd, xf, sweeps, mh);
        s.st.ccdSweeps += sweeps;
        if (res < s.residual) s.found = f0, s.xf = xf, s.target = q, s.residual = res, minHeel = mh;
    }
}

Status Walker::levelStepInPlace(LevelStep& s, double along, WalkResult& out) {
    // A step never goes on the spot: where every footprint found lies less than a quarter of the step asked ahead of
    // the stance heel (the search moved it back), the walk stops there with the reason rather than stepping in place
    // while the stall rule (WalkConfig::stallSteps) waits. The quarter and the 10 cm (below which the step was asked
    // short on purpose) are chosen, not tuned: the shortest attempt is 40 % of the step. Not before a riser within
    // reach (m_levelCap): there the stair planner places the landing's steps, beside or behind the stance heel where it
    // turns the walker (office-small at 3 M points, room D to the mezzanine and back: a landing step 8 cm back).
    const double advance = glm::dot(glm::dvec3(s.xf - m_feet[s.li].sole[HEEL]) * glm::dvec3(1, 1, 0), s.v);
    if (!s.last && !std::isfinite(m_levelCap) && along > 0.1 && advance < 0.25 * along) {
        s.st.fallback = "walk stopped: no footprint within reach goes on from (" + std::to_string(s.xc.x) + ", " +
                        std::to_string(s.xc.y) + ")";
        m_ctx.warn("walk: " + s.st.fallback);
        out.metrics.fallbacks++;
        return Error::badInput("step " + std::to_string(s.st.index) + ": every footprint within reach lies " +
                               std::to_string(advance) + " m ahead of the stance heel, a step in place (" +
                               std::to_string(along) + " m asked)");
    }
    return Ok{};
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
        // On a ramp a shortened step (attempt > 0) keeps its own, shorter centre on the slope: where the search had
        // to move off it (no walk point in its cylinder: at the ramps preset's default density the ramps' walk points
        // lie in lines 0.1-0.25 m apart), it went to the same line as the longer step before it, which was out of
        // reach, or back onto the platform at a ramp's head, beside the stance foot (a step in place: 1:6 down, strides
        // 1.30 and 1.32 m and the heel settle). The slope is one plane there, and the ramp's profile gives the height.
        // (The profile's own heights tell the slope: at the 1:6 ramp's head its fitted segment spans the platform and
        // the ramp's first metre as one level line.)
        if (attempt > 0 && s.found && s.found->shift != 0.0 &&
            std::abs(m_terrain.heightAt(arcC + 0.5 * m_geo.length) - m_terrain.heightAt(arcC - 0.5 * m_geo.length)) >
                m_geo.length * std::tan(TerrainConfig{}.rampSlopeDeg * M_PI / 180)) {
            FootprintCandidate onSlope;
            onSlope.centroid = centre;
            onSlope.flat = false;
            s.found = onSlope;
        }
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
        minHeel = clampHeel(m_query, *s.found, footprintCfg.clusterGap, footprintCfg.stepDown, s.xf);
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
    if (s.found && s.found->shift > 0 && s.residual > 0.005)
        levelFootprintBehind(s, footprintCfg, s.found->shift, minHeel);
    // The heel settle (WalkConfig::heelSettle) asks the key-frame at contact to reach that much further than its
    // natural landing. Where a joint's range stops it short of the settled footprint (the CCD misses its own
    // tolerance), the footprint goes back by the settle where that is reached better: on the 1:6 ramp going down, the
    // first step off the head's platform stood with its stance ankle at its 20° dorsiflexion, 5.2 mm short of its
    // footprint, and the heel landed that high over the slope (float 5.31 mm).
    if (m_cfg.heelSettle && m_ref.heelSettle > 0 && s.found && s.residual > m_cfg.ikTolerance)
        levelFootprintBehind(s, footprintCfg, m_ref.heelSettle, minHeel);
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
    WS_TRY(levelStepInPlace(s, along, out));
    if (s.residual > m_cfg.maxReachError) {
        st.fallback = "target posture unreachable after shorter steps; nearest "
                      "reachable posture used (" +
                      std::to_string(s.residual) + " m off)";
        m_ctx.warn("walk: step " + std::to_string(st.index) + ": " + st.fallback);
    }
    levelToeShortOfStep(s, minHeel);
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

} // namespace host::walkdetail
