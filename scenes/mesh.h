#pragma once
// Triangles with a ground-truth class and instance id per triangle: what the simulated scanner casts rays against.

#include "labels.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <vector>

namespace scenes {

struct TriangleMesh {
    std::vector<glm::vec3> vertices;    ///< metres, +Z up
    std::vector<glm::uvec3> triangles;  ///< indices into vertices, counter-clockwise seen from outside
    std::vector<SurfaceClass> triClass; ///< one per triangle
    std::vector<int32_t> triInstance;   ///< one per triangle (see OBJECT_ID_BASE)
    /// Mesh scenes only: 1 where the class depends on the side a ray comes from (a horizontal face seen from below
    /// is a ceiling even when its winding says floor). Empty for built scenes, whose winding is reliable.
    std::vector<uint8_t> triTwoSided;

    size_t triangleCount() const { return triangles.size(); }
};

} // namespace scenes
