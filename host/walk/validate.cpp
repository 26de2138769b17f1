// Flat-ground validation of the micro level against a target clip.
#include "walk/validate.h"

#include "gait/database.h"
#include "walk/legs.h"
#include "walk/reference.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

namespace host {

namespace {
constexpr double PI = 3.14159265358979323846;
constexpr double RAD2DEG = 180.0 / PI;
using walkdetail::wrapPi;
} // namespace

std::vector<JointDifference> stepCurveDifferences(const std::array<std::array<PhaseCurve, DHM_DOFS>, 2>& a,
                                                  const std::array<std::array<PhaseCurve, DHM_DOFS>, 2>& b) {
    std::vector<JointDifference> out;
    for (int d = 3; d < DHM_DOFS; ++d) {
        JointDifference j;
        j.dof = dhmDofInfo(d).name;
        double sum = 0;
        int n = 0;
        for (int li = 0; li < 2; ++li) {
            const auto& ca = a[size_t(li)][size_t(d)];
            const auto& cb = b[size_t(li)][size_t(d)];
            if (ca.mean.empty() || cb.mean.empty()) continue;
            const int S = 101;
            for (int k = 0; k < S; ++k) {
                const double phi = double(k) / (S - 1);
                const double e = wrapPi(ca.at(phi) - cb.at(phi)) * RAD2DEG;
                j.maxDeg = std::max(j.maxDeg, std::abs(e));
                sum += e * e, ++n;
            }
        }
        j.rmsDeg = n ? std::sqrt(sum / n) : 0.0;
        out.push_back(j);
    }
    return out;
}

JointSummary summariseJointDifferences(const std::vector<JointDifference>& errors) {
    JointSummary m;
    double sum = 0;
    int n = 0;
    for (const auto& e : errors) {
        const std::string& name = e.dof;
        auto upd = [&](double& mx, double& rms) {
            mx = std::max(mx, e.maxDeg), rms = std::max(rms, e.rmsDeg);
            sum += e.rmsDeg, ++n;
        };
        if (name.rfind("hip_", 0) == 0)
            upd(m.hipMaxDeg, m.hipRmsDeg);
        else if (name.rfind("knee_", 0) == 0)
            upd(m.kneeMaxDeg, m.kneeRmsDeg);
        else if (name.rfind("ankle_", 0) == 0)
            upd(m.ankleMaxDeg, m.ankleRmsDeg);
    }
    m.meanLegRmsDeg = n ? sum / n : 0.0;
    return m;
}

namespace {

// The DHM's time carried onto the target's clock: its step k (synthesised contact to contact) onto the target's
// step k. NaN outside the steps both walks have.
double onTargetClock(const WalkResult& walk, const GaitReference& target, double t) {
    const double dt = walk.motion.frameTime;
    const size_t n = std::min(walk.steps.size(), target.steps.size());
    for (size_t k = 0; k < n; ++k) {
        const double s = double(walk.steps[k].startFrame) * dt, e = double(walk.steps[k].endFrame) * dt;
        if (t < s || t > e || !(e > s)) continue;
        const GaitStep& ts = target.steps[k];
        return ts.startTime + (t - s) / (e - s) * (ts.endTime - ts.startTime);
    }
    return std::nan("");
}

std::array<EventOffset, 4> eventOffsets(const WalkResult& walk, const GaitReference& dhm, const GaitReference& target) {
    std::array<EventOffset, 4> out;
    const double stepTime = 60.0 / std::max(1.0, target.cadence);
    for (int i = 0; i < 4; ++i) {
        EventOffset& o = out[size_t(i)];
        o.foot = i % 2 == 0 ? Side::Left : Side::Right;
        o.kind = i < 2 ? GaitEventKind::InitialContact : GaitEventKind::ToeOff;
        double sum = 0, worst = 0;
        for (const GaitEvent& e : dhm.events) {
            if (e.foot != o.foot || e.kind != o.kind) continue;
            const double t = onTargetClock(walk, target, e.time);
            if (!std::isfinite(t)) continue;
            double best = std::numeric_limits<double>::infinity();
            for (const GaitEvent& g : target.events)
                if (g.foot == o.foot && g.kind == o.kind && std::abs(t - g.time) < std::abs(best)) best = t - g.time;
            if (!(std::abs(best) < 0.5 * stepTime)) continue;
            sum += best, worst = std::max(worst, std::abs(best)), ++o.matched;
        }
        if (o.matched > 0) o.meanMs = 1e3 * sum / o.matched, o.maxAbsMs = 1e3 * worst;
    }
    return out;
}

double meanToeOffPhase(const GaitReference& g) {
    double sum = 0;
    int n = 0;
    for (const GaitStep& s : g.steps)
        if (std::isfinite(s.toeOffPhase)) sum += s.toeOffPhase, ++n;
    return n ? sum / n : std::nan("");
}

// The motion sampled at another frame time (linear between frames, angles along their shorter way): the DHM's
// walk as a capture at the target's rate would record it. The event detector's sub-frame estimate depends on the
// rate (the same Bandai clip resampled from 30 Hz to 180 Hz has its heel strikes 12-14 ms earlier), so both walks
// are analysed at the same one.
DhmMotion resampled(const DhmMotion& m, double frameTime) {
    DhmMotion out = m;
    out.frames.clear();
    out.frameTime = frameTime;
    const double last = double(m.frames.size() - 1);
    for (double t = 0; t / m.frameTime <= last + 1e-9; t += frameTime) {
        const double x = std::min(t / m.frameTime, last);
        const size_t i = std::min(size_t(x), m.frames.size() - 2);
        const double u = x - double(i);
        DhmPosture q;
        for (int d = 0; d < DHM_DOFS; ++d) {
            const double a = m.frames[i][size_t(d)], b = m.frames[i + 1][size_t(d)];
            q[size_t(d)] = a + u * (d >= 3 ? wrapPi(b - a) : b - a);
        }
        out.frames.push_back(q);
    }
    return out;
}

} // namespace

Result<GaitReference> contactSpanGait(Context& ctx, const GaitConfig& cfg, const GaitReference& clip) {
    if (clip.steps.empty()) return Error::badInput(clip.motion.name + ": no steps to take the contact span of");
    const size_t f0 = clip.steps.front().startFrame,
                 f1 = std::min(clip.steps.back().endFrame, clip.motion.frames.size() - 1);
    DhmMotion span = clip.motion;
    span.frames.assign(clip.motion.frames.begin() + long(f0), clip.motion.frames.begin() + long(f1) + 1);
    auto g = analyseGait(ctx, cfg, span, clip.floorHeight);
    if (!g) return g.error().withContext(clip.motion.name + ", its first to its last contact");
    return std::move(g).value();
}

Result<EventValidation> validateByEvents(Context& ctx, const GaitConfig& cfg, const WalkResult& walk,
                                         const GaitReference& reference, const GaitReference& target,
                                         const StepCurveSet* adaptedReference, bool contactSpan) {
    EventValidation v;
    if (walk.motion.frames.size() < 2) return Error::badInput("validate: the DHM's walk has fewer than two frames");
    // With contactSpan every walk is analysed over the same span: the DHM's walk runs from the target's first contact
    // to its last, so its first and last steps carry no detected events; the clips are cut the same way.
    std::optional<GaitReference> targetCut, referenceCut;
    if (contactSpan) {
        auto t = contactSpanGait(ctx, cfg, target);
        if (!t) return t.error().withContext("validate: the target");
        targetCut = std::move(t).value();
        if (&reference != &target) {
            auto r = contactSpanGait(ctx, cfg, reference);
            if (!r) return r.error().withContext("validate: the reference");
            referenceCut = std::move(r).value();
        }
    }
    const GaitReference& tgt = targetCut ? *targetCut : target;
    const GaitReference& ref = referenceCut                         ? *referenceCut
                               : targetCut && &reference == &target ? *targetCut
                                                                    : reference;
    DhmMotion motion = resampled(walk.motion, target.motion.frameTime);
    motion.name = "the DHM's walk";
    auto dhm = analyseGait(ctx, cfg, motion, target.floorHeight);
    if (!dhm) return dhm.error().withContext("validate: the DHM's walk");
    // A side whose steps the DHM's walk holds none of detected (a short walk: its first and last contacts sit at
    // the motion's very ends, where no event is found) has no curves to compare; analyseGait leaves them zero.
    auto curves = dhm->stepCurves;
    for (int li = 0; li < 2; ++li) {
        const Side lead = li == 0 ? Side::Left : Side::Right;
        v.dhmSteps[size_t(li)] = int(
            std::count_if(dhm->steps.begin(), dhm->steps.end(), [&](const GaitStep& s) { return s.leading == lead; }));
        if (v.dhmSteps[size_t(li)] == 0)
            for (auto& c : curves[size_t(li)]) c.mean.clear();
    }
    v.errors = stepCurveDifferences(curves, tgt.stepCurves);
    v.dhmStepCurves = curves;
    v.summary = summariseJointDifferences(v.errors);
    v.replayErrors = stepCurveDifferences(ref.stepCurves, tgt.stepCurves);
    v.replaySummary = summariseJointDifferences(v.replayErrors);
    if (adaptedReference) {
        v.adaptedReplayErrors = stepCurveDifferences(*adaptedReference, tgt.stepCurves);
        v.adaptedReplaySummary = summariseJointDifferences(v.adaptedReplayErrors);
    }
    v.targetStride = tgt.strideLength;
    v.offsets = eventOffsets(walk, *dhm, target);
    for (const EventOffset& o : v.offsets)
        if (o.matched > 0) v.maxAbsOffsetMs = std::max(v.maxAbsOffsetMs, o.maxAbsMs);
    v.targetFrameMs = target.motion.frameTime * 1e3;
    v.dhmStride = dhm->strideLength;
    v.dhmCadence = dhm->cadence;
    v.replayToeOffMs = (meanToeOffPhase(reference) - meanToeOffPhase(target)) * 60e3 / std::max(1.0, target.cadence);
    return v;
}

double clipSwingClearance(const GaitReference& clip) {
    using namespace walkdetail;
    const FootGeometry geo = footGeometry(clip.motion.body);
    double lowest = std::numeric_limits<double>::infinity();
    for (const GaitStep& s : clip.steps) {
        if (!std::isfinite(s.toeOffPhase)) continue;
        // Mid-swing as the walk's clearance keeps it (synthesis.cpp): the swing less 15 % at either end.
        const double swingLen = std::max(0.05, 1.0 - s.toeOffPhase);
        const double wA = s.toeOffPhase + 0.15 * swingLen, wB = 1.0 - 0.15 * swingLen;
        const Side sw = s.leading == Side::Left ? Side::Right : Side::Left;
        for (size_t f = s.startFrame; f <= s.endFrame && f < clip.motion.frames.size(); ++f) {
            const double phi = f < clip.phaseOfFrame.size() ? clip.phaseOfFrame[f] : std::nan("");
            if (!(phi >= wA && phi <= wB)) continue;
            const auto sole = solePoints(legPose(clip.motion.body, clip.motion.frames[f]), sw, geo);
            // The walk's samples: heel, two points between heel and ball, ball, toe tip.
            for (const glm::dvec3& p : {sole[HEEL], glm::mix(sole[HEEL], sole[BALL], 1.0 / 3),
                                        glm::mix(sole[HEEL], sole[BALL], 2.0 / 3), sole[BALL], sole[TIP]})
                lowest = std::min(lowest, p.z - clip.floorHeight);
        }
    }
    return std::isfinite(lowest) ? lowest : std::nan("");
}

ClipFootTravel clipStanceFootTravel(const GaitReference& clip) {
    using namespace walkdetail;
    const FootGeometry geo = footGeometry(clip.motion.body);
    const size_t frames = clip.motion.frames.size();
    double heel = 0, ball = 0;
    int n = 0;
    for (size_t k = 0; k + 1 < clip.steps.size(); ++k) {
        const GaitStep& s = clip.steps[k];
        const GaitStep& next = clip.steps[k + 1];
        const double toeOff = std::isfinite(next.toeOffPhase) ? std::max(0.0, next.toeOffPhase - 0.05) : 0.15;
        const size_t f0 = s.startFrame, f1 = s.startFrame + size_t(0.3 * double(s.endFrame - s.startFrame)),
                     f2 = next.startFrame + size_t(toeOff * double(next.endFrame - next.startFrame));
        if (f2 >= frames || f1 < f0 || f2 < f1) continue;
        auto sole = [&](size_t f) {
            return solePoints(legPose(clip.motion.body, clip.motion.frames[f]), s.leading, geo);
        };
        const glm::dvec3 dir(std::cos(s.heading), std::sin(s.heading), 0);
        heel += glm::dot(sole(f1)[HEEL] - sole(f0)[HEEL], dir);
        ball += glm::dot(sole(f2)[BALL] - sole(f1)[BALL], dir);
        ++n;
    }
    ClipFootTravel t;
    if (n > 0) t.heelSlide = heel / n, t.forefoot = ball / n;
    return t;
}

Result<GaitReference> gaitFromClipFile(Context& ctx, const std::filesystem::path& file, const GaitConfig& cfg) {
    auto clip = readClip(file);
    if (!clip) return clip.error();
    auto rt = retargetClip(ctx, RetargetConfig{}, *clip);
    if (!rt) return rt.error().withContext(file.string());
    auto gait = analyseGait(ctx, cfg, rt->motion, rt->landmarks.floorHeight);
    if (!gait) return gait.error();
    return std::move(gait).value();
}

Result<ValidationResult> validateWalk(Context& ctx, const ValidateConfig& cfg, const GaitReference& reference,
                                      const GaitReference& target) {
    if (!(cfg.planeSpacing >= 0.005 && cfg.planeSpacing <= 0.2))
        return Error::badInput("validate: plane spacing " + std::to_string(cfg.planeSpacing) +
                               " m is outside [0.005, 0.2]");
    if (!(cfg.planeMargin >= 0.5 && cfg.planeMargin <= 20))
        return Error::badInput("validate: plane margin " + std::to_string(cfg.planeMargin) + " m is outside [0.5, 20]");
    if (target.steps.size() < 2) return Error::badInput("validate: the target clip has fewer than two steps");
    ValidationResult r;
    // 1. The target's walk: its pelvis path over its analysed steps, stride,
    // cadence, first foot.
    const auto& tm = target.motion;
    const size_t f0 = target.steps.front().startFrame,
                 f1 = std::min(target.steps.back().endFrame, tm.frames.size() - 1);
    for (size_t f = f0; f <= f1; ++f) {
        const auto& q = tm.frames[f];
        r.trajectory.points.emplace_back(q[0], q[1], q[2]);
    }
    // Smooth the pelvis's sway out of the path (a moving average over one stride
    // time) so that v follows the walking direction, not the side-to-side motion.
    {
        const int half = std::max(1, int(std::lround(0.5 * 120.0 / std::max(1.0, target.cadence) / tm.frameTime)));
        std::vector<glm::dvec3> sm(r.trajectory.points.size());
        for (size_t i = 0; i < sm.size(); ++i) {
            glm::dvec3 s(0.0);
            int n = 0;
            for (long k = long(i) - half; k <= long(i) + half; ++k) {
                const long kk = std::clamp(k, 0L, long(sm.size()) - 1);
                s += r.trajectory.points[size_t(kk)], ++n;
            }
            sm[i] = s / double(n);
        }
        // Keep the true start and end points so the DHM covers the whole walk.
        sm.front() = r.trajectory.points.front();
        sm.back() = r.trajectory.points.back();
        r.trajectory.points = sm;
    }
    double len = 0, xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
    for (size_t i = 0; i < r.trajectory.points.size(); ++i) {
        const auto& p = r.trajectory.points[i];
        if (i) len += std::hypot(p.x - r.trajectory.points[i - 1].x, p.y - r.trajectory.points[i - 1].y);
        xmin = std::min(xmin, p.x), xmax = std::max(xmax, p.x), ymin = std::min(ymin, p.y), ymax = std::max(ymax, p.y);
    }
    r.trajectory.length = len;
    r.targetStride = target.strideLength;
    r.targetCadence = target.cadence;
    r.targetSpeed = target.speed;
    r.targetHeadingChange = wrapPi(target.steps.back().heading - target.steps.front().heading);
    // 2. The flat plane of walk points under it.
    const EnvironmentModel plane = flatWalkPlane(xmin - cfg.planeMargin, xmax + cfg.planeMargin, ymin - cfg.planeMargin,
                                                 ymax + cfg.planeMargin, target.floorHeight, cfg.planeSpacing);
    // 3. The walk.
    WalkConfig wc = cfg.walk;
    r.targetMinClearance = clipSwingClearance(target);
    if (cfg.targetClearance && std::isfinite(r.targetMinClearance))
        wc.minClearance = std::clamp(r.targetMinClearance, 0.0, wc.minClearance);
    r.walkMinClearance = wc.minClearance;
    r.targetFootTravel = clipStanceFootTravel(target);
    wc.stride = target.strideLength;
    wc.cadence = target.cadence;
    wc.firstLeading = target.steps.front().leading;
    if (cfg.heelSettle) wc.heelSettle = true;
    if (cfg.forefootAdvance) wc.forefootAdvance = true;
    // The trajectory is the person's own pelvis path: the walk follows its lateral wander as the person did.
    wc.headingLateralGain = 1.0;
    auto walk = synthesiseWalk(ctx, wc, plane, r.trajectory, reference, target.motion.body);
    if (!walk) return walk.error();
    r.walk = std::move(walk).value();
    // 4. Comparison after phase normalisation.
    const auto dhmCurves = walkStepCurves(r.walk);
    r.errors = stepCurveDifferences(dhmCurves, target.stepCurves);
    const JointSummary sum = summariseJointDifferences(r.errors);
    r.hipMaxDeg = sum.hipMaxDeg, r.hipRmsDeg = sum.hipRmsDeg, r.kneeMaxDeg = sum.kneeMaxDeg;
    r.kneeRmsDeg = sum.kneeRmsDeg, r.ankleMaxDeg = sum.ankleMaxDeg, r.ankleRmsDeg = sum.ankleRmsDeg;
    // 5. The same after normalisation by each walk's detected events, with the replay baseline.
    // The adapted replay is the clip's curves changed for the speed, as the walk takes them.
    const walkdetail::WalkReference adapted =
        walkdetail::prepareReference(wc, reference, target.motion.body, wc.stride, wc.cadence);
    auto ev = validateByEvents(ctx, cfg.gait, r.walk, reference, target, &adapted.curves, cfg.contactSpan);
    if (!ev) return ev.error();
    r.byEvents = std::move(ev).value();
    const auto& m = r.walk.metrics;
    r.dhmCadence = m.cadence;
    r.dhmSpeed = m.speed;
    // Stride: twice the mean step, the final step left out where others remain (it is cut to the path's end).
    double sl = 0;
    size_t counted = 0;
    for (const WalkStep& s : r.walk.steps)
        if (!s.last || r.walk.steps.size() == 1) sl += s.length, ++counted;
    r.dhmStride = counted == 0 ? 0 : 2 * sl / double(counted);
    if (!r.walk.steps.empty())
        r.dhmHeadingChange = wrapPi(r.walk.headingOfFrame[r.walk.steps.back().endFrame] -
                                    r.walk.headingOfFrame[r.walk.steps.front().startFrame]);
    char msg[200];
    std::snprintf(msg, sizeof msg,
                  "validate: hip max %.2f° rms %.2f°, knee max %.2f° rms %.2f°, "
                  "ankle max %.2f° rms %.2f°",
                  r.hipMaxDeg, r.hipRmsDeg, r.kneeMaxDeg, r.kneeRmsDeg, r.ankleMaxDeg, r.ankleRmsDeg);
    ctx.info(msg);
    const JointSummary& es = r.byEvents.summary;
    std::snprintf(msg, sizeof msg,
                  "validate, by events: hip max %.2f° rms %.2f°, knee max %.2f° rms %.2f°, ankle max %.2f° rms "
                  "%.2f°; events within %.1f ms",
                  es.hipMaxDeg, es.hipRmsDeg, es.kneeMaxDeg, es.kneeRmsDeg, es.ankleMaxDeg, es.ankleRmsDeg,
                  r.byEvents.maxAbsOffsetMs);
    ctx.info(msg);
    return r;
}

} // namespace host
