#include "ui/view/pick.h"

#include <glm/geometric.hpp>

#include <limits>

namespace ui {

std::optional<PickResult> pickPoint(const std::vector<glm::vec3>& points, const std::vector<uint8_t>* mask,
                                    const Ray& ray, float coneTangent) {
    const bool useMask = mask && mask->size() == points.size();
    std::optional<PickResult> best;
    float bestT = std::numeric_limits<float>::max();
    const float tan2 = coneTangent * coneTangent;
    for (size_t i = 0; i < points.size(); ++i) {
        if (useMask && !(*mask)[i]) continue;
        const glm::vec3 d = points[i] - ray.origin;
        const float t = glm::dot(d, ray.direction);
        if (t <= 0.f || t >= bestT) continue;
        const float perp2 = glm::dot(d, d) - t * t;
        if (perp2 > tan2 * t * t) continue;
        bestT = t;
        best = PickResult{static_cast<uint32_t>(i), points[i], t};
    }
    return best;
}

} // namespace ui
