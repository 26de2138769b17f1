#pragma once
// Internal to host/walk: the walker that synthesises a walk step by step (synthesis.cpp) and keeps the trailing foot
// on the ground (foot_pin.cpp), with the target posture of each step (target_posture.cpp).

#include "core/context.h"
#include "walk/legs.h"
#include "walk/reference.h"
#include "walk/walk.h"
#include "walk/walk_points.h"

#include <array>
#include <optional>

namespace host::walkdetail {

// The trailing leg's pinned joints: hip flexion, abduction, knee, ankle, toe, hip rotation.
constexpr int PIN_DOFS = 6;

class Walker {
  public:
    Walker(Context& ctx, const WalkConfig& cfg, const WalkPointGrid& grid, const WalkReference& ref,
           const DhmBody& body, const FootGeometry& geo)
        : m_ctx(ctx), m_cfg(cfg), m_query(grid), m_ref(ref), m_body(body), m_geo(geo) {
        prepareClipFootYaw();
    }
    const FootGeometry& geometry() const { return m_geo; }

    Status start(const Polyline& path, WalkResult& out);
    const WalkPointQuery& query() const { return m_query; }
    // One step; false when the walk ends (goal reached or nothing ahead).
    Result<bool> step(const Polyline& path, const Polyline& goals, WalkResult& out);

  private:
    std::optional<double> ground(const glm::dvec3& p, double below = 0.3, double above = 0.1) const {
        return m_query.surfaceHeight(p, 0.03, below, above);
    }
    double historySlope(const WalkResult& out, int d, double fallback) const;
    // Whether walk points lie on the trajectory beyond `centre` (within 2 m along it, at centre's height ± 0.25 m).
    bool walkSurfaceResumes(const Polyline& path, const glm::dvec3& centre) const {
        const double s0 = path.project(centre);
        for (double s = s0 + 0.2; s <= std::min(path.length(), s0 + 2.0); s += 0.1) {
            glm::dvec3 p = path.at(s);
            p.z = centre.z;
            if (ground(p, 0.25, 0.25)) return true;
        }
        return false;
    }
    glm::dvec3 historyAnkleSlope(const WalkResult& out, Side side, const glm::dvec3& fallback) const;
    double solveTarget(DhmPosture& q, Side stance, const PlantedFoot& foot, const glm::dvec3& xf, int& sweeps);
    std::array<glm::dvec3, 5> swingSamples(const DhmPose& pose, Side side) const;
    void pinLeg(DhmPosture& q, Side side, const DhmPose& pose, PlantedFoot& foot, bool heightOnly = false) const;
    // The clip's stance-foot yaw relative to the heading at each frame of a step, per leading side (the pivot over
    // the forefoot follows it).
    void prepareClipFootYaw();
    // The stance foot at a frame once it is flat: its yaw held by the stance hip's rotation, or, rolling over the
    // forefoot with one point on the ground, pivoting about that point as the clip's foot turns.
    DhmPose standFlat(DhmPosture& q, Side stance, PlantedFoot& foot, int frame) const;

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
};

} // namespace host::walkdetail
