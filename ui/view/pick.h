#pragma once
// Ray–point picking: the point a click means. Among the points within a small cone around the ray (a few pixels),
// the nearest along the ray wins, so a click on a floor seen through a doorway picks the floor, not the wall behind.

#include "ui/view/camera.h"

#include <cstdint>
#include <optional>
#include <vector>

namespace ui {

struct PickResult {
    uint32_t index = 0;      ///< into the points given
    glm::vec3 position{0.f}; ///< local metres
    float distance = 0;      ///< along the ray (metres)
};

/// `mask` (optional, same size) keeps only points where it is non-zero (e.g. walk-surface points).
/// `coneTangent` is the cone's half-angle tangent, e.g. pixels × (2 tan(fov/2) / viewport height).
std::optional<PickResult> pickPoint(const std::vector<glm::vec3>& points, const std::vector<uint8_t>* mask,
                                    const Ray& ray, float coneTangent);

} // namespace ui
