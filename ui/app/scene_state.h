#pragma once
// What the viewer shows, and how it becomes render layers: the scan as read, the environment model, start and goal
// (and, as the pipeline grows, the graph, the route and the walk). Everything is drawn in one local frame, the
// "render origin" (the first data's origin), so float positions stay precise far from 0.

#include "io/point_cloud.h"
#include "model/environment_model.h"
#include "navgraph/navgraph.h"
#include "route/route.h"
#include "ui/render/scene_layers.h"
#include "ui/view/colouring.h"
#include "ui/view/point_lod.h"

#include <glm/vec3.hpp>

#include <memory>
#include <optional>

namespace ui {

class SceneState {
  public:
    void clear();
    void setScan(std::shared_ptr<const host::PointCloud> scan);
    void setModel(std::shared_ptr<const host::EnvironmentModel> model);
    const std::shared_ptr<const host::PointCloud>& scan() const { return m_scan; }
    const std::shared_ptr<const host::EnvironmentModel>& model() const { return m_model; }
    void setGraph(std::shared_ptr<const host::NavGraph> graph) { m_graph = std::move(graph); }
    const std::shared_ptr<const host::NavGraph>& graph() const { return m_graph; }
    void setRoute(std::shared_ptr<const host::RouteResult> route) { m_route = std::move(route); }
    const std::shared_ptr<const host::RouteResult>& route() const { return m_route; }
    bool isEmpty() const { return !m_scan && !m_model; }

    /// world = renderOrigin + local
    glm::dvec3 renderOrigin() const { return m_origin; }
    glm::vec3 toLocal(const glm::dvec3& world) const { return glm::vec3(world - m_origin); }
    glm::dvec3 toWorld(const glm::vec3& local) const { return m_origin + glm::dvec3(local); }
    /// Bounds of what is loaded, local; false when empty.
    bool bounds(glm::vec3& lo, glm::vec3& hi) const;

    std::optional<glm::dvec3> start, goal; ///< world metres

    /// Points that a click may pick, local: the model's walk-surface points, else the scan's points.
    const std::vector<glm::vec3>& pickPoints() const { return m_pickPoints; }

    /// Layer uploads. Scan and model points go up once in a shuffled order (see point_lod.h); recolouring rewrites
    /// only their colours.
    host::Status uploadPoints(SceneLayers& layers, ColourBy by);
    host::Status recolour(SceneLayers& layers, ColourBy by);
    host::Status uploadMarkers(SceneLayers& layers) const;
    /// The graph's cylinders (base circles, coloured by component), edges (stairs orange, crossing a barrier red,
    /// others cyan) and barriers (posts coloured by kind).
    host::Status uploadGraph(SceneLayers& layers) const;
    /// Candidate paths over the node centres (the chosen one yellow) and the pelvis trajectory as a magenta tube.
    host::Status uploadRoute(SceneLayers& layers) const;

  private:
    void updateOrigin();
    std::shared_ptr<const host::PointCloud> m_scan;
    std::shared_ptr<const host::EnvironmentModel> m_model;
    std::shared_ptr<const host::NavGraph> m_graph;
    std::shared_ptr<const host::RouteResult> m_route;
    glm::dvec3 m_origin{0.0};
    std::vector<uint32_t> m_scanOrder, m_modelOrder, m_walkOrder;
    std::vector<glm::vec3> m_pickPoints;
};

} // namespace ui
