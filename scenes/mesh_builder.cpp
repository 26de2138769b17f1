#include "mesh_builder.h"

#include "truth.h"

#include <glm/geometric.hpp>

namespace scenes::detail {

std::vector<glm::dvec2> rectFootprint(const Rect& r) {
    return {{r.x0, r.y0}, {r.x1, r.y0}, {r.x1, r.y1}, {r.x0, r.y1}};
}

void MeshBuilder::triangle(glm::dvec3 a, glm::dvec3 b, glm::dvec3 c, SurfaceClass cls, int32_t inst) {
    // Zero-area triangles add nothing a ray can hit.
    if (glm::length(glm::cross(b - a, c - a)) < 1e-12) return;
    auto& m = *m_mesh;
    const uint32_t base = uint32_t(m.vertices.size());
    m.vertices.emplace_back(a);
    m.vertices.emplace_back(b);
    m.vertices.emplace_back(c);
    m.triangles.emplace_back(base, base + 1, base + 2);
    m.triClass.push_back(cls);
    m.triInstance.push_back(inst);
}

void MeshBuilder::quad(glm::dvec3 a, glm::dvec3 b, glm::dvec3 c, glm::dvec3 d, SurfaceClass cls, int32_t inst) {
    triangle(a, b, c, cls, inst);
    triangle(a, c, d, cls, inst);
}

void MeshBuilder::prism(const std::vector<glm::dvec2>& fp, double z0, double z1, SurfaceClass top, SurfaceClass bottom,
                        const std::vector<SurfaceClass>& sideClasses, int32_t topInstance, int32_t instance) {
    if (z1 - z0 < 1e-9 || fp.size() < 3) return;
    const size_t n = fp.size();
    for (size_t i = 0; i < n; ++i) {
        const glm::dvec2 p = fp[i], q = fp[(i + 1) % n];
        const SurfaceClass cls = sideClasses.size() == n ? sideClasses[i] : sideClasses.front();
        quad({p, z0}, {q, z0}, {q, z1}, {p, z1}, cls, instance);
    }
    for (size_t i = 1; i + 1 < n; ++i) {
        triangle({fp[0], z1}, {fp[i], z1}, {fp[i + 1], z1}, top, topInstance);
        triangle({fp[0], z0}, {fp[i + 1], z0}, {fp[i], z0}, bottom, instance);
    }
}

void MeshBuilder::box(const Rect& r, double z0, double z1, SurfaceClass top, SurfaceClass bottom,
                      const std::array<SurfaceClass, 4>& sides, int32_t topInstance, int32_t instance) {
    prism(rectFootprint(r), z0, z1, top, bottom, {sides.begin(), sides.end()}, topInstance, instance);
}

void MeshBuilder::wedge(const Rect& r, Dir dir, double zLow, double zHigh, double baseZ, SurfaceClass top,
                        SurfaceClass sides, int32_t topInstance, int32_t instance) {
    const auto fp = rectFootprint(r);
    Patch patch{r, zLow, zHigh, dir};
    glm::dvec3 t[4], b[4];
    for (int i = 0; i < 4; ++i) {
        t[i] = {fp[size_t(i)], patch.heightAt(fp[size_t(i)])};
        b[i] = {fp[size_t(i)], baseZ};
    }
    quad(t[0], t[1], t[2], t[3], top, topInstance);
    quad(b[0], b[3], b[2], b[1], sides, instance);
    for (int i = 0; i < 4; ++i) {
        const int j = (i + 1) % 4;
        // A side is a trapezoid; split it so a zero-height end leaves a triangle.
        triangle(b[i], b[j], t[j], sides, instance);
        triangle(b[i], t[j], t[i], sides, instance);
    }
}

} // namespace scenes::detail
