#pragma once
// A small Wavefront OBJ reader: vertices (v) and faces (f) only; polygons are fan-triangulated; negative (relative)
// indices and v/vt/vn forms are accepted; everything else (vt, vn, g, o, usemtl, s, mtllib) is ignored.

#include "core/result.h"

#include <glm/vec3.hpp>

#include <filesystem>
#include <vector>

namespace scenes {

struct ObjMesh {
    std::vector<glm::dvec3> vertices;
    std::vector<glm::uvec3> triangles;
    size_t degenerate = 0; ///< zero-area triangles dropped
};

/// Errors (BadInput) name the file and line: no triangles, a non-finite vertex, an index out of range, a face with
/// fewer than three vertices, unreadable numbers. `yUp` converts Y-up files to Z-up: (x, y, z) -> (x, -z, y).
host::Result<ObjMesh> readObj(const std::filesystem::path& path, bool yUp);

} // namespace scenes
