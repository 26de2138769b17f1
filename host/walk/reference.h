#pragma once
// What one walk takes from its reference clip and its trajectory (internal to host/walk): the trajectory as a
// polyline by horizontal arc length, the reference's curves with the walk's stride and body applied, and the sole
// geometry calibrated on the clip.

#include "gait/gait.h"
#include "walk/legs.h"
#include "walk/spline.h"
#include "walk/walk.h"

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace host::walkdetail {

constexpr int FRAMES_PER_STEP = 100; // φ += 0.01 per frame
constexpr double DPHI = 1.0 / FRAMES_PER_STEP;
constexpr int HISTORY = 6; // frames in the local cubic fits

// The trajectory resampled at equal horizontal arc length.
struct Polyline {
    std::vector<glm::dvec3> p;
    std::vector<double> arc;
    double length() const { return arc.empty() ? 0 : arc.back(); }
    glm::dvec3 at(double s) const {
        s = std::clamp(s, 0.0, length());
        const size_t i = size_t(std::upper_bound(arc.begin(), arc.end(), s) - arc.begin());
        if (i == 0) return p.front();
        if (i >= p.size()) return p.back();
        const double t = (s - arc[i - 1]) / std::max(1e-12, arc[i] - arc[i - 1]);
        return glm::mix(p[i - 1], p[i], t);
    }
    // Arc length of the point nearest q (horizontal).
    double project(const glm::dvec3& q) const {
        double best = 1e300, bestS = 0;
        for (size_t i = 0; i + 1 < p.size(); ++i) {
            const glm::dvec2 a(p[i]), b(p[i + 1]), x(q);
            const glm::dvec2 ab = b - a;
            const double L2 = glm::dot(ab, ab);
            const double t = L2 > 0 ? std::clamp(glm::dot(x - a, ab) / L2, 0.0, 1.0) : 0.0;
            const double d = glm::length(a + ab * t - x);
            if (d < best) best = d, bestS = arc[i] + t * (arc[i + 1] - arc[i]);
        }
        return bestS;
    }
    // Arc length of the point nearest q among the parts of the polyline within arc lengths [lo, hi]: horizontal
    // distance, plus 5 times the height difference beyond 0.5 m, so that a storey above or below the walked one is
    // not taken for it where the trajectory passes over itself.
    double projectNear(const glm::dvec3& q, double lo, double hi) const {
        double best = 1e300, bestS = std::clamp(lo, 0.0, length());
        for (size_t i = 0; i + 1 < p.size(); ++i) {
            if (arc[i + 1] < lo || arc[i] > hi) continue;
            const glm::dvec2 a(p[i]), b(p[i + 1]), x(q);
            const glm::dvec2 ab = b - a;
            const double L2 = glm::dot(ab, ab);
            const double t = L2 > 0 ? std::clamp(glm::dot(x - a, ab) / L2, 0.0, 1.0) : 0.0;
            const double z = p[i].z + t * (p[i + 1].z - p[i].z);
            const double d = glm::length(a + ab * t - x) + 5.0 * std::max(0.0, std::abs(q.z - z) - 0.5);
            if (d < best) best = d, bestS = arc[i] + t * (arc[i + 1] - arc[i]);
        }
        return bestS;
    }
};

Polyline makePolyline(const std::vector<glm::dvec3>& pts);
/// The polyline resampled at `spacing` metres of horizontal arc length (both ends kept).
Polyline resample(const Polyline& l, double spacing);

// Everything one walk needs from the reference, per leading side.
struct WalkReference {
    const GaitReference* ref = nullptr;
    double stride = 0, stepTime = 0, stepWidth = 0, scale = 1, bodyScale = 1;
    double toeOff[2] = {0.2, 0.2};
    double restZ[2][2] = {}; // [lead][ankle]: lowest ankle height above the floor over the step
    /// Metres the clip's leading heel moves on along the step's heading from its detected contact to φ 0.3, mean over
    /// its steps, on the subject's body: the detected contact (the foot centre's fastest descent) comes before the
    /// heel is down, and the clip's heel comes to rest that far ahead of where the contact's posture holds it. The
    /// level footprint, where the heel rests, lies that far ahead of the key-frame's heel (levelNaturalLanding).
    double heelSettle = 0;
    /// Metres the clip's stance ball (the sole point under the toe joint) moves on along the step's heading from φ 0.3
    /// (the foot flat) to the step's end (the swing foot's detected contact), mean over its steps, on the subject's
    /// body: the clip's rigid foot rolls and slides forward over its forefoot in late stance, where the walk's stance
    /// foot pivots about its planted ball, so the key-frame posture at contact puts the swing heel that much short of
    /// the clip's on the walk's foot (levelNaturalLanding, WalkConfig::forefootAdvance).
    double forefootAdvance = 0;

    // Tables filled once per walk (prepareReference): the clip's values at the step's frames (φ = i / 100), its end
    // slopes from the local cubic fits, and the key-frame ankle positions.
    std::array<std::array<std::array<double, FRAMES_PER_STEP + 1>, DHM_DOFS>, 2> frameValue{}; // [lead][dof][i]
    std::array<std::array<double, DHM_DOFS>, 2> slope0{}, slope1{};                            // [lead][dof]
    std::array<std::array<std::array<glm::dvec3, FRAMES_PER_STEP + 1>, 2>, 2> frameAnkle{};    // [lead][ankle][i]
    std::array<std::array<glm::dvec3, 2>, 2> ankleSlope0{}, ankleSlope1{};                     // [lead][ankle]

    // The range each leg DOF may take: the DHM's range of motion widened to what the clip itself does (a clip's
    // trailing ankle passes the 20° of active dorsiflexion under body weight). The key-frames lie in it, so the
    // target posture and the frames that reach it clamp alike.
    std::array<double, DHM_DOFS> rangeMin{}, rangeMax{};
    double clampToRange(int d, double v) const { return std::clamp(v, rangeMin[size_t(d)], rangeMax[size_t(d)]); }

    // The clip's step curves as this walk uses them: changed for its speed (adaptToSpeed), else the clip's own.
    std::array<std::array<PhaseCurve, DHM_DOFS>, 2> curves;
    std::array<std::array<std::array<PhaseCurve, 3>, 2>, 2> ankles; ///< GaitReference::stepAnkles, likewise
    /// Dimensionless speed of the walk less the clip's (speed_norms.h); 0 when the curves are the clip's own.
    double speedChange = 0;

    static int li(Side s) { return s == Side::Left ? 0 : 1; }
    const PhaseCurve& curve(Side lead, int d) const { return curves[size_t(li(lead))][size_t(d)]; }
    /// The key-frame posture at a step phase from these curves (GaitReference::postureAtPhase of the adapted clip).
    DhmPosture postureAtPhase(Side lead, double phi) const {
        DhmPosture q{};
        for (int d = 0; d < DHM_DOFS; ++d) q[size_t(d)] = curve(lead, d).at(phi);
        return q;
    }
    double value(Side lead, int d, double phi) const { return curve(lead, d).at(phi); }
    double valueAt(Side lead, int d, int frame) const { return frameValue[size_t(li(lead))][size_t(d)][size_t(frame)]; }
    double slopeAt0(Side lead, int d) const { return slope0[size_t(li(lead))][size_t(d)]; }
    double slopeAt1(Side lead, int d) const { return slope1[size_t(li(lead))][size_t(d)]; }
    // The key-frame ankle of `ankleSide` relative to the pelvis, heading frame, adapted to stride and body.
    glm::dvec3 relAnkle(Side lead, Side ankleSide, double phi) const {
        const auto& a = ankles[size_t(li(lead))][size_t(li(ankleSide))];
        const double ax = a[0].at(phi), ay = a[1].at(phi), az = a[2].at(phi);
        glm::dvec3 r(ax - value(lead, 0, phi), ay - value(lead, 1, phi), az - value(lead, 2, phi));
        r.x *= scale;
        return r * bodyScale;
    }
    const glm::dvec3& relAnkleAt(Side lead, Side ankleSide, int frame) const {
        return frameAnkle[size_t(li(lead))][size_t(li(ankleSide))][size_t(frame)];
    }
    const glm::dvec3& relAnkleSlopeAt0(Side lead, Side ankleSide) const {
        return ankleSlope0[size_t(li(lead))][size_t(li(ankleSide))];
    }
    const glm::dvec3& relAnkleSlopeAt1(Side lead, Side ankleSide) const {
        return ankleSlope1[size_t(li(lead))][size_t(li(ankleSide))];
    }
};

/// The reference as one walk uses it: stride ratio, body scale, step width, toe-off phases, its curves changed for the
/// walk's speed (WalkConfig::speedAdaptation). Inputs already checked.
WalkReference prepareReference(const WalkConfig& cfg, const GaitReference& reference, const DhmBody& subject,
                               double stride, double cadence);

/// The subject's sole geometry with each sole point's lift corrected so that its lowest height over the reference
/// clip (2nd percentile) lies on the clip's floor, which absorbs marker and floor-estimate offsets of a few mm: the
/// ball per foot (each foot rolls over its own), the heel and the toe tip over both feet.
FootGeometry calibratedFootGeometry(const GaitReference& reference, const DhmBody& subject, double bodyScale);

} // namespace host::walkdetail
