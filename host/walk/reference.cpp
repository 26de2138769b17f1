// The walk's view of its reference clip and trajectory.
#include "walk/reference.h"

#include "gait/speed_norms.h"

#include <algorithm>
#include <cmath>

namespace host::walkdetail {

namespace {
glm::dvec3 rotZ(const glm::dvec3& v, double a) {
    const double c = std::cos(a), s = std::sin(a);
    return {c * v.x - s * v.y, s * v.x + c * v.y, v.z};
}
constexpr double DEG = 3.14159265358979323846 / 180.0;

// The part of the gait cycle (own contact at 0) where the knee takes the norms' slope: the loading response, up to
// KNEE_SPEED_END, then a linear ramp to none over KNEE_SPEED_RAMP. On the Bandai dataset-2 trial pairs the trials'
// own knee change per unit of dimensionless speed (`validate_matrix --speed-model`) is the norms' over the cycle's
// first 20 % (+9.5 / +25.6 against +13.2 / +32.0 deg per unit at 0-10 / 10-20 %), of the opposite sign at 20-30 %
// and over the swing (-9 to -16 against +11 to +37 at 70-100 %), where the norms' change moved the curves away from
// the faster or slower trial (docs/design/measurements.md, "Speed adaptation by phase").
constexpr double KNEE_SPEED_END = 0.20, KNEE_SPEED_RAMP = 0.05;
double kneeSpeedWeight(double cycle) {
    return std::clamp(1.0 - (cycle - KNEE_SPEED_END) / KNEE_SPEED_RAMP, 0.0, 1.0);
}

// The clip's step curves changed for a change dv of dimensionless speed (speed_norms.h): the knee angles of both legs
// by the norms' slope at the leg's own cycle phase (the leading foot's cycle starts at the step's contact, so it
// stands at 0.5·φ; the other foot's at 0.5 + 0.5·φ) in the loading response (kneeSpeedWeight), and the key-frame
// ankle positions as the changed knee moves them (the swing leg's IK aims at them). The norms' other joints and
// their foot-off timing are left out: the DHM's hip flexion already follows the stride through its footprints and
// the stride-scaled ankle path, and on the Bandai trial pairs that differ in speed the hip, ankle and timing slopes
// each moved the walk further from the faster or slower trial (docs/design/measurements.md, "Speed adaptation").
void adaptToSpeed(WalkReference& ref, const DhmBody& clipBody, double dv) {
    const SpeedNorms& norms = builtinSpeedNorms();
    for (Side lead : {Side::Left, Side::Right}) {
        const size_t l = size_t(WalkReference::li(lead));
        const auto before = ref.curves[l];
        for (Side leg : {Side::Left, Side::Right}) {
            auto& mean = ref.curves[l][size_t(walkdetail::dof(DhmDof::KneeLFlexion, leg))].mean;
            const int n = int(mean.size());
            for (int k = 0; k < n; ++k) {
                const double phi = n > 1 ? double(k) / double(n - 1) : 0.0;
                const double cycle = leg == lead ? 0.5 * phi : 0.5 + 0.5 * phi;
                mean[size_t(k)] += kneeSpeedWeight(cycle) * norms.slopeAt(NormJoint::KneeFlexion, cycle) * dv * DEG;
            }
        }
        auto& ankles = ref.ankles[l];
        const int n = int(ankles[0][0].mean.size());
        for (int k = 0; k < n; ++k) {
            const double phi = n > 1 ? double(k) / double(n - 1) : 0.0;
            DhmPosture q0{}, q1{};
            for (int d = 0; d < DHM_DOFS; ++d)
                q0[size_t(d)] = before[size_t(d)].at(phi), q1[size_t(d)] = ref.curves[l][size_t(d)].at(phi);
            const DhmPose p0 = walkdetail::legPose(clipBody, q0), p1 = walkdetail::legPose(clipBody, q1);
            for (Side a : {Side::Left, Side::Right}) {
                const size_t pa = size_t(walkdetail::pt(DhmPoint::AnkleL, a));
                const glm::dvec3 delta = p1.position[pa] - p0.position[pa];
                auto& c = ankles[size_t(WalkReference::li(a))];
                for (int x = 0; x < 3; ++x)
                    if (size_t(k) < c[size_t(x)].mean.size()) c[size_t(x)].mean[size_t(k)] += delta[x];
            }
        }
    }
}

} // namespace

Polyline makePolyline(const std::vector<glm::dvec3>& pts) {
    Polyline l;
    for (const auto& q : pts) {
        if (!l.p.empty() && glm::length(glm::dvec2(q) - glm::dvec2(l.p.back())) < 1e-9) continue;
        l.arc.push_back(l.p.empty() ? 0.0 : l.arc.back() + glm::length(glm::dvec2(q) - glm::dvec2(l.p.back())));
        l.p.push_back(q);
    }
    return l;
}

Polyline resample(const Polyline& l, double spacing) {
    std::vector<glm::dvec3> pts;
    const int n = std::max(1, int(std::ceil(l.length() / spacing)));
    for (int i = 0; i <= n; ++i) pts.push_back(l.at(l.length() * double(i) / double(n)));
    return makePolyline(pts);
}

WalkReference prepareReference(const WalkConfig& cfg, const GaitReference& reference, const DhmBody& subject,
                               double stride, double cadence) {
    WalkReference ref;
    ref.ref = &reference;
    ref.stride = stride;
    ref.stepTime = 60.0 / cadence;
    ref.scale = stride / reference.strideLength;
    const double refLeg = reference.motion.body.legLength(Side::Left);
    ref.bodyScale = refLeg > 0 ? subject.legLength(Side::Left) / refLeg : 1.0;
    {
        double sumW = 0;
        int n = 0;
        double to[2] = {0, 0};
        int nto[2] = {0, 0};
        double settle = 0, advance = 0;
        int nSettle = 0, nAdvance = 0;
        const FootGeometry clipGeo = footGeometry(reference.motion.body);
        for (const auto& s : reference.steps) {
            const size_t f = std::min(s.endFrame, reference.footPoints.size() - 1);
            const glm::dvec3 heel = reference.footPoints[f][s.leading == Side::Left ? 2 : 0];
            const glm::dvec3 d = rotZ(heel - s.origin, -s.heading);
            sumW += std::abs(d.y), ++n;
            const int li = s.leading == Side::Left ? 0 : 1;
            if (std::isfinite(s.toeOffPhase)) to[li] += s.toeOffPhase, ++nto[li];
            const size_t f3 = s.startFrame + size_t(std::lround(0.3 * double(s.endFrame - s.startFrame)));
            if (f3 < reference.footPoints.size()) {
                const glm::dvec3 rest = reference.footPoints[f3][s.leading == Side::Left ? 0 : 2];
                settle += rotZ(rest - s.origin, -s.heading).x, ++nSettle;
            }
            // The stance ball from φ 0.3 (the foot flat) to the step's end, the swing foot's contact.
            if (f3 < reference.motion.frames.size() && s.endFrame < reference.motion.frames.size()) {
                const auto ball = [&](size_t fr) {
                    return solePoints(legPose(reference.motion.body, reference.motion.frames[fr]), s.leading,
                                      clipGeo)[BALL];
                };
                advance += rotZ(ball(s.endFrame) - ball(f3), -s.heading).x, ++nAdvance;
            }
        }
        ref.heelSettle = nSettle ? settle / nSettle * ref.bodyScale : 0.0;
        ref.forefootAdvance = nAdvance ? advance / nAdvance * ref.bodyScale : 0.0;
        ref.stepWidth = std::isnan(cfg.stepWidth) ? (n ? sumW / n * ref.bodyScale : 0.1) : cfg.stepWidth;
        for (int li = 0; li < 2; ++li) ref.toeOff[li] = nto[li] ? std::clamp(to[li] / nto[li], 0.02, 0.6) : 0.2;
        for (int li = 0; li < 2; ++li)
            for (int a = 0; a < 2; ++a) {
                const auto& z = reference.stepAnkles[size_t(li)][size_t(a)][2].mean;
                ref.restZ[li][a] = z.empty() ? 0.0 : *std::min_element(z.begin(), z.end());
            }
    }
    // The walk's speed against the clip's, both dimensionless by their own body's leg, both as stride × cadence (a
    // stride every two steps), so that a walk at the clip's own stride and cadence keeps the clip's curves exactly.
    ref.curves = reference.stepCurves;
    ref.ankles = reference.stepAnkles;
    if (cfg.speedAdaptation && reference.strideLength > 0 && reference.cadence > 0 && refLeg > 0) {
        ref.speedChange = dimensionlessSpeed(stride * cadence / 120.0, subject.legLength(Side::Left)) -
                          dimensionlessSpeed(reference.strideLength * reference.cadence / 120.0, refLeg);
        if (std::abs(ref.speedChange) > 1e-9) adaptToSpeed(ref, reference.motion.body, ref.speedChange);
    }
    for (int d = 0; d < DHM_DOFS; ++d) {
        ref.rangeMin[size_t(d)] = dhmDofInfo(d).minValue, ref.rangeMax[size_t(d)] = dhmDofInfo(d).maxValue;
        if (d < DHM_LEG_DOF_FIRST) continue;
        for (const auto& curves : ref.curves)
            for (double v : curves[size_t(d)].mean) {
                ref.rangeMin[size_t(d)] = std::min(ref.rangeMin[size_t(d)], v);
                ref.rangeMax[size_t(d)] = std::max(ref.rangeMax[size_t(d)], v);
            }
    }
    // The tables of the clip at the step's frames and its end slopes.
    for (Side lead : {Side::Left, Side::Right}) {
        const size_t l = size_t(WalkReference::li(lead));
        for (int d = 0; d < DHM_DOFS; ++d) {
            double y0[HISTORY], y1[HISTORY];
            for (int i = 0; i <= FRAMES_PER_STEP; ++i)
                ref.frameValue[l][size_t(d)][size_t(i)] = ref.value(lead, d, i * DPHI);
            for (int i = 0; i < HISTORY; ++i) {
                y0[i] = ref.value(lead, d, double(i) * DPHI);
                y1[i] = ref.value(lead, d, 1.0 - double(HISTORY - 1 - i) * DPHI);
            }
            ref.slope0[l][size_t(d)] = cubicFitSlopeAtStart(y0, HISTORY, DPHI);
            ref.slope1[l][size_t(d)] = cubicFitSlopeAtEnd(y1, HISTORY, DPHI);
        }
        for (Side ankle : {Side::Left, Side::Right}) {
            const size_t a = size_t(WalkReference::li(ankle));
            for (int i = 0; i <= FRAMES_PER_STEP; ++i)
                ref.frameAnkle[l][a][size_t(i)] = ref.relAnkle(lead, ankle, i * DPHI);
            for (int c = 0; c < 3; ++c) {
                double y0[HISTORY], y1[HISTORY];
                for (int i = 0; i < HISTORY; ++i) {
                    y0[i] = ref.relAnkle(lead, ankle, double(i) * DPHI)[c];
                    y1[i] = ref.relAnkle(lead, ankle, 1.0 - double(HISTORY - 1 - i) * DPHI)[c];
                }
                ref.ankleSlope0[l][a][c] = cubicFitSlopeAtStart(y0, HISTORY, DPHI);
                ref.ankleSlope1[l][a][c] = cubicFitSlopeAtEnd(y1, HISTORY, DPHI);
            }
        }
    }
    return ref;
}

FootGeometry calibratedFootGeometry(const GaitReference& reference, const DhmBody& subject, double bodyScale) {
    FootGeometry geo = footGeometry(subject);
    const FootGeometry refGeo = footGeometry(reference.motion.body);
    // Each sole point's heights over the floor, per foot ([side][point]).
    std::array<std::array<std::vector<double>, 3>, 2> z;
    for (size_t f = 0; f < reference.motion.frames.size(); ++f) {
        if (reference.stepOfFrame.empty() || reference.stepOfFrame[f] < 0) continue;
        const DhmPose p = legPose(reference.motion.body, reference.motion.frames[f]);
        for (Side sd : {Side::Left, Side::Right}) {
            const auto sole = solePoints(p, sd, refGeo);
            for (int i = 0; i < 3; ++i)
                z[size_t(WalkReference::li(sd))][size_t(i)].push_back(sole[size_t(i)].z - reference.floorHeight);
        }
    }
    // The 2nd-percentile height of a set of heights.
    auto low = [](std::vector<double> v) {
        const size_t k = v.size() / 50;
        std::nth_element(v.begin(), v.begin() + long(k), v.end());
        return v[k];
    };
    // The ball per foot: the foot rolls over it in terminal stance, and its height there sets the pelvis's over the
    // stance foot and so where the other foot comes down. A clip's two feet may stand differently on the same skeleton
    // (Bandai youthful_001: the right ball 6.8 mm higher than the left; with the two pooled the right foot rolled over
    // a ball 7 mm below the clip's, the pelvis rode 4-9 mm low through its terminal stance, and the left heel skimmed
    // the floor for 100 ms before its contact, detected 19.5 ms late). A foot's own height counts only where it lies
    // more than BALL_DEAD_BAND from the two feet's (a tuned round figure: well above the percentile's sampling noise,
    // 0.07 mm between the built-in gait's mirrored feet, and far below the offsets it is for; without it that noise
    // alone moved office-small's twisting mezzanine walk's level steps in room D 5.3 mm into the floor). The heel and
    // the toe tip stay pooled: their lowest heights come from different postures (loading, push-off), and taken per
    // foot they set a sole the clip's foot never stands on (CMU 07_01's right foot: heel 17.5 mm higher and toe tip
    // 34 mm lower than the left's, its knee then 17.7° off the clip; the toe tip alone per foot raised the 28 clips'
    // mean event offset from 8.38 to 8.62 ms).
    constexpr double BALL_DEAD_BAND = 0.0005;
    for (int i = 0; i < 3; ++i) {
        if (z[0][size_t(i)].empty() || z[1][size_t(i)].empty()) continue;
        std::vector<double> both = z[0][size_t(i)];
        both.insert(both.end(), z[1][size_t(i)].begin(), z[1][size_t(i)].end());
        const double pooled = low(both);
        for (int s = 0; s < 2; ++s) {
            double h = pooled;
            if (i == BALL) {
                const double own = low(z[size_t(s)][size_t(i)]) - pooled;
                h += std::copysign(std::max(0.0, std::abs(own) - BALL_DEAD_BAND), own);
            }
            geo.lift[s][i] = std::clamp(geo.lift[s][i] + h * bodyScale, -0.05, 0.1);
        }
    }
    return geo;
}

} // namespace host::walkdetail
