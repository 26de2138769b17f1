#include "ui/view/skeleton_shapes.h"

namespace ui {

void appendSkeletonCapsules(const std::vector<glm::vec3>& positions, const std::vector<SkeletonSegment>& segments,
                            uint32_t colour, ShapeSet& out) {
    const int n = static_cast<int>(positions.size());
    for (const auto& s : segments) {
        if (s.point < 0 || s.point >= n) continue;
        const glm::vec3 p = positions[static_cast<size_t>(s.point)];
        out.spheres.push_back({p, s.radius, {}, colour});
        if (s.parent < 0 || s.parent >= n) continue;
        const glm::vec3 q = positions[static_cast<size_t>(s.parent)];
        out.cylinders.push_back({q, s.radius, p, colour});
    }
}

} // namespace ui
