#include "route/free_space.h"

#include <algorithm>
#include <cmath>

namespace host {

GraphFreeSpace::GraphFreeSpace(const NavGraph& graph, const EnvironmentModel& model, double cell)
    : m_graph(&graph), m_model(&model), m_locator(graph, 1.0f),
      m_cell(cell > 0 ? cell : std::max(0.02, 2 * model.voxelSize)), m_maxVertical(graph.config.stepHeight) {
    for (uint32_t i = 0; i < model.points.size(); ++i) {
        if (!model.isWalk[i]) continue;
        const glm::dvec3 p(model.points[i]);
        m_walkBuckets[key(static_cast<int64_t>(std::floor(p.x / m_cell)), static_cast<int64_t>(std::floor(p.y / m_cell)))]
            .push_back(i);
    }
}

double GraphFreeSpace::clearance(const glm::dvec3& p) const {
    const glm::vec3 q(static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z));
    double best = 0;
    for (uint32_t n : m_locator.containing(q, static_cast<float>(m_maxVertical + 0.05))) {
        const NavNode& node = m_graph->nodes[n];
        const glm::dvec3 c(node.position);
        const double d = std::hypot(p.x - c.x, p.y - c.y);
        best = std::max(best, static_cast<double>(node.radius) - d);
    }
    return best;
}

std::optional<double> GraphFreeSpace::floorHeight(const glm::dvec3& p) const {
    const int64_t ix = static_cast<int64_t>(std::floor(p.x / m_cell)), iy = static_cast<int64_t>(std::floor(p.y / m_cell));
    thread_local std::vector<float> zs;
    zs.clear();
    for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dx = -1; dx <= 1; ++dx) {
            auto it = m_walkBuckets.find(key(ix + dx, iy + dy));
            if (it == m_walkBuckets.end()) continue;
            for (uint32_t i : it->second) {
                const glm::dvec3 w(m_model->points[i]);
                if (std::hypot(w.x - p.x, w.y - p.y) > m_cell) continue;
                if (std::abs(w.z - p.z) > m_maxVertical + 0.05) continue;
                zs.push_back(static_cast<float>(w.z));
            }
        }
    if (zs.empty()) return std::nullopt;
    auto mid = zs.begin() + static_cast<long>(zs.size() / 2);
    std::nth_element(zs.begin(), mid, zs.end());
    return static_cast<double>(*mid);
}

std::optional<glm::dvec3> GraphFreeSpace::nearestWalkPoint(const glm::dvec3& p, double maxDistance) const {
    const int64_t ix = static_cast<int64_t>(std::floor(p.x / m_cell)), iy = static_cast<int64_t>(std::floor(p.y / m_cell));
    const int64_t reach = static_cast<int64_t>(std::ceil(maxDistance / m_cell));
    double best = maxDistance * maxDistance;
    std::optional<glm::dvec3> out;
    for (int64_t dy = -reach; dy <= reach; ++dy)
        for (int64_t dx = -reach; dx <= reach; ++dx) {
            auto it = m_walkBuckets.find(key(ix + dx, iy + dy));
            if (it == m_walkBuckets.end()) continue;
            for (uint32_t i : it->second) {
                const glm::dvec3 w(m_model->points[i]);
                const glm::dvec3 d = w - p;
                const double d2 = d.x * d.x + d.y * d.y + d.z * d.z;
                if (d2 <= best) {
                    best = d2;
                    out = w;
                }
            }
        }
    return out;
}

} // namespace host
