// Gait events, steps, cycles, phase and phase-normalised curves of a DHM motion.
#include "gait/gait.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <optional>

namespace host {
namespace {

constexpr double PI = 3.14159265358979323846;
constexpr double NaN = std::numeric_limits<double>::quiet_NaN();
using V = glm::dvec3;

double wrapPi(double a) {
    if (a > -PI && a <= PI) return a; // the common case, without a division
    return std::remainder(a, 2 * PI);
}

// Sub-frame position of an extremum at sample i (parabola through i−1, i, i+1), in frames.
double refineExtremum(const std::vector<double>& y, size_t i) {
    if (i == 0 || i + 1 >= y.size()) return double(i);
    const double a = y[i - 1], b = y[i], c = y[i + 1];
    const double den = a - 2 * b + c;
    if (std::abs(den) < 1e-15) return double(i);
    return double(i) + std::clamp(0.5 * (a - c) / den, -0.5, 0.5);
}

// Linear interpolation of per-frame values at a fractional frame.
template <class T> T sampleAt(const std::vector<T>& v, double frame) {
    const double f = std::clamp(frame, 0.0, double(v.size() - 1));
    const size_t i = std::min(size_t(f), v.size() - 2);
    const double t = f - double(i);
    return v[i] * (1 - t) + v[i + 1] * t;
}

// Refines a Zeni event with the foot-velocity method of O'Connor et al. (2007, Gait & Posture 25:469–474): the foot
// centre (midway between heel and toe) reaches its fastest descent at contact and its fastest rise after toe-off.
// Zeni's heel maximum comes a few frames before contact; the search looks from it forwards, and around toe-off.
double refineByFootVelocity(const std::vector<std::array<V, 4>>& pts, int side, const GaitEvent& e, double dt,
                            const GaitConfig& cfg) {
    const long F = long(pts.size());
    const long e0 = long(std::lround(e.time / dt));
    const long win = std::max(2L, long(std::lround(cfg.refineWindow / dt)));
    const bool ic = e.kind == GaitEventKind::InitialContact;
    const double wHeel = 0.5; // the foot centre, for both events (O'Connor et al.)
    auto vz = [&](long f) {
        f = std::clamp(f, 1L, F - 1);
        auto z = [&](long g) {
            return wHeel * pts[size_t(g)][size_t(2 * side)].z + (1 - wHeel) * pts[size_t(g)][size_t(2 * side + 1)].z;
        };
        return (z(f) - z(f - 1)) / dt; // velocity at f − ½
    };
    const long lo = ic ? e0 : e0 - win, hi = ic ? e0 + win : e0 + win;
    long best = -1;
    double bestV = 0;
    for (long f = std::max(2L, lo); f <= std::min(F - 2, hi); ++f) {
        const double v = vz(f);
        const bool extremum = ic ? (v < vz(f - 1) && v <= vz(f + 1)) : (v > vz(f - 1) && v >= vz(f + 1));
        if (!extremum) continue;
        if (best < 0 || (ic ? v < bestV : v > bestV)) best = f, bestV = v;
    }
    if (best < 0) return e.time;
    // Parabolic peak of the velocity samples (each sits half a frame before its index).
    const double a = vz(best - 1), b = vz(best), c = vz(best + 1), den = a - 2 * b + c;
    const double off = std::abs(den) > 1e-15 ? std::clamp(0.5 * (a - c) / den, -0.5, 0.5) : 0.0;
    return (double(best) - 0.5 + off) * dt;
}

struct CurveAccumulator {
    std::vector<std::vector<double>> rows; // one resampled curve per step/cycle
};

PhaseCurve finish(const CurveAccumulator& acc, int samples) {
    PhaseCurve c;
    c.mean.assign(size_t(samples), 0.0);
    c.sd.assign(size_t(samples), 0.0);
    if (acc.rows.empty()) return c;
    for (size_t s = 0; s < size_t(samples); ++s) {
        double m = 0;
        for (const auto& r : acc.rows) m += r[s];
        m /= double(acc.rows.size());
        double v = 0;
        for (const auto& r : acc.rows) v += (r[s] - m) * (r[s] - m);
        c.mean[s] = m;
        c.sd[s] = acc.rows.size() > 1 ? std::sqrt(v / double(acc.rows.size() - 1)) : 0.0;
    }
    return c;
}

} // namespace

double PhaseCurve::at(double phi) const {
    if (mean.empty()) return 0;
    if (mean.size() == 1) return mean[0];
    const double x = std::clamp(phi, 0.0, 1.0) * double(mean.size() - 1);
    const size_t i = std::min(size_t(x), mean.size() - 2);
    const double t = x - double(i);
    return mean[i] * (1 - t) + mean[i + 1] * t;
}

DhmPosture GaitReference::postureAtPhase(Side leading, double phi) const {
    DhmPosture q{};
    const auto& curves = stepCurves[leading == Side::Left ? 0 : 1];
    for (int d = 0; d < DHM_DOFS; ++d) q[size_t(d)] = curves[size_t(d)].at(phi);
    return q;
}

namespace {

// The per-frame kinematics the events and the curves are taken from.
struct FootKinematics {
    std::vector<std::array<V, 4>> footPoints; // heelL, toeL, heelR, toeR (world metres)
    std::vector<V> pelvis;
    std::array<std::vector<V>, 2> ankles;
    std::vector<V> dir;        // walking direction (unit, horizontal; 0 where never moving)
    std::vector<double> speed; // pelvis's smoothed horizontal speed, m/s
    double lowest = 0;         // lowest heel/toe z
};

FootKinematics footKinematics(const GaitConfig& cfg, const DhmMotion& motion) {
    const size_t F = motion.frames.size();
    const double dt = motion.frameTime;
    FootKinematics k;
    k.footPoints.resize(F);
    k.pelvis.resize(F);
    k.ankles[0].resize(F), k.ankles[1].resize(F);
    const bool hasTip = glm::length(motion.body.offset[size_t(DhmPoint::ToeTipL)]) > 1e-6;
    k.lowest = 1e300;
    for (size_t f = 0; f < F; ++f) {
        const DhmPose pose = dhmForwardKinematics(motion.body, motion.frames[f]);
        auto p = [&](DhmPoint x) { return pose.position[size_t(x)]; };
        k.footPoints[f] = {p(DhmPoint::HeelL), hasTip ? p(DhmPoint::ToeTipL) : p(DhmPoint::ToeL), p(DhmPoint::HeelR),
                           hasTip ? p(DhmPoint::ToeTipR) : p(DhmPoint::ToeR)};
        k.pelvis[f] = p(DhmPoint::Pelvis);
        k.ankles[0][f] = p(DhmPoint::AnkleL), k.ankles[1][f] = p(DhmPoint::AnkleR);
        for (const V& v : k.footPoints[f]) k.lowest = std::min(k.lowest, v.z);
    }
    // The walking direction and speed from the pelvis's smoothed horizontal velocity.
    const int half = std::max(1, int(std::lround(cfg.headingWindow / dt / 2)));
    k.dir.resize(F);
    k.speed.resize(F);
    for (size_t f = 0; f < F; ++f) {
        const size_t a = f >= size_t(half) ? f - size_t(half) : 0, b = std::min(F - 1, f + size_t(half));
        V v = (k.pelvis[b] - k.pelvis[a]) / (double(b - a) * dt);
        v.z = 0;
        k.speed[f] = glm::length(v);
        k.dir[f] = k.speed[f] > 1e-9 ? v / k.speed[f] : V(0);
    }
    // Directions where the pelvis is too slow are held from the nearest moving frame.
    for (size_t f = 1; f < F; ++f)
        if (k.speed[f] < cfg.minSpeed && k.speed[f - 1] >= cfg.minSpeed) k.dir[f] = k.dir[f - 1];
    for (size_t f = F - 1; f-- > 0;)
        if (k.speed[f] < cfg.minSpeed && glm::length(k.dir[f + 1]) > 0 && glm::length(k.dir[f]) == 0)
            k.dir[f] = k.dir[f + 1];
    return k;
}

// The walking direction of a step (GaitConfig::strideHeading): the pelvis's horizontal displacement over one stride
// (two step times) centred on the step's middle, `mid` seconds, or over the longest such window the motion holds;
// where it moves less than a centimetre, the smoothed direction there. The window may reach past the run's first or
// last detected contact: a walk's end contacts carry no events (the pelvis slow, or the motion's edge) though the
// motion holds its steps, and there the stride still cancels the sway. A run of one step (validate's DHM walk on a
// three-step clip) is headed so too; the mid-step direction there leans towards the stance foot (CMU 07_01's DHM step
// -95.5° where its stride is -90.4° and the clip's steps -89.4° to -89.7°).
V strideDirection(const FootKinematics& k, double mid, double stepTime, double dt) {
    const double last = double(k.pelvis.size() - 1) * dt;
    const double half = std::min({stepTime, mid, last - mid});
    V d = sampleAt(k.pelvis, (mid + half) / dt) - sampleAt(k.pelvis, (mid - half) / dt);
    d.z = 0;
    if (glm::length(d) < 0.01) return sampleAt(k.dir, mid / dt);
    return glm::normalize(d);
}

std::optional<Error> checkMotion(const GaitConfig& cfg, const DhmMotion& motion, const std::string& name) {
    const size_t F = motion.frames.size();
    if (!(motion.frameTime > 0)) return Error::badInput(name + ": frame time must be positive");
    if (F < 8)
        return Error::badInput(name + ": " + std::to_string(F) + " frames are too few for a gait analysis (need 8)");
    if (cfg.curveSamples < 2) return Error::badInput("gait analysis: curveSamples must be at least 2");
    return std::nullopt;
}

// Zeni et al. (2008): extrema of heel and toe positions relative to the pelvis along the walking direction, each
// refined by the foot velocity; in time order.
std::vector<GaitEvent> eventsOf(const GaitConfig& cfg, const FootKinematics& k, double dt) {
    const size_t F = k.footPoints.size();
    std::vector<GaitEvent> events;
    const int win = std::max(1, int(std::lround(cfg.minStepTime / dt)));
    for (int side = 0; side < 2; ++side) {
        std::vector<double> heel(F), toe(F);
        for (size_t f = 0; f < F; ++f) {
            heel[f] = glm::dot(k.footPoints[f][size_t(2 * side)] - k.pelvis[f], k.dir[f]);
            toe[f] = glm::dot(k.footPoints[f][size_t(2 * side + 1)] - k.pelvis[f], k.dir[f]);
        }
        for (int kind = 0; kind < 2; ++kind) {
            const auto& y = kind == 0 ? heel : toe;
            const double sign = kind == 0 ? 1.0 : -1.0; // contacts: maxima of the heel; toe-offs: minima of the toe
            for (size_t f = 1; f + 1 < F; ++f) {
                if (k.speed[f] < cfg.minSpeed || sign * y[f] <= 0) continue;
                bool isExt = true;
                for (int j = -win; j <= win && isExt; ++j) {
                    const long g = long(f) + j;
                    if (g < 0 || g >= long(F) || j == 0) continue;
                    if (sign * y[size_t(g)] > sign * y[f] || (j < 0 && sign * y[size_t(g)] == sign * y[f]))
                        isExt = false;
                }
                // An extremum at the clip's very edge may be cut off; require a quarter window on both sides.
                const long edge = std::max(2, win / 4);
                if (!isExt || long(f) - edge < 0 || f + size_t(edge) >= F) continue;
                GaitEvent e;
                e.foot = side == 0 ? Side::Left : Side::Right;
                e.kind = kind == 0 ? GaitEventKind::InitialContact : GaitEventKind::ToeOff;
                e.time = refineExtremum(y, f) * dt;
                if (cfg.refineEvents) e.time = refineByFootVelocity(k.footPoints, side, e, dt, cfg);
                e.frame = size_t(std::lround(e.time / dt));
                events.push_back(e);
            }
        }
    }
    std::sort(events.begin(), events.end(), [](const GaitEvent& a, const GaitEvent& b) { return a.time < b.time; });
    return events;
}

// Steps between alternating contacts (the longest run; a repeated foot, a missed contact, ends a run) and the
// cycles within it, with the per-frame step and phase. False when the run has fewer than two contacts.
bool buildSteps(Context& ctx, const GaitConfig& cfg, const FootKinematics& k, double dt, const std::string& name,
                GaitReference& ref) {
    const size_t F = k.footPoints.size();
    std::vector<const GaitEvent*> contacts;
    for (const auto& e : ref.events)
        if (e.kind == GaitEventKind::InitialContact) contacts.push_back(&e);
    std::vector<std::vector<const GaitEvent*>> runs(1);
    for (const GaitEvent* c : contacts) {
        auto& run = runs.back();
        if (!run.empty() && (run.back()->foot == c->foot || c->time - run.back()->time > cfg.maxStepTime ||
                             c->time - run.back()->time < cfg.minStepTime)) {
            runs.emplace_back();
        }
        runs.back().push_back(c);
    }
    const auto best =
        std::max_element(runs.begin(), runs.end(), [](const auto& a, const auto& b) { return a.size() < b.size(); });
    if (best->size() < 2) return false;
    const auto& run = *best;
    if (runs.size() > 1) {
        char msg[160];
        std::snprintf(msg, sizeof msg, "%s: %zu contacts outside the longest alternating run were left out",
                      name.c_str(), contacts.size() - run.size());
        ctx.debug(msg);
    }
    auto track = [&](int point) {
        std::vector<V> h(F);
        for (size_t f = 0; f < F; ++f) h[f] = k.footPoints[f][size_t(point)];
        return h;
    };
    const std::array<std::vector<V>, 2> heels = {track(0), track(2)};
    ref.stepOfFrame.assign(F, -1);
    ref.phaseOfFrame.assign(F, NaN);
    for (size_t i = 0; i + 1 < run.size(); ++i) {
        GaitStep s;
        s.leading = run[i]->foot;
        s.startTime = run[i]->time;
        s.endTime = run[i + 1]->time;
        s.startFrame = run[i]->frame;
        s.endFrame = run[i + 1]->frame;
        const int lead = s.leading == Side::Left ? 0 : 1;
        s.origin = sampleAt(heels[size_t(lead)], s.startTime / dt);
        const double mid = 0.5 * (s.startTime + s.endTime);
        const V d =
            cfg.strideHeading ? strideDirection(k, mid, s.endTime - s.startTime, dt) : sampleAt(k.dir, mid / dt);
        s.heading = std::atan2(d.y, d.x);
        V delta = sampleAt(heels[size_t(1 - lead)], s.endTime / dt) - s.origin;
        delta.z = 0;
        s.length = glm::dot(delta, glm::normalize(V(d.x, d.y, 0) + V(1e-12, 0, 0)));
        s.toeOffPhase = NaN;
        for (const auto& e : ref.events)
            if (e.kind == GaitEventKind::ToeOff && e.foot != s.leading && e.time > s.startTime && e.time < s.endTime) {
                s.toeOffPhase = (e.time - s.startTime) / (s.endTime - s.startTime);
                break;
            }
        const int idx = int(ref.steps.size());
        for (size_t f = s.startFrame; f <= s.endFrame && f < F; ++f) {
            const double phi = std::clamp((double(f) * dt - s.startTime) / (s.endTime - s.startTime), 0.0, 1.0);
            if (f == s.endFrame && i + 2 < run.size()) break; // the next step owns its first frame
            ref.stepOfFrame[f] = idx;
            ref.phaseOfFrame[f] = phi;
        }
        ref.steps.push_back(s);
    }
    for (size_t i = 0; i + 2 < run.size(); ++i) {
        GaitCycle c;
        c.foot = run[i]->foot;
        c.startTime = run[i]->time;
        c.endTime = run[i + 2]->time;
        const auto& heel = heels[c.foot == Side::Left ? 0 : 1];
        V delta = sampleAt(heel, c.endTime / dt) - sampleAt(heel, c.startTime / dt);
        delta.z = 0;
        c.length = glm::length(delta);
        c.stanceFraction = NaN;
        for (const auto& e : ref.events)
            if (e.kind == GaitEventKind::ToeOff && e.foot == c.foot && e.time > c.startTime && e.time < c.endTime) {
                c.stanceFraction = (e.time - c.startTime) / (c.endTime - c.startTime);
                break;
            }
        ref.cycles.push_back(c);
    }
    return true;
}

// Stride, cadence, speed and stance fraction from the steps and cycles.
void summarise(const FootKinematics& k, double dt, GaitReference& ref) {
    double stepSum = 0, stepTime = 0;
    for (const auto& s : ref.steps) stepSum += s.length, stepTime += s.endTime - s.startTime;
    ref.stepLength = stepSum / double(ref.steps.size());
    ref.cadence = 60.0 * double(ref.steps.size()) / stepTime;
    double strideSum = 0, strideTime = 0, stance = 0;
    int stanceN = 0;
    for (const auto& c : ref.cycles) {
        strideSum += c.length;
        strideTime += c.endTime - c.startTime;
        if (!std::isnan(c.stanceFraction)) stance += c.stanceFraction, ++stanceN;
    }
    if (!ref.cycles.empty()) {
        ref.strideLength = strideSum / double(ref.cycles.size());
        ref.speed = strideSum / strideTime;
    } else {
        ref.strideLength = 2 * ref.stepLength;
        ref.speed = stepSum / stepTime;
    }
    ref.stanceFraction = stanceN ? stance / stanceN : NaN;
    const double t0 = ref.steps.front().startTime, t1 = ref.steps.back().endTime;
    V travel = sampleAt(k.pelvis, t1 / dt) - sampleAt(k.pelvis, t0 / dt);
    travel.z = 0;
    ref.pelvisSpeed = glm::length(travel) / (t1 - t0);
}

// Phase curves. Values in the step frame: pelvis position from the step origin along the heading, height above the
// floor; pelvis rotation relative to the heading; joint angles as they are.
void buildCurves(const GaitConfig& cfg, const FootKinematics& k, double dt, GaitReference& ref) {
    const DhmMotion& motion = ref.motion;
    const size_t F = motion.frames.size();
    const int S = cfg.curveSamples;
    auto localValue = [&](double frame, int d, const V& origin, double heading) {
        if (d <= 2) {
            const V p = sampleAt(k.pelvis, frame) - origin;
            const double c = std::cos(heading), s = std::sin(heading);
            if (d == 0) return c * p.x + s * p.y;
            if (d == 1) return -s * p.x + c * p.y;
            return sampleAt(k.pelvis, frame).z - ref.floorHeight;
        }
        // Angles: interpolate on the unwrapped difference to the previous frame so ±180° does not tear.
        const double f = std::clamp(frame, 0.0, double(F - 1));
        const size_t i = std::min(size_t(f), F - 2);
        const double t = f - double(i);
        const double a = motion.frames[i][size_t(d)], b = a + wrapPi(motion.frames[i + 1][size_t(d)] - a);
        double v = a * (1 - t) + b * t;
        if (d == int(DhmDof::PelvisRotation)) v = wrapPi(v - heading);
        return v;
    };
    std::array<std::array<CurveAccumulator, DHM_DOFS>, 2> stepAcc;
    std::array<std::array<std::array<CurveAccumulator, 3>, 2>, 2> ankleAcc;
    for (const auto& s : ref.steps) {
        const int li = s.leading == Side::Left ? 0 : 1;
        const double c = std::cos(s.heading), sn = std::sin(s.heading);
        auto timeAt = [&](int j) { return s.startTime + (s.endTime - s.startTime) * double(j) / double(S - 1); };
        for (int d = 0; d < DHM_DOFS; ++d) {
            std::vector<double> row(static_cast<size_t>(S));
            for (int j = 0; j < S; ++j) row[size_t(j)] = localValue(timeAt(j) / dt, d, s.origin, s.heading);
            stepAcc[size_t(li)][size_t(d)].rows.push_back(std::move(row));
        }
        for (int a = 0; a < 2; ++a) {
            std::array<std::vector<double>, 3> rows;
            for (auto& r : rows) r.resize(size_t(S));
            for (int j = 0; j < S; ++j) {
                const V p = sampleAt(k.ankles[size_t(a)], timeAt(j) / dt) - s.origin;
                rows[0][size_t(j)] = c * p.x + sn * p.y;
                rows[1][size_t(j)] = -sn * p.x + c * p.y;
                rows[2][size_t(j)] = p.z + s.origin.z - ref.floorHeight;
            }
            for (int x = 0; x < 3; ++x)
                ankleAcc[size_t(li)][size_t(a)][size_t(x)].rows.push_back(std::move(rows[size_t(x)]));
        }
    }
    for (int li = 0; li < 2; ++li) {
        for (int d = 0; d < DHM_DOFS; ++d)
            ref.stepCurves[size_t(li)][size_t(d)] = finish(stepAcc[size_t(li)][size_t(d)], S);
        for (int a = 0; a < 2; ++a)
            for (int x = 0; x < 3; ++x)
                ref.stepAnkles[size_t(li)][size_t(a)][size_t(x)] =
                    finish(ankleAcc[size_t(li)][size_t(a)][size_t(x)], S);
    }
    // Cycle curves: right-side DOF from right cycles, everything else from left cycles.
    for (int d = 0; d < DHM_DOFS; ++d) {
        const bool rightDof =
            (d >= int(DhmDof::ShoulderRFlexion) && d < int(DhmDof::HipLFlexion)) || d >= int(DhmDof::HipRFlexion);
        CurveAccumulator acc;
        for (size_t ci = 0; ci < ref.cycles.size(); ++ci) {
            const auto& cy = ref.cycles[ci];
            if ((cy.foot == Side::Right) != rightDof) continue;
            const GaitStep& s0 = ref.steps[ci]; // the cycle's first step starts at its contact
            std::vector<double> row(static_cast<size_t>(S));
            for (int j = 0; j < S; ++j) {
                const double t = cy.startTime + (cy.endTime - cy.startTime) * double(j) / double(S - 1);
                row[size_t(j)] = localValue(t / dt, d, s0.origin, s0.heading);
            }
            acc.rows.push_back(std::move(row));
        }
        ref.cycleCurves[size_t(d)] = finish(acc, S);
    }
}

} // namespace

Result<std::vector<GaitEvent>> detectGaitEvents(const GaitConfig& cfg, const DhmMotion& motion) {
    const std::string name = motion.source.empty() ? motion.name : motion.source;
    if (auto e = checkMotion(cfg, motion, name)) return *e;
    return eventsOf(cfg, footKinematics(cfg, motion), motion.frameTime);
}

Result<GaitReference> analyseGait(Context& ctx, const GaitConfig& cfg, const DhmMotion& motion, double floorHeight) {
    ScopedTimer timer(ctx, "gait analysis");
    const std::string name = motion.source.empty() ? motion.name : motion.source;
    if (auto e = checkMotion(cfg, motion, name)) return *e;
    const double dt = motion.frameTime;
    GaitReference ref;
    ref.motion = motion;
    // 1. Foot points, the pelvis and the walking direction per frame.
    const FootKinematics k = footKinematics(cfg, motion);
    ref.footPoints = k.footPoints;
    ref.floorHeight = std::isnan(floorHeight) ? k.lowest : floorHeight;
    if (*std::max_element(k.speed.begin(), k.speed.end()) < cfg.minSpeed)
        return Error::badInput(name + ": the pelvis never moves faster than " + std::to_string(cfg.minSpeed) +
                               " m/s; no walking to analyse");
    // 2. Events, the same for every motion (detectGaitEvents).
    ref.events = eventsOf(cfg, k, dt);
    // 3. Steps and cycles.
    if (!buildSteps(ctx, cfg, k, dt, name, ref))
        return Error::badInput(name + ": fewer than two alternating initial contacts found; no steps to analyse");
    // 4. Spatio-temporal summary and 5. phase curves.
    summarise(k, dt, ref);
    buildCurves(cfg, k, dt, ref);
    char msg[200];
    std::snprintf(msg, sizeof msg, "%s: %zu steps, %zu cycles, stride %.3f m, cadence %.1f steps/min, speed %.3f m/s",
                  motion.name.c_str(), ref.steps.size(), ref.cycles.size(), ref.strideLength, ref.cadence, ref.speed);
    ctx.debug(msg);
    return ref;
}

std::string gaitUnusableReason(const GaitReference& gait) {
    size_t led[2] = {0, 0};
    for (const GaitStep& s : gait.steps) ++led[s.leading == Side::Left ? 0 : 1];
    if (led[0] >= MIN_STEPS_PER_FOOT && led[1] >= MIN_STEPS_PER_FOOT) return {};
    return "too short to walk: " + std::to_string(led[0]) + " step(s) led by the left foot and " +
           std::to_string(led[1]) + " by the right; a walk needs at least " + std::to_string(MIN_STEPS_PER_FOOT) +
           " of each";
}

} // namespace host
