// Walk metrics: spatio-temporal figures, joint-angle differences to the clip,
// foot slip, penetration, clearance.
#include "walk/walk.h"

#include "walk/legs.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace host {

using namespace walkdetail;

namespace {
/// Metres in plan: a stance sole point within SUPPORT_BAND in height of a walk point this near is supported. The
/// coarsest walk points the models give lie one per 14.3 cm voxel (office-small at its default density), and every
/// place lies within 14.3·√2/2 = 10.1 cm of a point of such a lattice, so a foot standing on them finds one; the 3 cm
/// disc alone left 27-41 of office-small's stair walks' steps there without support.
constexpr double SUPPORT_RADIUS = 0.11;
constexpr double PI = 3.14159265358979323846;
constexpr double RAD2DEG = 180.0 / PI;
glm::dvec3 rotZ(const glm::dvec3& v, double a) {
    const double c = std::cos(a), s = std::sin(a);
    return {c * v.x - s * v.y, s * v.x + c * v.y, v.z};
}
} // namespace

std::vector<JointDifference> walkJointDifferences(const WalkResult& walk,
                                                  const std::array<std::array<PhaseCurve, DHM_DOFS>, 2>& curves) {
    std::vector<JointDifference> out;
    for (int d = 3; d < DHM_DOFS; ++d) {
        JointDifference j;
        j.dof = dhmDofInfo(d).name;
        double sum = 0;
        size_t n = 0;
        for (size_t f = 0; f < walk.motion.frames.size(); ++f) {
            const int s = walk.stepOfFrame[f];
            if (s < 0) continue;
            const int li = walk.steps[size_t(s)].leading == Side::Left ? 0 : 1;
            double v = walk.motion.frames[f][size_t(d)];
            if (d == int(DhmDof::PelvisRotation)) v = wrapPi(v - walk.headingOfFrame[f]);
            const double e = wrapPi(v - curves[size_t(li)][size_t(d)].at(walk.phaseOfFrame[f])) * RAD2DEG;
            j.maxDeg = std::max(j.maxDeg, std::abs(e));
            sum += e * e, ++n;
        }
        j.rmsDeg = n ? std::sqrt(sum / double(n)) : 0.0;
        out.push_back(j);
    }
    return out;
}

std::array<std::array<PhaseCurve, DHM_DOFS>, 2> walkStepCurves(const WalkResult& walk, int samples,
                                                               std::optional<StepMode> mode) {
    std::array<std::array<PhaseCurve, DHM_DOFS>, 2> out;
    std::array<std::array<std::vector<std::vector<double>>, DHM_DOFS>, 2> rows;
    samples = std::max(2, samples);
    for (const WalkStep& st : walk.steps) {
        const int li = st.leading == Side::Left ? 0 : 1;
        const size_t n = st.endFrame - st.startFrame;
        if (n < 2 || (mode && st.mode != *mode)) continue;
        const double heading = walk.headingOfFrame[st.startFrame + n / 2];
        // The step frame: origin at the stance heel (its footprint), x along the
        // heading.
        glm::dvec3 origin(0.0);
        for (const Footprint& fp : walk.footprints)
            if (fp.side == st.leading && fp.frame <= st.startFrame) origin = fp.heel;
        for (int d = 0; d < DHM_DOFS; ++d) {
            std::vector<double> r(static_cast<size_t>(samples));
            for (int k = 0; k < samples; ++k) {
                const double x = double(k) / double(samples - 1) * double(n);
                const size_t i = std::min(size_t(x), n - 1);
                const double t = x - double(i);
                auto val = [&](size_t f) {
                    const auto& q = walk.motion.frames[st.startFrame + f];
                    if (d <= 2) {
                        const glm::dvec3 p = rotZ(glm::dvec3(q[0], q[1], q[2]) - origin, -heading);
                        return d == 0 ? p.x : d == 1 ? p.y : p.z;
                    }
                    return d == 3 ? wrapPi(q[3] - heading) : q[size_t(d)];
                };
                const double a = val(i), b = a + (d >= 3 ? wrapPi(val(i + 1) - a) : val(i + 1) - a);
                r[size_t(k)] = a * (1 - t) + b * t;
            }
            rows[size_t(li)][size_t(d)].push_back(std::move(r));
        }
    }
    for (int li = 0; li < 2; ++li)
        for (int d = 0; d < DHM_DOFS; ++d) {
            auto& c = out[size_t(li)][size_t(d)];
            const auto& rs = rows[size_t(li)][size_t(d)];
            c.mean.assign(size_t(samples), 0.0);
            c.sd.assign(size_t(samples), 0.0);
            if (rs.empty()) continue;
            for (size_t k = 0; k < size_t(samples); ++k) {
                double m = 0;
                for (const auto& r : rs) m += r[k];
                m /= double(rs.size());
                double v = 0;
                for (const auto& r : rs) v += (r[k] - m) * (r[k] - m);
                c.mean[k] = m;
                c.sd[k] = rs.size() > 1 ? std::sqrt(v / double(rs.size() - 1)) : 0.0;
            }
        }
    return out;
}

namespace walkdetail {

namespace {

// The walk's counts, times, path length, cadence and speed, and its joint angles against the reference's curves.
void summariseWalk(WalkResult& walk, const GaitReference& reference) {
    WalkMetrics& m = walk.metrics;
    const auto& frames = walk.motion.frames;
    m.steps = int(walk.steps.size());
    m.frames = frames.size();
    m.duration = walk.motion.duration();
    m.stepLengths.clear();
    double stepSeconds = 0;
    m.maxStepSeconds = 0;
    m.minSwingClearanceMm = 1e9;
    for (const WalkStep& s : walk.steps) {
        m.stepLengths.push_back(s.length);
        stepSeconds += s.computeSeconds;
        m.maxStepSeconds = std::max(m.maxStepSeconds, s.computeSeconds);
        m.minSwingClearanceMm = std::min(m.minSwingClearanceMm, s.minClearance * 1000);
    }
    if (walk.steps.empty()) m.minSwingClearanceMm = 0;
    m.meanStepSeconds = walk.steps.empty() ? 0 : stepSeconds / double(walk.steps.size());
    // Path length over the step starts (the pelvis's sway left out), plus the
    // last step's end.
    m.pathLength = 0;
    for (size_t i = 0; i < walk.steps.size(); ++i) {
        const auto& a = frames[walk.steps[i].startFrame];
        const auto& b = frames[walk.steps[i].endFrame];
        m.pathLength += std::hypot(b[0] - a[0], b[1] - a[1]);
    }
    const double walkTime =
        walk.steps.empty() ? 0.0
                           : double(walk.steps.back().endFrame - walk.steps.front().startFrame) * walk.motion.frameTime;
    m.cadence = walkTime > 0 ? 60.0 * double(walk.steps.size()) / walkTime : 0.0;
    m.speed = walkTime > 0 ? m.pathLength / walkTime : 0.0;
    m.jointDifferences = walkJointDifferences(walk, reference.stepCurves);
}

// Support in one frame of a step whose stance foot is not yet found supported: a stance sole point within
// SUPPORT_BAND of the highest walk point in its 3 cm disc, or of any walk point within SUPPORT_RADIUS of it in plan
// (walk points one per coarse voxel). Until then the lowest sole point's height over the highest walk point below
// it within SUPPORT_SEARCH_RADIUS is kept in `lowest` (the wider look-ups only in those frames).
void checkSupport(WalkStep& st, double& lowest, const std::array<glm::dvec3, 3>& sole,
                  const std::array<bool, 3>& hasGround, const std::array<double, 3>& heightOf,
                  const WalkPointQuery& ground) {
    for (size_t i = 0; i < 3; ++i)
        if ((hasGround[i] && heightOf[i] < SUPPORT_BAND) ||
            ground.surfaceHeight(sole[i], SUPPORT_RADIUS, SUPPORT_BAND, SUPPORT_BAND)) {
            st.unsupported = false;
            return;
        }
    for (const auto& p : sole)
        if (const auto g = ground.surfaceHeight(p, SUPPORT_SEARCH_RADIUS, 0.3, 0.0))
            lowest = std::min(lowest, p.z - *g);
}

// The fallback that the placement of step k's stance footprint reported: the step that placed it (the last
// footprint of the stance side placed before step k), or the start's.
const std::string& stanceFootprintFallback(const WalkResult& walk, size_t k) {
    const WalkStep& s = walk.steps[k];
    int placedBy = -1;
    for (const Footprint& fp : walk.footprints)
        if (fp.side == s.leading && fp.step < int(k)) placedBy = fp.step;
    return placedBy >= 0 && size_t(placedBy) < walk.steps.size() ? walk.steps[size_t(placedBy)].fallback
                                                                 : walk.startFallback;
}

// The walk's and each step's unsupported counts and heights from the steps' lowest heights (NaN: no walk point below,
// counted as not measured and left out of the walk's max), and each unsupported step's reason: its stance footprint's
// reported fallback.
void summariseSupport(WalkResult& walk, const std::vector<double>& belowLowest) {
    WalkMetrics& m = walk.metrics;
    m.unsupportedSteps = 0;
    m.unsupportedFloatMm = 0;
    m.unmeasuredUnsupportedSteps = 0;
    m.unreportedUnsupportedSteps = 0;
    for (size_t k = 0; k < walk.steps.size(); ++k) {
        WalkStep& s = walk.steps[k];
        s.unsupportedReason.clear();
        if (s.startFrame >= s.endFrame) s.unsupported = false; // no frame to stand in
        if (!s.unsupported) continue;
        ++m.unsupportedSteps;
        s.unsupportedReason = stanceFootprintFallback(walk, k);
        if (s.unsupportedReason.empty()) ++m.unreportedUnsupportedSteps;
        if (!std::isfinite(belowLowest[k])) {
            s.unsupportedFloatMm = std::numeric_limits<double>::quiet_NaN();
            ++m.unmeasuredUnsupportedSteps;
            continue;
        }
        s.unsupportedFloatMm = std::max(0.0, belowLowest[k] * 1000);
        m.unsupportedFloatMm = std::max(m.unsupportedFloatMm, s.unsupportedFloatMm);
    }
    // Unsupported steps and none of them measured: the walk's figure is not 0 mm but unknown.
    if (m.unsupportedSteps > 0 && m.unmeasuredUnsupportedSteps == m.unsupportedSteps)
        m.unsupportedFloatMm = std::numeric_limits<double>::quiet_NaN();
}

} // namespace

void computeWalkMetrics(WalkResult& walk, const GaitReference& reference, const WalkPointQuery& ground,
                        const FootGeometry& geo) {
    summariseWalk(walk, reference);
    WalkMetrics& m = walk.metrics;
    const auto& frames = walk.motion.frames;
    const DhmBody& body = walk.motion.body;

    // Contacts, slip, penetration and float, frame by frame. The slip is measured at the loaded contact point
    // (loadedSolePoint: the heel of a flat foot, then the ball once the heel rises, then the toe tip). A foot that
    // twists about that point does not slip; one that slides moves it. Within one contact the loaded point's drift
    // from where it became the loaded point adds up over the points that carry in turn, so that a slide is counted
    // whichever point carries. The drift of any sole point from where it touched down is kept too
    // (solePointSlipMm): it counts a twist as well.
    m.footSlipMm = m.solePointSlipMm = m.penetrationMm = m.floatMm = 0;
    m.minFootSeparation = 1e9;
    m.maxYawRateDegPerFrame = 0;
    std::array<std::array<bool, 3>, 2> touching{};
    std::array<std::array<glm::dvec2, 3>, 2> touchAt{};
    std::array<int, 2> loaded{-1, -1};      // the loaded sole point per foot, -1 off the ground
    std::array<glm::dvec2, 2> loadedAt{};   // where it became the loaded point
    std::array<glm::dvec2, 2> loadedLast{}; // where it was in the frame before
    std::array<double, 2> slipBefore{};     // mm, the drift of the points that carried before it in this contact
    for (auto& s : walk.steps) {
        s.slipMm = s.penetrationMm = s.floatMm = s.unsupportedFloatMm = 0;
        s.unsupported = true; // until a frame of its stance foot is supported
    }
    // Per step: the stance foot's lowest sole point over the walk surface below it within SUPPORT_SEARCH_RADIUS,
    // the least over the step's frames before the foot was found supported (an unsupported step's height at best).
    std::vector<double> belowLowest(walk.steps.size(), std::numeric_limits<double>::infinity());
    for (size_t f = 0; f < frames.size(); ++f) {
        const DhmPose pose = legPose(body, frames[f]);
        const int si = walk.stepOfFrame[f];
        WalkStep* st = si >= 0 ? &walk.steps[size_t(si)] : nullptr;
        const double phi = walk.phaseOfFrame[f];
        for (int s = 0; s < 2; ++s) {
            const Side side = s == 0 ? Side::Left : Side::Right;
            const bool isStance =
                st ? st->leading == side : (!walk.steps.empty() && walk.steps.front().leading == side);
            const bool inContact = isStance || !st || phi <= st->toeOffPhase;
            const auto sole = solePoints(pose, side, geo);
            std::array<double, 3> heightOf{}, groundOf{};
            std::array<bool, 3> hasGround{};
            bool allOverGround = true;
            for (int i = 0; i < 3; ++i) {
                const auto g = ground.contactHeight(sole[size_t(i)]);
                if (!g) {
                    touching[size_t(s)][size_t(i)] = false;
                    allOverGround = false;
                    continue;
                }
                groundOf[size_t(i)] = *g;
                hasGround[size_t(i)] = true;
                const double h = sole[size_t(i)].z - *g;
                heightOf[size_t(i)] = h;
                const bool t = inContact && h < TOUCH_BAND;
                if (t && !touching[size_t(s)][size_t(i)]) touchAt[size_t(s)][size_t(i)] = glm::dvec2(sole[size_t(i)]);
                if (t)
                    m.solePointSlipMm = std::max(m.solePointSlipMm, 1000 * glm::length(glm::dvec2(sole[size_t(i)]) -
                                                                                       touchAt[size_t(s)][size_t(i)]));
                touching[size_t(s)][size_t(i)] = t;
            }
            // Penetration and float against the local surface under the sole point (on a slope the highest point
            // within 3 cm lies above it); the contacts and the slip keep the highest point. The local surface is
            // never above the highest point, so a sole point's height over it is at least its height h over the
            // highest point: the plane fits (most of the metrics' cost) are made only where that can change a
            // figure: for penetration where h < 0, and for the stance foot's float at its lowest points, lowest h
            // first, until the next h is no lower than the lowest height found. A sole point 5 cm or more above
            // the highest point keeps that height (no penetration; lowest of the three, a float far over any bound).
            std::array<double, 3> local{};
            std::array<bool, 3> fitted{};
            auto localHeight = [&](int i) {
                if (!fitted[size_t(i)]) {
                    const double h = heightOf[size_t(i)];
                    local[size_t(i)] =
                        h >= 0.05 ? h
                                  : sole[size_t(i)].z -
                                        ground.localSurfaceHeight(sole[size_t(i)], WalkPointQuery::CONTACT_RADIUS,
                                                                  WalkPointQuery::CONTACT_BELOW,
                                                                  WalkPointQuery::CONTACT_ABOVE, groundOf[size_t(i)]);
                    fitted[size_t(i)] = true;
                }
                return local[size_t(i)];
            };
            for (int i = 0; i < 3; ++i) {
                if (!hasGround[size_t(i)] || heightOf[size_t(i)] >= 0) continue;
                const double hs = localHeight(i);
                m.penetrationMm = std::max(m.penetrationMm, -hs * 1000);
                if (st) st->penetrationMm = std::max(st->penetrationMm, -hs * 1000);
            }
            std::array<double, 3> loadHeight{1e9, 1e9, 1e9};
            for (int i = 0; i < 3; ++i)
                if (touching[size_t(s)][size_t(i)]) loadHeight[size_t(i)] = heightOf[size_t(i)];
            const int now = loadedSolePoint(loadHeight);
            if (now < 0) {
                slipBefore[size_t(s)] = 0; // off the ground: the next contact starts afresh
            } else {
                const glm::dvec2 at(sole[size_t(now)]);
                if (now != loaded[size_t(s)]) {
                    if (loaded[size_t(s)] >= 0)
                        slipBefore[size_t(s)] += 1000 * glm::length(loadedLast[size_t(s)] - loadedAt[size_t(s)]);
                    loadedAt[size_t(s)] = at;
                }
                const double slip = slipBefore[size_t(s)] + 1000 * glm::length(at - loadedAt[size_t(s)]);
                m.footSlipMm = std::max(m.footSlipMm, slip);
                if (st) st->slipMm = std::max(st->slipMm, slip);
                loadedLast[size_t(s)] = at;
            }
            loaded[size_t(s)] = now;
            if (isStance && st && st->unsupported)
                checkSupport(*st, belowLowest[size_t(si)], sole, hasGround, heightOf, ground);
            // Float needs the ground under every sole point: over a gap in the walk points the lowest point is
            // unknown (the foot may rest there on the floor assumed to go on), and the heel alone would count.
            if (isStance && allOverGround) {
                std::array<int, 3> order{0, 1, 2};
                std::sort(order.begin(), order.end(),
                          [&](int a, int b) { return heightOf[size_t(a)] < heightOf[size_t(b)]; });
                double lowest = 1e9;
                for (int i : order) {
                    if (heightOf[size_t(i)] >= lowest) break;
                    lowest = std::min(lowest, localHeight(i));
                }
                m.floatMm = std::max(m.floatMm, lowest * 1000);
                if (st) st->floatMm = std::max(st->floatMm, lowest * 1000);
            }
        }
        const glm::dvec3 lr = rotZ(pose.position[size_t(DhmPoint::AnkleL)] - pose.position[size_t(DhmPoint::AnkleR)],
                                   -walk.headingOfFrame[f]);
        m.minFootSeparation = std::min(m.minFootSeparation, lr.y);
        if (f > 0)
            m.maxYawRateDegPerFrame =
                std::max(m.maxYawRateDegPerFrame,
                         std::abs(wrapPi(walk.headingOfFrame[f] - walk.headingOfFrame[f - 1])) * RAD2DEG);
    }
    if (frames.empty()) m.minFootSeparation = 0;
    summariseSupport(walk, belowLowest);
}

} // namespace walkdetail

} // namespace host
