#pragma once
// A body as capsules: one cylinder from each point to its parent, spheres at the joints, radii per segment. Used for
// the digital human; pure, so the shapes can be tested without a window.

#include "ui/render/scene_layers.h"

#include <glm/vec3.hpp>

#include <vector>

namespace ui {

struct SkeletonSegment {
    int point = 0;     ///< index into the positions
    int parent = -1;   ///< the point it hangs from (-1: root, no segment)
    float radius = 0.05f;  ///< metres
};

/// Appends capsules (cylinder + end spheres) for every segment with a parent to `out`.
void appendSkeletonCapsules(const std::vector<glm::vec3>& positions, const std::vector<SkeletonSegment>& segments,
                            uint32_t colour, ShapeSet& out);

} // namespace ui
