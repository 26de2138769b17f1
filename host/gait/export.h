#pragma once
// Export of DHM motion: as a BVH skeleton clip (opens in Blender; the rest pose is the DHM's neutral standing posture)
// and of joint angles as CSV. A BVH written here reads back into the same DHM motion (dhmMotionFromClip).

#include "core/result.h"
#include "dhm/dhm.h"
#include "gait/gait.h"
#include "io/clip.h"

#include <filesystem>

namespace host {

/// The motion as a skeleton clip: joints named after the DHM points (pelvis, lumbar, ..., toe_r), end sites for the
/// head top, hands and toe tips; each joint's local rotation is its DOF rotation. The heel points are not written.
Clip dhmMotionToClip(const DhmMotion& motion);

/// Reads a clip written by dhmMotionToClip (joint names of the DHM points) back into DOF values and a body.
/// BadInput when the clip's joints are not the DHM's.
Result<DhmMotion> dhmMotionFromClip(const Clip& clip);

/// Writes the motion as BVH (metres, +Y up).
Status writeMotionBvh(const std::filesystem::path& path, const DhmMotion& motion);

/// Writes joint angles as CSV: frame, time_s, [step, leading, phase when `gait` is given], then one column per DOF
/// (pelvis positions in metres as *_m, angles in degrees as *_deg).
Status writeJointAnglesCsv(const std::filesystem::path& path, const DhmMotion& motion,
                           const GaitReference* gait = nullptr);

} // namespace host
