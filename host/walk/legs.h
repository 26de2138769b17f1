#pragma once
// Leg geometry of the micro level (internal to host/walk): sole points,
// footprints laid flat, placing the pelvis on the stance foot without sliding
// (the legs' IK is dhmLegIk).

#include "dhm/dhm.h"
#include "walk/walk_points.h"

#include <array>
#include <cmath>
#include <limits>

namespace host {
struct WalkResult;
struct GaitReference;
} // namespace host

namespace host::walkdetail {

constexpr int HEEL = 0, BALL = 1, TIP = 2;

/// An angle (radians) wrapped to [-π, π].
inline double wrapPi(double a) {
    constexpr double PI = 3.14159265358979323846;
    if (a >= -PI && a <= PI) return a; // what remainder gives there, without its division (a hot path)
    return std::remainder(a, 2 * PI);
}
/// Metres above its plant's height within which a sole point counts as touching down (the walk metrics' contact
/// band): it keeps the place where it came this close.
constexpr double TOUCH_BAND = 0.001;
/// Metres: a stance sole point this close above (or below) a walk point within the 3 cm disc under it is supported
/// there (WalkMetrics::unsupportedSteps). 1 cm: well over the float bound the walks are held to (5 mm), so that a
/// floating foot is counted by the float and a foot without any walk point under it by this.
constexpr double SUPPORT_BAND = 0.01;
/// Metres: how far in plan an unsupported stance sole point looks for the walk surface below it (up to 0.3 m down,
/// the window of the metrics' other look-ups): about half a stair tread's depth (0.25-0.3 m), so that a sole point
/// anywhere over a tread whose walk points are sparse (one centroid per coarse voxel) finds that tread.
constexpr double SUPPORT_SEARCH_RADIUS = 0.15;
/// A stance foot rolling over its forefoot pivots about the one point on the ground once the heel and the other
/// forefoot point are this far (metres) above their plants (three times the contact band: clear of the walk metrics'
/// contact test too).
constexpr double PIVOT_CLEAR = 0.003;

/// The loaded contact point of a foot (issue 18's slip rule): of its sole points within TOUCH_BAND of the ground
/// (`height` above it, metres: heel, ball, toe tip), the lowest, a point further forward only where it lies more
/// than LOAD_TIE lower than the ones behind it, so that a flat foot is carried by its heel until the heel rises
/// (then the ball, then the toe tip). -1 where none is that close. The walk metrics measure the slip at this point,
/// and the twisting stance foot turns about it.
constexpr double LOAD_TIE = 1e-4;
inline int loadedSolePoint(const std::array<double, 3>& height) {
    int at = -1;
    for (int i = 0; i < 3; ++i)
        if (height[size_t(i)] < TOUCH_BAND && (at < 0 || height[size_t(i)] < height[size_t(at)] - LOAD_TIE)) at = i;
    return at;
}

/// Forward kinematics of the pelvis and the legs only: the entries Pelvis and HipL … HeelR are set, the upper
/// body's stay zero. The walk's geometry reads nothing above the pelvis, and this costs 17 of the full FK's 41
/// sine-cosine pairs, fewer where a link's angles are those of the last call on this thread (its rotation is then
/// reused), or where a DOF's angle is (its sine and cosine are), or the pelvis's angles are (its rotation is). Same
/// products in the same order as dhmForwardKinematics, so the same values.
DhmPose legPose(const DhmBody& body, const DhmPosture& q);
/// Recomputes the points of one leg in `pose` for q from the pose's pelvis entry (its position and rotation must
/// be q's): at most 7 sine-cosine pairs, for the solvers that move one leg's joints.
void updateLeg(const DhmBody& body, const DhmPosture& q, Side side, DhmPose& pose);

/// Per-body constants: how far each sole point's DHM point sits above the sole,
/// and the flat foot's layout.
struct FootGeometry {
    /// Heel, toe joint (ball), toe tip: metres above the sole in the neutral posture, per foot ([0] left, [1]
    /// right): the body's left foot for both (footGeometry); calibrated on a clip, each foot's ball its own
    /// (calibratedFootGeometry).
    double lift[2][3] = {{0, 0, 0}, {0, 0, 0}};
    glm::dvec2 offset[3];  ///< sole points relative to the heel in the neutral
                           ///< foot (x forward, y left)
    double length = 0.25;  ///< heel to toe tip, metres
    double neutralYaw = 0; ///< direction heel → ball in the neutral posture (radians)
};
FootGeometry footGeometry(const DhmBody& body);

/// Sole points of one foot in a pose: heel, ball (under the toe joint), toe tip. The heel and the toe tip are points
/// of their segments (`lift` below the DHM point along the segment's up axis). The ball is the lowest point of the
/// pad about the toe joint, `lift` straight below it: the foot turns about the toe joint in the forefoot rocker, and a
/// point fixed in the foot would be dragged over the floor by lift × the turn (2 mm and more) while it still touches.
std::array<glm::dvec3, 3> solePoints(const DhmPose& pose, Side side, const FootGeometry& g);
/// Yaw of a foot (heel → ball direction, less the neutral one).
double footYaw(const DhmPose& pose, Side side, const FootGeometry& g);

/// A foot standing on the ground: where its sole points are when it lies flat.
struct PlantedFoot {
    std::array<glm::dvec3, 3> sole;
    double yaw = 0;
    /// Which sole points have touched down: their plants are where they touched. The others' plants come from the
    /// flat foot's layout until they touch (a foot rolling onto its toe tip brings the tip down a little off the
    /// layout's place, and pinning it there would drag the foot).
    std::array<bool, 3> touched{};
    int carrier = HEEL; ///< the sole point that carried the body last (touched)
    /// Rolling over the forefoot with one point on the ground, the foot pivots about it: its yaw where the pivot
    /// began and the clip's stance-foot yaw (relative to the heading) at that phase; NaN while it does not pivot.
    double pivotYaw = std::numeric_limits<double>::quiet_NaN();
    double pivotClipYaw = std::numeric_limits<double>::quiet_NaN();
    /// Twisting flat about its carrier (WalkConfig::stanceFootTwist): its yaw when it came flat and the clip's
    /// stance-foot yaw (relative to the heading) then; NaN before.
    double twistYaw = std::numeric_limits<double>::quiet_NaN();
    double twistClipYaw = std::numeric_limits<double>::quiet_NaN();
    /// The sole point the foot last twisted about, or -1: while it touches, the body is placed on it horizontally
    /// (restOnFootTracked), whichever point is deepest, so that it keeps its place whatever re-places the body
    /// (a vault over the stance forefoot included).
    int twistedAbout = -1;
    /// The yaw the flat foot twisted towards in this frame (NaN where it did not twist): a re-placement of the frame
    /// (the clearance vault) twists it again from the frame before as re-placed.
    double twistTo = std::numeric_limits<double>::quiet_NaN();
};
/// The foot laid flat around sole point `fixedPoint` (kept where it is), the
/// others on the walk points beneath: the highest within 3 cm horizontally and 5 cm of the fixed point's height, else
/// the local surface where a walk point lies within 5 cm, within the height a 20° walk surface spans over the distance
/// from the fixed point plus 1 cm (or at the fixed point's height where there are none).
PlantedFoot plantFoot(const std::array<glm::dvec3, 3>& sole, double yaw, int fixedPoint, Side side,
                      const FootGeometry& g, const WalkPointQuery* ground);

/// Sets the stance hip's internal rotation so that the stance foot keeps `yaw`,
/// then the pelvis position so that the foot rests on its planted sole points
/// (the one that lifts the body highest carries it: heel, ball or toe tip
/// rocker). Returns the pose; `anchor` receives the carrying sole point.
DhmPose placeOnStance(const DhmBody& body, DhmPosture& q, Side stance, const PlantedFoot& foot, const FootGeometry& g,
                      bool correctYaw, int* anchor = nullptr);

/// Turns the hip's internal rotation of `side` so that its foot points at `yaw` (closed form; `pose` must be q's and is
/// updated). Unchanged where the hip's rotation cannot reach that yaw.
void holdFootYaw(const DhmBody& body, DhmPosture& q, Side side, double yaw, const FootGeometry& g, DhmPose& pose);

/// The sole point (HEEL, BALL, TIP) that lies deepest below its plant (the first on a tie), and in `rise` how far
/// (metres) the body must move up to put it on its plant.
int deepestSolePoint(const PlantedFoot& foot, const std::array<glm::dvec3, 3>& sole, double& rise);

/// The second half of placeOnStance: `pose` (of q with the pelvis at the origin) is moved so that the stance foot
/// rests on its planted sole points, and q's pelvis position set to match.
void restOnStance(DhmPose& pose, DhmPosture& q, Side stance, const PlantedFoot& foot, const FootGeometry& g,
                  int* anchor = nullptr);

/// placeOnStance for the walk's own stance foot: the carrying sole point holds the body vertically; horizontally the
/// body stays on the last carrier until the new one has touched down, and a point that touches keeps that place.
/// Updates the foot's touched plants. With `ground`, a sole point is also on the ground within TOUCH_BAND of the
/// highest walk point within 3 cm beneath it (the walk metrics' contact test), and the touched point the metrics load
/// (loadedSolePoint over those heights) holds the body horizontally.
DhmPose standOnFoot(const DhmBody& body, DhmPosture& q, Side stance, PlantedFoot& foot, const FootGeometry& g,
                    bool correctYaw, int* anchor = nullptr, const WalkPointQuery* ground = nullptr);
/// The same from a pose of q with the pelvis at the origin (placed in place).
void restOnFootTracked(DhmPose& pose, DhmPosture& q, Side stance, PlantedFoot& foot, const FootGeometry& g,
                       int* anchor = nullptr, const WalkPointQuery* ground = nullptr);

/// The walk's metrics (WalkMetrics, the per-step slip, penetration and float) from its frames, over `ground`, with
/// the body's foot geometry: what synthesiseWalk reports, measured again on frames that may have been changed.
void computeWalkMetrics(WalkResult& walk, const GaitReference& reference, const WalkPointQuery& ground,
                        const FootGeometry& geo);

inline int dof(DhmDof d, Side s) { // a left-leg DOF moved to `s`
    return s == Side::Left ? int(d) : int(d) + 7;
}
inline Side other(Side s) {
    return s == Side::Left ? Side::Right : Side::Left;
}
inline DhmPoint pt(DhmPoint leftPoint, Side s) {
    return s == Side::Left ? leftPoint : dhmMirrorPoint(leftPoint);
}

} // namespace host::walkdetail
