#include "ui/app/scene_state.h"

#include <algorithm>
#include <limits>

namespace ui {

void SceneState::clear() {
    m_scan.reset();
    m_model.reset();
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

} // namespace ui
