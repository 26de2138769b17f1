// NodeLocator: a bucket grid over the node cylinders for nearest-node and containment queries.
#include "navgraph/navgraph.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace host {

NodeLocator::NodeLocator(const NavGraph& graph, float bucketSize) : m_graph(&graph), m_bucket(bucketSize) {
    if (graph.nodes.empty()) return;
    glm::vec2 lo(std::numeric_limits<float>::max()), hi(std::numeric_limits<float>::lowest());
    for (const auto& n : graph.nodes) {
        lo = glm::min(lo, glm::vec2(n.position) - n.radius);
        hi = glm::max(hi, glm::vec2(n.position) + n.radius);
    }
    m_min = lo;
    m_nx = int((hi.x - lo.x) / m_bucket) + 1;
    m_ny = int((hi.y - lo.y) / m_bucket) + 1;
    m_start.assign(size_t(m_nx) * size_t(m_ny) + 1, 0);
    for (const auto& n : graph.nodes)
        forBuckets(n.position.x - n.radius, n.position.y - n.radius, n.position.x + n.radius, n.position.y + n.radius,
                   [&](size_t b) { ++m_start[b + 1]; });
    for (size_t b = 1; b < m_start.size(); ++b) m_start[b] += m_start[b - 1];
    m_items.resize(m_start.back());
    std::vector<uint32_t> fill(m_start.begin(), m_start.end() - 1);
    for (uint32_t i = 0; i < graph.nodes.size(); ++i) {
        const auto& n = graph.nodes[i];
        forBuckets(n.position.x - n.radius, n.position.y - n.radius, n.position.x + n.radius, n.position.y + n.radius,
                   [&](size_t b) { m_items[fill[b]++] = i; });
    }
}

template <class F> void NodeLocator::forBuckets(float x0, float y0, float x1, float y1, F&& f) const {
    if (m_nx == 0) return;
    int bx0 = std::max(0, int(std::floor((x0 - m_min.x) / m_bucket)));
    int by0 = std::max(0, int(std::floor((y0 - m_min.y) / m_bucket)));
    int bx1 = std::min(m_nx - 1, int(std::floor((x1 - m_min.x) / m_bucket)));
    int by1 = std::min(m_ny - 1, int(std::floor((y1 - m_min.y) / m_bucket)));
    for (int y = by0; y <= by1; ++y)
        for (int x = bx0; x <= bx1; ++x) f(size_t(y) * size_t(m_nx) + size_t(x));
}

int32_t NodeLocator::nearest(const glm::vec3& p, float maxVertical, float maxHorizontal) const {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return -1;
    int32_t best = -1;
    bool bestInside = false;
    float bestD = std::numeric_limits<float>::max();
    // A node whose cylinder comes within maxHorizontal of p overlaps the square around p, so it is in its buckets.
    forBuckets(p.x - maxHorizontal, p.y - maxHorizontal, p.x + maxHorizontal, p.y + maxHorizontal, [&](size_t b) {
        for (uint32_t k = m_start[b]; k < m_start[b + 1]; ++k) {
            const uint32_t i = m_items[k];
            const NavNode& n = m_graph->nodes[i];
            if (std::abs(n.position.z - p.z) > maxVertical) continue;
            const float dh = glm::length(glm::vec2(n.position) - glm::vec2(p));
            if (dh - n.radius > maxHorizontal) continue;
            // Inside: the nearest centre; outside: the nearest cylinder wall.
            const bool inside = dh <= n.radius;
            const float d = inside ? glm::length(n.position - p) : dh - n.radius;
            if ((inside && !bestInside) || (inside == bestInside && (d < bestD || (d == bestD && int32_t(i) < best)))) {
                best = int32_t(i);
                bestInside = inside;
                bestD = d;
            }
        }
    });
    return best;
}

std::vector<uint32_t> NodeLocator::touching(const glm::vec3& p, float reach, float maxVertical) const {
    std::vector<uint32_t> out;
    forBuckets(p.x - reach, p.y - reach, p.x + reach, p.y + reach, [&](size_t b) {
        for (uint32_t k = m_start[b]; k < m_start[b + 1]; ++k) {
            const NavNode& n = m_graph->nodes[m_items[k]];
            if (std::abs(n.position.z - p.z) > maxVertical) continue;
            if (glm::length(glm::vec2(n.position) - glm::vec2(p)) <= n.radius + reach) out.push_back(m_items[k]);
        }
    });
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

} // namespace host
