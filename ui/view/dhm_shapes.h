#pragma once
// The digital human drawn as capsules: one per segment of the 41-DOF skeleton (host/dhm), radii scaled with the
// body's height, positions shifted into the render frame.

#include "dhm/dhm.h"
#include "ui/render/scene_layers.h"

namespace ui {

/// Appends the capsules of one pose. `shift` is added to every position (world → render-local). Colour by side:
/// left segments `left`, right segments `right`, trunk and head `trunk`.
void appendDhmCapsules(const host::DhmPose& pose, double bodyHeight, const glm::dvec3& shift, ShapeSet& out,
                       uint32_t trunk, uint32_t left, uint32_t right);

} // namespace ui
