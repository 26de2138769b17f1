#pragma once
// Retargeting a clip onto the DHM: landmarks (joint centres) from the clip, the subject's body from them, and the
// anatomical joint angles per frame, with the joint-position error between the DHM and the clip reported.
//
// Method. Each DHM segment frame is built from joint centres: the long axis through the segment's two joints, the
// lateral axis from the hinge plane of the next joint (knee, elbow) or from the neighbouring segments (pelvis: hip to
// hip; thorax: shoulder to shoulder), and where positions cannot tell (a nearly straight knee, the neck's twist) from
// the clip's own bone rotation, calibrated over the clip. The two-DOF ankle and wrist are solved analytically so that
// the toe joint and the hand reach the clip's positions. Joint angles are the Cardan angles between segment frames.

#include "core/context.h"
#include "core/result.h"
#include "dhm/dhm.h"
#include "io/clip.h"

#include <array>
#include <string>
#include <vector>

namespace host {

/// Joint-centre trajectories of a clip, named by DHM point.
struct ClipLandmarks {
    size_t frameCount = 0;
    double frameTime = 0;
    std::array<bool, DHM_POINTS> present{};         ///< the clip has this point
    std::array<std::string, DHM_POINTS> clipName{}; ///< which clip joint or markers it comes from
    std::vector<glm::dvec3> position;               ///< frameCount × DHM_POINTS, metres (+Z up)
    bool hasRotations = false;                      ///< skeleton clips: the global rotation of each mapped joint
    std::vector<glm::dquat> rotation;               ///< frameCount × DHM_POINTS when hasRotations
    double floorHeight = 0;                         ///< z of the ground the clip walks on, metres
    /// Marker clips: the pelvis's forward direction per frame (sacrum to the mid-point of the ASIS markers, as
    /// Plug-in-Gait defines the pelvis); empty for skeleton clips.
    std::vector<glm::dvec3> pelvisForward;
    /// Marker clips with Plug-in-Gait's femur outputs (LFEO/LFEL, RFEO/RFEL): each thigh's lateral axis per frame,
    /// pointing to the body's left for both legs as Plug-in-Gait's does (the DHM's thigh y axis), unit; NaN where a
    /// marker is missing; empty otherwise. It gives the thigh's twist where the knee is too straight for its hinge
    /// plane to tell it.
    std::array<std::vector<glm::dvec3>, 2> thighLateral;

    const glm::dvec3& at(size_t frame, DhmPoint p) const { return position[frame * DHM_POINTS + size_t(p)]; }
    glm::dvec3& at(size_t frame, DhmPoint p) { return position[frame * DHM_POINTS + size_t(p)]; }
    const glm::dquat& rotationAt(size_t frame, DhmPoint p) const { return rotation[frame * DHM_POINTS + size_t(p)]; }
};

/// Finds the DHM's points in a clip: for skeletons by joint names (CMU, Bandai Namco, Mixamo-style and most
/// "Left…/…_L/L…" conventions), for C3D marker sets by the Plug-in-Gait markers (hip centres by Davis et al. 1991).
/// Error (BadInput, naming the clip) when the legs (hips, knees, ankles of both sides) cannot be recognised.
Result<ClipLandmarks> clipLandmarks(const Clip& clip);

struct RetargetConfig {
    /// Height of the clip's ground in metres; NaN estimates it from the lowest foot positions.
    double floorHeight = std::numeric_limits<double>::quiet_NaN();
};

struct RetargetReport {
    double rmsError = 0; ///< metres, RMS over all compared points and frames
    double maxError = 0; ///< metres
    int pointsCompared = 0;
    std::array<double, DHM_POINTS> rmsPerPoint{}; ///< metres; 0 for points the clip lacks
    std::array<bool, DHM_POINTS> compared{};
    size_t framesOutsideRange = 0; ///< frames where some joint angle lies outside the range of motion
    std::string worstDofOutsideRange;
};

struct RetargetResult {
    DhmMotion motion;
    RetargetReport report;
    ClipLandmarks landmarks;
};

/// Retargets a clip (skeleton or markers) onto a DHM whose body is taken from the clip.
Result<RetargetResult> retargetClip(Context& ctx, const RetargetConfig& cfg, const Clip& clip);

/// Joint-position error of a motion against landmarks (same frame count): RMS and max over the present points.
RetargetReport measureRetargetError(const DhmMotion& motion, const ClipLandmarks& landmarks);

} // namespace host
