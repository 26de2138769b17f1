#pragma once
// What the renderer draws, as layers the user toggles: coloured points, coloured line segments and instanced shapes
// (cylinders from a to b, spheres). The app fills them from host data (clouds, the model, the graph, paths, the walk);
// the renderer owns their GPU buffers. Change layers only between frames (after Renderer::waitFrame()).

#include "core/result.h"
#include "gpu/context.h"
#include "gpu/resources.h"

#include <glm/vec3.hpp>

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

namespace ui {

enum class Layer : uint8_t {
    RawPoints,    ///< the scans as read
    ModelPoints,  ///< the down-sampled model points
    WalkSurfaces, ///< walk-surface points, coloured by surface id
    GraphNodes,   ///< the navigation graph's cylinders
    GraphEdges,   ///< its edges
    Barriers,     ///< barriers found on the graph
    Paths,        ///< candidate paths and the chosen trajectory
    Footprints,   ///< footprints of the walk
    Dhm,          ///< the digital human as capsules
    Markers,      ///< start and goal
    Count
};
constexpr size_t LAYER_COUNT = static_cast<size_t>(Layer::Count);
std::string_view layerName(Layer layer);

/// Points or line-list vertices: local positions (metres) and packed RGBA8 colours (see packRgba in colouring.h).
struct ColouredVertices {
    std::vector<glm::vec3> positions;
    std::vector<uint32_t> colours;
    void clear() {
        positions.clear();
        colours.clear();
    }
    void add(const glm::vec3& p, uint32_t c) {
        positions.push_back(p);
        colours.push_back(c);
    }
};

/// A cylinder from a to b, or a sphere at a (b unused). Layout matches ui/shaders/shape.vert's instance attributes.
struct ShapeInstance {
    glm::vec3 a{0.f};
    float radius = 0.f;
    glm::vec3 b{0.f};
    uint32_t colour = 0;
};
static_assert(sizeof(ShapeInstance) == 32);

struct ShapeSet {
    std::vector<ShapeInstance> cylinders;
    std::vector<ShapeInstance> spheres;
    void clear() {
        cylinders.clear();
        spheres.clear();
    }
};

class SceneLayers {
  public:
    explicit SceneLayers(const gpu::Context& ctx) : m_ctx(&ctx) {}

    /// Replaces a layer's points (drawn as point primitives). Upload them in a random order (see point_lod.h): the
    /// renderer draws them progressively from the start of the buffer.
    host::Status setPoints(Layer layer, const ColouredVertices& v);
    /// Rewrites the colours of a layer's points in place (same count as setPoints gave).
    host::Status setPointColours(Layer layer, const std::vector<uint32_t>& colours);
    /// Replaces a layer's line segments (pairs of vertices).
    host::Status setLines(Layer layer, const ColouredVertices& v);
    host::Status setShapes(Layer layer, const ShapeSet& shapes);
    void clear(Layer layer);

    void setVisible(Layer layer, bool visible);
    bool isVisible(Layer layer) const { return slot(layer).visible; }
    uint32_t pointCount(Layer layer) const { return slot(layer).pointCount; }
    /// Points in visible point layers.
    size_t visiblePointCount() const;
    /// Changes whenever a point layer's points, colours or visibility change (the renderer then redraws them).
    uint64_t pointsVersion() const { return m_pointsVersion; }

    struct Slot {
        gpu::Buffer points; // positions then colours (host-visible vertex buffers)
        uint32_t pointCount = 0;
        gpu::Buffer lines;
        uint32_t lineVertexCount = 0;
        gpu::Buffer shapes; // cylinders then spheres
        uint32_t cylinderCount = 0, sphereCount = 0;
        bool visible = true;
    };
    const Slot& slot(Layer layer) const { return m_slots[static_cast<size_t>(layer)]; }

  private:
    Slot& slot(Layer layer) { return m_slots[static_cast<size_t>(layer)]; }
    host::Result<gpu::Buffer> upload(Layer layer, const ColouredVertices& v);
    const gpu::Context* m_ctx;
    std::array<Slot, LAYER_COUNT> m_slots{};
    uint64_t m_pointsVersion = 1;
};

} // namespace ui
