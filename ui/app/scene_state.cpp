#include "ui/app/scene_state.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ui {

void SceneState::clear() {
    m_scan.reset();
    m_model.reset();
    m_graph.reset();
    m_route.reset();
    start.reset();
    goal.reset();
    m_scanOrder.clear();
    m_modelOrder.clear();
    m_walkOrder.clear();
    m_pickPoints.clear();
}

void SceneState::updateOrigin() {
    // The scan's origin when there is a scan, else the model's: both were chosen near their data's centre.
    m_origin = m_scan ? m_scan->origin : (m_model ? m_model->origin : glm::dvec3(0.0));
}

void SceneState::setScan(std::shared_ptr<const host::PointCloud> scan) {
    m_scan = std::move(scan);
    m_scanOrder = m_scan ? shuffledOrder(m_scan->size()) : std::vector<uint32_t>{};
    updateOrigin();
    if (!m_model) {
        m_pickPoints = m_scan ? m_scan->positions : std::vector<glm::vec3>{};
    }
}

void SceneState::setModel(std::shared_ptr<const host::EnvironmentModel> model) {
    m_model = std::move(model);
    m_modelOrder.clear();
    m_walkOrder.clear();
    updateOrigin();
    m_pickPoints.clear();
    if (!m_model) {
        if (m_scan) m_pickPoints = m_scan->positions;
        return;
    }
    m_modelOrder = shuffledOrder(m_model->size(), 0x30de1);
    const glm::vec3 shift = glm::vec3(m_model->origin - m_origin);
    for (uint32_t i : m_modelOrder)
        if (i < m_model->isWalk.size() && m_model->isWalk[i]) m_walkOrder.push_back(i);
    for (uint32_t i : m_walkOrder) m_pickPoints.push_back(m_model->points[i] + shift);
}

bool SceneState::bounds(glm::vec3& lo, glm::vec3& hi) const {
    lo = glm::vec3(std::numeric_limits<float>::max());
    hi = glm::vec3(std::numeric_limits<float>::lowest());
    bool any = false;
    auto add = [&](const std::vector<glm::vec3>& pts, const glm::vec3& shift) {
        for (const auto& p : pts) {
            lo = glm::min(lo, p + shift);
            hi = glm::max(hi, p + shift);
            any = true;
        }
    };
    if (m_scan) add(m_scan->positions, glm::vec3(m_scan->origin - m_origin));
    if (m_model) add(m_model->points, glm::vec3(m_model->origin - m_origin));
    return any;
}

host::Status SceneState::uploadPoints(SceneLayers& layers, ColourBy by) {
    ColouredVertices v;
    if (m_scan) {
        const glm::vec3 shift = glm::vec3(m_scan->origin - m_origin);
        v.positions.reserve(m_scanOrder.size());
        for (uint32_t i : m_scanOrder) v.positions.push_back(m_scan->positions[i] + shift);
        v.colours = colourCloud(*m_scan, by, m_scanOrder);
    }
    WS_TRY(layers.setPoints(Layer::RawPoints, v));
    v.clear();
    ColouredVertices walk;
    if (m_model) {
        const glm::vec3 shift = glm::vec3(m_model->origin - m_origin);
        for (uint32_t i : m_modelOrder) v.positions.push_back(m_model->points[i] + shift);
        v.colours = colourModel(*m_model, by, m_modelOrder);
        for (uint32_t i : m_walkOrder) walk.positions.push_back(m_model->points[i] + shift);
        walk.colours = colourModel(*m_model, ColourBy::Surface, m_walkOrder);
    }
    WS_TRY(layers.setPoints(Layer::ModelPoints, v));
    WS_TRY(layers.setPoints(Layer::WalkSurfaces, walk));
    return host::Ok{};
}

host::Status SceneState::recolour(SceneLayers& layers, ColourBy by) {
    if (m_scan) WS_TRY(layers.setPointColours(Layer::RawPoints, colourCloud(*m_scan, by, m_scanOrder)));
    if (m_model) WS_TRY(layers.setPointColours(Layer::ModelPoints, colourModel(*m_model, by, m_modelOrder)));
    return host::Ok{};
}

host::Status SceneState::uploadMarkers(SceneLayers& layers) const {
    ShapeSet s;
    auto marker = [&](const glm::dvec3& world, uint32_t colour) {
        glm::vec3 p = toLocal(world);
        s.cylinders.push_back({p, 0.06f, p + glm::vec3(0, 0, 1.8f), colour});
        s.spheres.push_back({p + glm::vec3(0, 0, 1.8f), 0.15f, {}, colour});
    };
    if (start) marker(*start, packRgba(40, 220, 60));
    if (goal) marker(*goal, packRgba(230, 40, 40));
    return layers.setShapes(Layer::Markers, s);
}

host::Status SceneState::uploadGraph(SceneLayers& layers) const {
    ColouredVertices circles, edges;
    ShapeSet barriers;
    if (m_graph && m_model) {
        const host::NavGraph& g = *m_graph;
        const glm::vec3 shift = glm::vec3(g.origin - m_origin);
        constexpr int SEGMENTS = 16;
        for (const auto& n : g.nodes) {
            // White for the largest component (0), hues for the others; walk surfaces use the hues from 0 upwards.
            const uint32_t c = n.component <= 0 ? packRgba(235, 235, 235) : idColour(n.component + 5);
            const glm::vec3 centre = n.position + shift + glm::vec3(0, 0, 0.02f);
            for (int k = 0; k < SEGMENTS; ++k) {
                const float a0 = 6.2831853f * static_cast<float>(k) / SEGMENTS;
                const float a1 = 6.2831853f * static_cast<float>(k + 1) / SEGMENTS;
                circles.add(centre + n.radius * glm::vec3(std::cos(a0), std::sin(a0), 0), c);
                circles.add(centre + n.radius * glm::vec3(std::cos(a1), std::sin(a1), 0), c);
            }
        }
        const glm::vec3 lift(0, 0, 0.05f);
        for (const auto& e : g.edges) {
            const uint32_t c = !e.barriers.empty() ? packRgba(230, 50, 50)
                               : e.isStair         ? packRgba(245, 150, 40)
                                                   : packRgba(60, 200, 230);
            edges.add(g.nodes[e.a].position + shift + lift, c);
            edges.add(g.nodes[e.b].position + shift + lift, c);
        }
        for (const auto& b : g.barriers) {
            static const uint32_t kindColour[] = {packRgba(230, 40, 40), packRgba(200, 0, 120), packRgba(250, 120, 0),
                                                  packRgba(150, 60, 230)};
            const uint32_t c = kindColour[static_cast<size_t>(b.kind) % 4];
            const glm::vec3 p = b.position + shift;
            barriers.cylinders.push_back({p, 0.05f, p + glm::vec3(0, 0, 0.6f), c});
            barriers.spheres.push_back({p + glm::vec3(0, 0, 0.6f), 0.1f, {}, c});
        }
    }
    WS_TRY(layers.setLines(Layer::GraphNodes, circles));
    WS_TRY(layers.setLines(Layer::GraphEdges, edges));
    return layers.setShapes(Layer::Barriers, barriers);
}

host::Status SceneState::uploadRoute(SceneLayers& layers) const {
    ColouredVertices lines;
    ShapeSet tube;
    if (m_route && m_graph && m_route->reachable) {
        const host::NavGraph& g = *m_graph;
        const glm::vec3 shift = glm::vec3(g.origin - m_origin);
        for (size_t i = 0; i < m_route->paths.size(); ++i) {
            const auto& p = m_route->paths[i];
            const bool chosen = static_cast<int>(i) == m_route->chosen;
            const uint32_t c = chosen ? packRgba(250, 230, 40) : packRgba(150, 160, 200);
            const glm::vec3 lift(0, 0, chosen ? 0.12f : 0.09f);
            for (size_t k = 0; k + 1 < p.nodes.size(); ++k) {
                lines.add(g.nodes[p.nodes[k]].position + shift + lift, c);
                lines.add(g.nodes[p.nodes[k + 1]].position + shift + lift, c);
            }
        }
        // The trajectory is local to the model (the route stage's frame).
        const glm::vec3 mshift = m_model ? glm::vec3(m_model->origin - m_origin) : shift;
        const auto& pts = m_route->trajectory.points;
        const uint32_t magenta = packRgba(230, 60, 220);
        for (size_t k = 0; k + 1 < pts.size(); ++k)
            tube.cylinders.push_back({glm::vec3(pts[k]) + mshift, 0.03f, glm::vec3(pts[k + 1]) + mshift, magenta});
    }
    WS_TRY(layers.setLines(Layer::Paths, lines));
    return layers.setShapes(Layer::Paths, tube);
}

} // namespace ui
