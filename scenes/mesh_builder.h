#pragma once
// Small helpers that append labelled solids (prisms, boxes, wedges) to a TriangleMesh. Internal to scenes/.

#include "mesh.h"
#include "scene.h"

#include <array>
#include <vector>

namespace scenes::detail {

class MeshBuilder {
  public:
    explicit MeshBuilder(TriangleMesh& mesh) : m_mesh(&mesh) {}

    /// A vertical prism over a convex counter-clockwise footprint. sideClasses has one class per footprint edge
    /// (edge i runs from footprint[i] to footprint[i+1]) or a single class for all.
    void prism(const std::vector<glm::dvec2>& footprint, double z0, double z1, SurfaceClass top, SurfaceClass bottom,
               const std::vector<SurfaceClass>& sideClasses, int32_t topInstance, int32_t instance);
    /// An axis-aligned box; sides in the order -y, +x, +y, -x.
    void box(const Rect& r, double z0, double z1, SurfaceClass top, SurfaceClass bottom,
             const std::array<SurfaceClass, 4>& sides, int32_t topInstance, int32_t instance);
    /// A wedge over `r` whose top rises along `dir` from zLow to zHigh above a flat bottom at baseZ.
    void wedge(const Rect& r, Dir dir, double zLow, double zHigh, double baseZ, SurfaceClass top, SurfaceClass sides,
               int32_t topInstance, int32_t instance);

  private:
    void triangle(glm::dvec3 a, glm::dvec3 b, glm::dvec3 c, SurfaceClass cls, int32_t inst);
    void quad(glm::dvec3 a, glm::dvec3 b, glm::dvec3 c, glm::dvec3 d, SurfaceClass cls, int32_t inst);
    TriangleMesh* m_mesh;
};

std::vector<glm::dvec2> rectFootprint(const Rect& r);

} // namespace scenes::detail
