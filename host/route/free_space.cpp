#include "route/free_space.h"

#include <algorithm>
#include <limits>

namespace host {

namespace {

constexpr int64_t MAX_BUCKETS = int64_t(1) << 24; // 64 MiB of offsets at most; coarser buckets beyond that

/// Lays out a bucket grid over [lo, hi] with buckets of at least `size` metres.
template <class Grid> void layOut(Grid& g, double loX, double loY, double hiX, double hiY, double size) {
    g.minX = loX;
    g.minY = loY;
    g.size = size;
    for (;;) {
        g.nx = static_cast<int64_t>((hiX - loX) / g.size) + 1;
        g.ny = static_cast<int64_t>((hiY - loY) / g.size) + 1;
        if (g.nx * g.ny <= MAX_BUCKETS) break;
        g.size *= 2;
    }
    g.start.assign(static_cast<size_t>(g.nx * g.ny) + 1, 0);
}

/// Calls f(first, last) for each row of buckets covering [x0, x1] × [y0, y1]: [first, last) is the item range.
template <class Grid, class F> void forRows(const Grid& g, double x0, double y0, double x1, double y1, F&& f) {
    if (g.nx == 0 || !std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1)) return;
    const int64_t bx0 = std::max<int64_t>(0, g.ix(x0)), bx1 = std::min<int64_t>(g.nx - 1, g.ix(x1));
    const int64_t by0 = std::max<int64_t>(0, g.iy(y0)), by1 = std::min<int64_t>(g.ny - 1, g.iy(y1));
    if (bx0 > bx1) return; // also by0 > by1 runs no row
    for (int64_t y = by0; y <= by1; ++y) {
        const size_t row = static_cast<size_t>(y * g.nx);
        f(g.start[row + static_cast<size_t>(bx0)], g.start[row + static_cast<size_t>(bx1) + 1]);
    }
}

} // namespace

GraphFreeSpace::GraphFreeSpace(const NavGraph& graph, const EnvironmentModel& model, double cell)
    : m_graph(&graph), m_locator(graph, 1.0f), m_cell(cell > 0 ? cell : std::max(0.02, 2 * model.voxelSize)),
      m_maxVertical(graph.config.stepHeight + 0.05) {
    // Node discs: each node in every bucket its cylinder's bounding square overlaps (two passes: count, fill).
    if (!graph.nodes.empty()) {
        double lo[2] = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max()};
        double hi[2] = {std::numeric_limits<double>::lowest(), std::numeric_limits<double>::lowest()};
        for (const NavNode& n : graph.nodes) {
            lo[0] = std::min(lo[0], double(n.position.x) - double(n.radius));
            lo[1] = std::min(lo[1], double(n.position.y) - double(n.radius));
            hi[0] = std::max(hi[0], double(n.position.x) + double(n.radius));
            hi[1] = std::max(hi[1], double(n.position.y) + double(n.radius));
        }
        BucketGrid& g = m_discGrid;
        layOut(g, lo[0], lo[1], hi[0], hi[1], 0.5);
        auto eachBucket = [&](const NavNode& n, auto&& f) {
            const int64_t x0 = std::max<int64_t>(0, g.ix(double(n.position.x) - double(n.radius)));
            const int64_t x1 = std::min<int64_t>(g.nx - 1, g.ix(double(n.position.x) + double(n.radius)));
            const int64_t y0 = std::max<int64_t>(0, g.iy(double(n.position.y) - double(n.radius)));
            const int64_t y1 = std::min<int64_t>(g.ny - 1, g.iy(double(n.position.y) + double(n.radius)));
            for (int64_t y = y0; y <= y1; ++y)
                for (int64_t x = x0; x <= x1; ++x) f(static_cast<size_t>(y * g.nx + x));
        };
        for (const NavNode& n : graph.nodes) eachBucket(n, [&](size_t b) { ++g.start[b + 1]; });
        for (size_t b = 1; b < g.start.size(); ++b) g.start[b] += g.start[b - 1];
        m_discs.resize(g.start.back());
        std::vector<uint32_t> fill(g.start.begin(), g.start.end() - 1);
        for (const NavNode& n : graph.nodes)
            eachBucket(n, [&](size_t b) { m_discs[fill[b]++] = {n.position.x, n.position.y, n.position.z, n.radius}; });
    }
    // Walk points by cell.
    {
        double lo[2] = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max()};
        double hi[2] = {std::numeric_limits<double>::lowest(), std::numeric_limits<double>::lowest()};
        size_t count = 0;
        for (size_t i = 0; i < model.points.size(); ++i) {
            if (!model.isWalk[i]) continue;
            ++count;
            lo[0] = std::min(lo[0], double(model.points[i].x));
            lo[1] = std::min(lo[1], double(model.points[i].y));
            hi[0] = std::max(hi[0], double(model.points[i].x));
            hi[1] = std::max(hi[1], double(model.points[i].y));
        }
        if (count > 0) {
            BucketGrid& g = m_walkGrid;
            layOut(g, lo[0], lo[1], hi[0], hi[1], m_cell);
            auto bucket = [&](const glm::vec3& p) { return static_cast<size_t>(g.iy(p.y) * g.nx + g.ix(p.x)); };
            for (size_t i = 0; i < model.points.size(); ++i)
                if (model.isWalk[i]) ++g.start[bucket(model.points[i]) + 1];
            for (size_t b = 1; b < g.start.size(); ++b) g.start[b] += g.start[b - 1];
            m_walk.resize(count);
            std::vector<uint32_t> fill(g.start.begin(), g.start.end() - 1);
            for (size_t i = 0; i < model.points.size(); ++i) {
                if (!model.isWalk[i]) continue;
                const glm::vec3& p = model.points[i];
                m_walk[fill[bucket(p)]++] = {p.x, p.y, p.z};
            }
        }
    }
}

double GraphFreeSpace::clearance(const glm::dvec3& p) const {
    glm::dvec3 unused;
    return clearanceAscent(p, unused);
}

double GraphFreeSpace::clearanceAscent(const glm::dvec3& p, glm::dvec3& direction) const {
    direction = glm::dvec3(0);
    const BucketGrid& g = m_discGrid;
    if (g.nx == 0 || !std::isfinite(p.x) || !std::isfinite(p.y)) return 0;
    const int64_t bx = g.ix(p.x), by = g.iy(p.y);
    if (bx < 0 || by < 0 || bx >= g.nx || by >= g.ny) return 0;
    const size_t b = static_cast<size_t>(by * g.nx + bx);
    double best = 0, bestDx = 0, bestDy = 0, bestD = 0;
    for (uint32_t k = g.start[b]; k < g.start[b + 1]; ++k) {
        const Disc& n = m_discs[k];
        if (!(std::abs(double(n.z) - p.z) <= m_maxVertical)) continue;
        const double r = n.r;
        if (r <= best) continue; // r − d ≤ r cannot beat the best
        const double dx = double(n.x) - p.x, dy = double(n.y) - p.y;
        const double d = std::sqrt(dx * dx + dy * dy);
        if (r - d > best) {
            best = r - d;
            bestDx = dx;
            bestDy = dy;
            bestD = d;
        }
    }
    // r − |p − c| grows at rate 1 towards c.
    if (best > 0 && bestD > 1e-9) direction = glm::dvec3(bestDx / bestD, bestDy / bestD, 0);
    return best;
}

std::optional<double> GraphFreeSpace::floorHeight(const glm::dvec3& p) const {
    thread_local std::vector<float> zs;
    zs.clear();
    const double r2 = m_cell * m_cell;
    forRows(m_walkGrid, p.x - m_cell, p.y - m_cell, p.x + m_cell, p.y + m_cell, [&](uint32_t first, uint32_t last) {
        for (uint32_t i = first; i < last; ++i) {
            const WalkPoint& w = m_walk[i];
            const double dx = double(w.x) - p.x, dy = double(w.y) - p.y;
            if (dx * dx + dy * dy > r2) continue;
            if (std::abs(double(w.z) - p.z) > m_maxVertical) continue;
            zs.push_back(w.z);
        }
    });
    if (zs.empty()) return std::nullopt;
    auto mid = zs.begin() + static_cast<long>(zs.size() / 2);
    std::nth_element(zs.begin(), mid, zs.end());
    return static_cast<double>(*mid);
}

std::optional<glm::dvec3> GraphFreeSpace::nearestWalkPoint(const glm::dvec3& p, double maxDistance) const {
    double best = maxDistance * maxDistance;
    std::optional<glm::dvec3> out;
    forRows(m_walkGrid, p.x - maxDistance, p.y - maxDistance, p.x + maxDistance, p.y + maxDistance,
            [&](uint32_t first, uint32_t last) {
                for (uint32_t i = first; i < last; ++i) {
                    const glm::dvec3 w(m_walk[i].x, m_walk[i].y, m_walk[i].z);
                    const glm::dvec3 d = w - p;
                    const double d2 = d.x * d.x + d.y * d.y + d.z * d.z;
                    if (d2 <= best) {
                        best = d2;
                        out = w;
                    }
                }
            });
    return out;
}

} // namespace host
