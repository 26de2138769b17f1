#pragma once
// Internal to host/walk: the walker that synthesises a walk step by step (synthesis.cpp) and keeps the trailing foot
// on the ground (foot_pin.cpp), with the target posture of each step (target_posture.cpp).

#include "core/context.h"
#include "walk/legs.h"
#include "walk/reference.h"
#include "walk/terrain.h"
#include "walk/walk.h"
#include "walk/walk_points.h"

#include <algorithm>
#include <array>
#include <ctime>
#include <limits>
#include <optional>

namespace host::walkdetail {

/// CPU seconds of the calling thread: a step's compute time whatever else the machine runs.
inline double threadCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
/// 3x² − 2x³ of x clamped to [0, 1].
inline double smoothstep(double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x * x * (3 - 2 * x);
}

// Metres a landing heel (and a trailing sole point coming down off its layout's place) may lie below the highest walk
// point within 3 cm of it: half the walks' 5 mm penetration bound, the other half left to the stance foot's roll over
// the points under ball and toe tip.
constexpr double HEEL_SINK = 0.0025;
// The trailing leg's pinned joints: hip flexion, abduction, knee, ankle, toe, hip rotation.
constexpr int PIN_DOFS = 6;
// φ at which the trailing foot leaves its tread on stairs: stance takes 65 % of the stair cycle (Beaulieu et al. 2008,
// Gait Posture 27:564: 65:35 to 70:30 in descent, against 59:41 on level ground), so double support lasts 15 % of the
// cycle, 0.3 of a step.
constexpr double STAIR_TOE_OFF = 0.3;
// Radians toe down at which a foot going down a flight lands on its next tread, forefoot first.
constexpr double STAIR_LANDING_PITCH = 15.0 * 3.14159265358979323846 / 180.0;

// One stair step as the terrain plans it: where the swing heel lands (local metres, on the tread's height), the
// foot's yaw, the heading at the end of the step and the riser crossed (metres, + up).
struct StairPlan {
    glm::dvec3 heel{0.0};
    double yaw = 0, heading = 0;
    double riser = 0;
    double landingPitch = 0; ///< radians toe down at contact (a forefoot landing going down a flight), else 0
    std::string note;        ///< a fallback the plan took (reported with the step), or empty
    bool join = false;       ///< step-to: the trailing foot joins the stance foot on its tread
    bool ontoLevel = false;  ///< the footprint lies on the stance foot's surface (only the trailing foot is across a
                             ///< riser): the stance leg walks as on the level
    bool last = false;
    bool ontoTread = false; ///< the footprint lies on a tread of the flight (not a landing or the floor)
};
// The stance foot of a stair step: it turns flat about `pivot` (a sole point, kept at pivotAt) from its ankle angle at
// the step's start. `rests`: the sole points over walk points of the tread's height (a toe tip that hangs over the
// nosing going down, a heel over it going up, rest on nothing); the pivot always rests.
// `capAnkle`: once down, the stance ankle dorsiflexes no further than the stair gait's curve (ascending where `up`);
// where laying the foot flat would take more, the heel rises, the foot turning about its ball. With `capPeak` the cap
// is the curve's peak dorsiflexion instead (people's mean peak): the step after the top going up, whose stance foot
// landed flat on the floor.
struct StairFoot {
    int pivot = HEEL;
    glm::dvec3 pivotAt{0.0};
    double yaw = 0, ankle0 = 0;
    std::array<bool, 3> rests{true, true, true};
    bool capAnkle = false, capPeak = false, up = true;
    glm::dvec3 ballAt{0.0}; ///< where the ball rests as the heel rises (a heel pivot)
    glm::dvec3 tipAt{0.0};  ///< where the toe tip rests on a foot rolled onto it (a heel pivot; its z unused)
};

// A level step's state between its stages (level_step.h), and its clearance lift's (level_swing.cpp).
struct LevelStep;
struct StairStep;
// The trailing foot of a stair step while it stays on its tread: its plants and the pitch its heel has risen by.
struct TrailingFoot {
    glm::dvec3 ankle{0.0}, toe{0.0}, tip{0.0}, axis{0.0};
    double yaw = 0, toe0 = 0, pitch = 0;
    bool released = false;
    // The last pinned frame's hip rotation (NaN before the first) and the toe joint's slope found there: the next
    // frame starts from them.
    double rotation = std::numeric_limits<double>::quiet_NaN(), tipSlope = 0;
    // The dorsiflexion (radians) its ankle does not exceed at this frame (the stair gait's curve): the heel rises
    // further where the leg's reach would take more.
    double ankleCap = std::numeric_limits<double>::infinity();
    // The least pitch past the cap's search that did not reach (+inf before one).
    double unreached = std::numeric_limits<double>::infinity();
};
// The stance ankle's solves carried from one stair frame to the next: the flat foot's dorsiflexion (NaN before the
// first frame), the slopes of the tilt and roll that the secant steps found, and the converged roll and hip rotation.
struct StanceWarm {
    double flat = std::numeric_limits<double>::quiet_NaN(), flatSlope = 0, rollSlope = 0;
    double roll = std::numeric_limits<double>::quiet_NaN(), rotation = 0;
    // The Jacobian of the foot's tilt, roll and yaw error in the flat ankle, roll and hip rotation (stairStance's
    // Newton steps), valid once `haveJ`.
    std::array<std::array<double, 3>, 3> J{};
    bool haveJ = false;
    // The hip rotation that held the toes of a foot carried on its ball in the flat foot's direction at the frame
    // before (NaN before one did).
    double toesRotation = std::numeric_limits<double>::quiet_NaN();
};
struct LevelClearance;
struct FrameWork;

class Walker {
  public:
    Walker(Context& ctx, const WalkConfig& cfg, const WalkPointGrid& grid, const WalkReference& ref,
           const DhmBody& body, const FootGeometry& geo)
        : m_ctx(ctx), m_cfg(cfg), m_query(grid), m_ref(ref), m_body(body), m_geo(geo) {
        prepareClipFootYaw();
        prepareNeutralFoot();
    }
    const FootGeometry& geometry() const { return m_geo; }

    /// `floorLine`: the trajectory's walk-surface points (same arc length as `path`); it chooses the storey walked
    /// and gives the terrain profile. Both must outlive the walker.
    Status start(const Polyline& path, const Polyline& floorLine, WalkResult& out);
    const Terrain& terrain() const { return m_terrain; }
    /// Arc length along the trajectory reached by the pelvis after the last step.
    double progress() const { return m_arc; }
    const WalkPointQuery& query() const { return m_query; }
    // One step; false when the walk ends (goal reached or nothing ahead).
    Result<bool> step(const Polyline& path, const Polyline& goals, WalkResult& out);

  private:
    Result<bool> levelStep(const Polyline& path, const Polyline& goals, WalkResult& out);
    // The level step's stages, in order. A6: the sub-goal, the locomotion vector and the step's nominal length;
    // false when the walk ends there.
    bool levelLocomotion(LevelStep& s, const Polyline& path, const Polyline& goals, const WalkResult& out) const;
    // A7: the target posture at contact and the stance foot as it will stand at φ = 1.
    void levelTargetPosture(LevelStep& s, const WalkResult& out) const;
    // The footprint search around the natural landing, shortening the step until the target posture reaches it;
    // an error when no walk points lie ahead.
    Status levelFootprint(LevelStep& s, const Polyline& path, WalkResult& out);
    void levelNaturalLanding(const LevelStep& s, double& along, double& side) const;
    // The footprint `back` metres behind the one found, searched without shifts, taken where its target is reached
    // better.
    void levelFootprintBehind(LevelStep& s, const FootprintSearchConfig& cfg, double back, double& minHeel);
    // An error (and the step's fallback) where the footprint found lies less than a quarter of the `along` asked ahead
    // of the stance heel: a step in place.
    Status levelStepInPlace(LevelStep& s, double along, WalkResult& out);
    // The target posture's swing ankle dorsiflexed until its ball and toe tip are not below the walk surface.
    void levelHeelFirst(LevelStep& s, double minHeel);
    // Before a riser: the footprint moved back along the foot until its ball and toe tip are clear of the step ahead.
    void levelToeShortOfStep(LevelStep& s, double minHeel);
    // A8: the splines of the DOF towards `target`.
    void levelSplines(LevelStep& s, const DhmPosture& target, const WalkResult& out) const;
    DhmPose levelStanceFrame(const LevelStep& s, int frame, PlantedFoot& foot, bool& flat, DhmPosture& q) const;
    // A9: the swing ankle's path relative to the pelvis.
    void levelSwingPath(LevelStep& s, const WalkResult& out) const;
    // The frames' stance leg and pelvis; then the swing ankle's path and the trailing foot pinned through double
    // support.
    void levelStanceFrames(LevelStep& s);
    void levelTrailingFrames(LevelStep& s);
    // The frames' swing leg after toe-off.
    void levelSwingFrames(LevelStep& s);
    // The swing sole lifted clear of the walk points.
    void levelClearance(LevelStep& s);
    bool measureShortfall(const LevelStep& s, LevelClearance& c) const;
    double lowestSample(const LevelStep& s, const FrameWork& w, double want, LevelClearance& c, int frame) const;
    void liftSwing(LevelStep& s, LevelClearance& c) const;
    double liftFrame(LevelStep& s, int frame, const PlantedFoot& foot, size_t low, double e, double prevVault) const;
    // The frames join the walk, the swing foot becomes the stance foot; false when this was the last step.
    bool levelCommit(LevelStep& s, WalkResult& out, double t0);
    // The stance frames; with a twisting stance foot, the target solved again on the foot as the frames leave it.
    void levelResolveOnFrames(LevelStep& s, const WalkResult& out);
    Result<bool> stairStep(const StairPlan& plan, WalkResult& out);
    // The stair step's stages (stairs.cpp; stair_trailing.cpp, stair_swing.cpp; the stance leg's solves below in
    // stair_stance.cpp): A7 target posture, A8 stance frames with the trailing foot, A9 swing path, clearance, commit.
    void stairTarget(StairStep& s);
    void stairStanceFrames(StairStep& s);
    TrailingFoot trailingFoot(const StairStep& s) const;
    bool pinTrailingFoot(Side sw, TrailingFoot& t, DhmPosture& q, DhmPose& pose) const;
    void stairSwingPath(StairStep& s);
    void stairSwingFrame(StairStep& s, int i);
    void stairClearance(StairStep& s);
    void stairCommit(StairStep& s, WalkResult& out);
    // The stair step that the terrain asks for next, if any (a riser ahead with no room for a level footprint before
    // it, or the trailing foot on another tread across a riser); `levelCap` receives how far (metres along the path
    // from the stance heel) a level footprint's toe may reach, or +inf.
    std::optional<StairPlan> planStairStep(const Polyline& path, double& levelCap);
    StairPlan stairPlanAt(const Polyline& path, double sh, int onSeg, double riser) const;
    double arcOf(const glm::dvec3& p) const; // arc length of p on the floor line near the walk's progress
    void flattenFoot(DhmPosture& q, Side side, DhmPose& pose, const std::array<bool, 3>& rests,
                     double* slope = nullptr) const;
    void levelFootRoll(DhmPosture& q, Side side, DhmPose& pose, double* slope = nullptr) const;
    DhmPose stairStance(DhmPosture& q, Side stance, const StairFoot& foot, double phi,
                        StanceWarm* warm = nullptr) const;
    bool stanceNewton(DhmPosture& q, Side stance, const StairFoot& foot, double w, double phi, StanceWarm& warm,
                      DhmPose& pose) const;
    double stanceAnkle(const StairFoot& foot, double w, double phi, double flat) const;
    void flattenToes(DhmPosture& q, Side side, DhmPose& pose) const;
    void flatFootJoints(Side side, const glm::dvec3& heel, double yaw, glm::dvec3& ankle, glm::dvec3& toe) const;
    double reachFoot(DhmPosture& q, Side side, const DhmPose& pelvisPose, const glm::dvec3& heel, double yaw,
                     double pitch) const;
    void prepareNeutralFoot();
    std::optional<double> ground(const glm::dvec3& p, double below = 0.3, double above = 0.1) const {
        return m_query.surfaceHeight(p, 0.03, below, above);
    }
    double historySlope(const WalkResult& out, int d, double fallback) const;
    // Whether walk points lie on the trajectory beyond `centre` (within 2 m along it, at centre's height ± 0.25 m,
    // within `radius` of a sample every 10 cm).
    bool walkSurfaceResumes(const Polyline& path, const glm::dvec3& centre, double radius = 0.03) const {
        const double s0 = arcOf(centre);
        for (double s = s0 + 0.2; s <= std::min(path.length(), s0 + 2.0); s += 0.1) {
            glm::dvec3 p = path.at(s);
            p.z = centre.z;
            if (m_query.surfaceHeight(p, radius, 0.25, 0.25)) return true;
        }
        return false;
    }
    glm::dvec3 historyAnkleSlope(const WalkResult& out, Side side, const glm::dvec3& fallback) const;
    // The target posture's CCD: the swing heel onto xf within the tolerance, and no lower than minHeel.
    double solveTarget(DhmPosture& q, Side stance, const PlantedFoot& foot, const glm::dvec3& xf, int& sweeps,
                       double minHeel = -std::numeric_limits<double>::infinity());
    std::array<glm::dvec3, 5> swingSamples(const DhmPose& pose, Side side) const;
    void pinLeg(DhmPosture& q, Side side, const DhmPose& pose, PlantedFoot& foot, bool heightOnly = false) const;
    // The clip's stance-foot yaw relative to the heading at each frame of a step, per leading side (the pivot over
    // the forefoot follows it).
    void prepareClipFootYaw();
    // The stance foot at a frame once it is flat: its yaw held by the stance hip's rotation, or, rolling over the
    // forefoot with one point on the ground, pivoting about that point as the clip's foot turns.
    DhmPose standFlat(DhmPosture& q, Side stance, PlantedFoot& foot, int frame, bool twist) const;
    // Whether the stance foot standing as `p` pivots over its forefoot: one forefoot point carries, the heel and the
    // other forefoot point are clear of their plants (PIVOT_CLEAR).
    bool pivotsOnForefoot(const DhmPose& p, Side stance, const PlantedFoot& f) const;
    // The flat stance foot turned from its plants to yaw `to` about the sole point that carries the turned foot, q
    // placed on it (stance_foot.cpp); where no point carries its own turn the foot holds its yaw in this frame.
    // foot.twistTo receives `to`.
    DhmPose twistStanceFoot(DhmPosture& q, Side stance, PlantedFoot& foot, double to) const;
    std::array<double, 3> soleHeights(const DhmPose& p, Side stance) const;
    bool lowerRaisedPlants(const DhmPose& p, Side stance, PlantedFoot& foot) const;
    void planeMissingPlants(PlantedFoot& foot) const;

    Context& m_ctx;
    const WalkConfig& m_cfg;
    WalkPointQuery m_query;
    const WalkReference& m_ref;
    const DhmBody& m_body;
    FootGeometry m_geo;
    Side m_stance = Side::Left;
    PlantedFoot m_feet[2]; // by side
    double m_heading = 0;
    bool m_stanceFlat = false; // the stance foot has come down flat (its yaw is held)
    std::array<std::array<double, FRAMES_PER_STEP + 1>, 2> m_clipFootYaw{}; // [lead][frame], radians
    // A flat foot's ankle, toe joint, ball and toe tip sole points from its heel sole point.
    glm::dvec3 m_neutralAnkle[2], m_neutralToe[2], m_neutralBall[2], m_neutralTip[2];
    const Polyline* m_floor = nullptr;
    Terrain m_terrain;
    double m_arc = 0;           // the pelvis's arc length along the trajectory
    double m_levelCap = 0;      // metres along the path from the stance heel a level footprint's toe may reach
    bool m_stairCapped = false; // the last stair step's stance ankle kept to the stair gait's (StairFoot::capAnkle)
};

} // namespace host::walkdetail
