#include "ui/render/scene_layers.h"

#include <algorithm>
#include <cstring>
#include <string>

namespace ui {

std::string_view layerName(Layer layer) {
    switch (layer) {
    case Layer::RawPoints:
        return "Scan points";
    case Layer::ModelPoints:
        return "Model points";
    case Layer::WalkSurfaces:
        return "Walk surfaces";
    case Layer::GraphNodes:
        return "Graph cylinders";
    case Layer::GraphEdges:
        return "Graph edges";
    case Layer::Barriers:
        return "Barriers";
    case Layer::Paths:
        return "Paths";
    case Layer::Footprints:
        return "Footprints";
    case Layer::Dhm:
        return "Digital human";
    case Layer::Markers:
        return "Start / goal";
    case Layer::Count:
        break;
    }
    return "?";
}

host::Result<gpu::Buffer> SceneLayers::upload(Layer layer, const ColouredVertices& v) {
    const size_t n = v.positions.size();
    if (v.colours.size() != n) return host::Error::runtime("layer upload: positions and colours differ in count");
    auto buf = gpu::Buffer::create(*m_ctx, std::max<size_t>(1, n * 16), gpu::MemoryUse::Upload,
                                   std::string(layerName(layer)), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    if (!buf) return buf.error();
    std::byte* bytes = buf->mapped();
    std::memcpy(bytes, v.positions.data(), n * sizeof(glm::vec3));
    std::memcpy(bytes + n * sizeof(glm::vec3), v.colours.data(), n * sizeof(uint32_t));
    buf->flush();
    return buf;
}

host::Status SceneLayers::setPoints(Layer layer, const ColouredVertices& v) {
    ++m_pointsVersion;
    Slot& s = slot(layer);
    s.points = gpu::Buffer{};
    s.pointCount = 0;
    if (v.positions.empty()) return host::Ok{};
    auto buf = upload(layer, v);
    if (!buf) return buf.error();
    s.points = std::move(*buf);
    s.pointCount = static_cast<uint32_t>(v.positions.size());
    return host::Ok{};
}

host::Status SceneLayers::setPointColours(Layer layer, const std::vector<uint32_t>& colours) {
    Slot& s = slot(layer);
    if (colours.size() != s.pointCount) return host::Error::runtime("recolour: colour count differs from the points");
    if (s.pointCount == 0) return host::Ok{};
    ++m_pointsVersion;
    std::byte* bytes = s.points.mapped();
    std::memcpy(bytes + size_t(s.pointCount) * sizeof(glm::vec3), colours.data(), colours.size() * sizeof(uint32_t));
    s.points.flush();
    return host::Ok{};
}

host::Status SceneLayers::setLines(Layer layer, const ColouredVertices& v) {
    Slot& s = slot(layer);
    s.lines = gpu::Buffer{};
    s.lineVertexCount = 0;
    if (v.positions.size() < 2) return host::Ok{};
    auto buf = upload(layer, v);
    if (!buf) return buf.error();
    s.lines = std::move(*buf);
    s.lineVertexCount = static_cast<uint32_t>(v.positions.size() & ~size_t(1));
    return host::Ok{};
}

host::Status SceneLayers::setShapes(Layer layer, const ShapeSet& shapes) {
    Slot& s = slot(layer);
    const size_t n = shapes.cylinders.size() + shapes.spheres.size();
    if (n == 0) {
        s.shapes = gpu::Buffer{};
        s.cylinderCount = s.sphereCount = 0;
        return host::Ok{};
    }
    // Reuse the buffer when it is big enough: the digital human's capsules change every frame.
    if (!s.shapes.handle() || s.shapes.size() < n * sizeof(ShapeInstance)) {
        auto buf = gpu::Buffer::create(*m_ctx, n * sizeof(ShapeInstance), gpu::MemoryUse::Upload,
                                       std::string(layerName(layer)), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
        if (!buf) return buf.error();
        s.shapes = std::move(*buf);
    }
    auto* dst = reinterpret_cast<ShapeInstance*>(s.shapes.mapped());
    std::copy(shapes.cylinders.begin(), shapes.cylinders.end(), dst);
    std::copy(shapes.spheres.begin(), shapes.spheres.end(), dst + shapes.cylinders.size());
    s.shapes.flush();
    s.cylinderCount = static_cast<uint32_t>(shapes.cylinders.size());
    s.sphereCount = static_cast<uint32_t>(shapes.spheres.size());
    return host::Ok{};
}

void SceneLayers::clear(Layer layer) {
    ++m_pointsVersion;
    Slot& s = slot(layer);
    bool visible = s.visible;
    s = Slot{};
    s.visible = visible;
}

void SceneLayers::setVisible(Layer layer, bool visible) {
    Slot& s = slot(layer);
    if (s.visible != visible && s.pointCount > 0) ++m_pointsVersion;
    s.visible = visible;
}

size_t SceneLayers::visiblePointCount() const {
    size_t n = 0;
    for (const Slot& s : m_slots)
        if (s.visible) n += s.pointCount;
    return n;
}

} // namespace ui
