#pragma once
// Environment models built from analytic geometry, as the model stage would build them from a perfect scan: one point
// per voxel on every visible surface (floors, ramps, stair treads and risers, wall faces, ceilings), with exact
// oriented normals, walk flags on the walkable surfaces and one walk-surface id per floor patch. Floors under walls are
// left out, as a scanner cannot see them. Used by the navigation-graph tests and benchmark; world = local (origin 0).

#include "model/environment_model.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

namespace testsupport {

/// An axis-aligned solid (wall, door jamb, balustrade, platform side): xy rectangle and z range, metres.
struct Solid {
    double x0, y0, x1, y1, z0, z1;
    bool containsXY(double x, double y) const { return x > x0 && x < x1 && y > y0 && y < y1; }
    /// Horizontal distance from (x, y) to the rectangle (0 inside).
    double distanceXY(double x, double y) const {
        double dx = std::max({x0 - x, 0.0, x - x1}), dy = std::max({y0 - y, 0.0, y - y1});
        return std::sqrt(dx * dx + dy * dy);
    }
};

class SyntheticModel {
  public:
    explicit SyntheticModel(double voxel) : m_v(voxel) {}

    /// A horizontal walk surface over [x0,x1)×[y0,y1) at height z.
    void floor(double x0, double y0, double x1, double y1, double z, int surface) {
        m_floors.push_back({x0, y0, x1, y1, z, z, surface, 0.0, 0.0});
    }
    /// A walk surface rising linearly along x from z0 at x0 to z1 at x1.
    void rampX(double x0, double y0, double x1, double y1, double z0, double z1, int surface) {
        m_floors.push_back({x0, y0, x1, y1, z0, z1, surface, (z1 - z0) / (x1 - x0), 0.0});
    }
    /// Raises the floors at height baseZ over [x0,x1)×[y0,y1) by dz: a door threshold, a cable cover.
    void bump(double x0, double y0, double x1, double y1, double baseZ, double dz) {
        m_bumps.push_back({x0, y0, x1, y1, baseZ, dz});
    }
    /// A solid whose four vertical faces are scanned (its top is hidden by a ceiling or is too narrow to matter).
    void solid(double x0, double y0, double x1, double y1, double z0, double z1) {
        m_solids.push_back({x0, y0, x1, y1, z0, z1});
    }
    /// A vertical face across x at y (normal +y or -y), from z0 to z1: a stair riser.
    void riserAcrossX(double x0, double x1, double y, double z0, double z1, bool normalPlusY) {
        for (double x = x0 + 0.5 * m_v; x < x1; x += m_v)
            for (double z = z0 + 0.5 * m_v; z < z1; z += m_v)
                addPoint({x, y, z}, {0, normalPlusY ? 1 : -1, 0}, false, -1);
    }
    /// A vertical face across y at x (normal +x or -x), from z0 to z1.
    void riserAcrossY(double y0, double y1, double x, double z0, double z1, bool normalPlusX) {
        for (double y = y0 + 0.5 * m_v; y < y1; y += m_v)
            for (double z = z0 + 0.5 * m_v; z < z1; z += m_v)
                addPoint({x, y, z}, {normalPlusX ? 1 : -1, 0, 0}, false, -1);
    }
    /// A ceiling (normal down, not walkable) over a rectangle at height z.
    void ceiling(double x0, double y0, double x1, double y1, double z) {
        for (double y = y0 + 0.5 * m_v; y < y1; y += m_v)
            for (double x = x0 + 0.5 * m_v; x < x1; x += m_v) addPoint({x, y, z}, {0, 0, -1}, false, -1);
    }

    const std::vector<Solid>& solids() const { return m_solids; }

    /// Points of the true walkable area on a regular grid of the given pitch and offset (independent of the voxels).
    std::vector<glm::dvec3> sampleWalkable(double pitch, double offset) const {
        std::vector<glm::dvec3> out;
        for (const auto& f : m_floors)
            for (double y = std::ceil((f.y0 - offset) / pitch) * pitch + offset; y < f.y1; y += pitch)
                for (double x = std::ceil((f.x0 - offset) / pitch) * pitch + offset; x < f.x1; x += pitch) {
                    if (x < f.x0 || y < f.y0) continue;
                    double z = heightAt(f, x, y);
                    if (keep(x, y, z)) out.emplace_back(x, y, z);
                }
        return out;
    }
    double voxel() const { return m_v; }

    host::EnvironmentModel build() const {
        host::EnvironmentModel m;
        m.voxelSize = m_v;
        m.points = m_points;
        m.normals = m_normals;
        m.isWalk = m_walk;
        m.surfaceId = m_surface;
        for (const auto& f : m_floors) {
            glm::vec3 n = glm::normalize(glm::vec3(float(-f.slopeX), float(-f.slopeY), 1.f));
            for (double y = f.y0 + 0.5 * m_v; y < f.y1; y += m_v)
                for (double x = f.x0 + 0.5 * m_v; x < f.x1; x += m_v) {
                    double z = heightAt(f, x, y);
                    if (!keep(x, y, z)) continue;
                    m.points.emplace_back(float(x), float(y), float(z));
                    m.normals.push_back(n);
                    m.isWalk.push_back(1);
                    m.surfaceId.push_back(f.surface);
                }
        }
        for (const auto& s : m_solids) {
            auto face = [&](glm::dvec3 p, glm::vec3 n) {
                for (const auto& o : m_solids)
                    if (&o != &s && o.containsXY(p.x, p.y) && p.z > o.z0 && p.z < o.z1) return;
                m.points.emplace_back(p);
                m.normals.push_back(n);
                m.isWalk.push_back(0);
                m.surfaceId.push_back(-1);
            };
            for (double z = s.z0 + 0.5 * m_v; z < s.z1; z += m_v) {
                for (double x = s.x0 + 0.5 * m_v; x < s.x1; x += m_v) {
                    face({x, s.y0, z}, {0, -1, 0});
                    face({x, s.y1, z}, {0, 1, 0});
                }
                for (double y = s.y0 + 0.5 * m_v; y < s.y1; y += m_v) {
                    face({s.x0, y, z}, {-1, 0, 0});
                    face({s.x1, y, z}, {1, 0, 0});
                }
            }
        }
        std::map<int, host::WalkSurface> surfaces;
        for (size_t i = 0; i < m.points.size(); ++i) {
            if (m.surfaceId[i] < 0) continue;
            auto& s = surfaces[m.surfaceId[i]];
            if (s.pointCount == 0) s.zMin = s.zMax = m.points[i].z;
            s.id = m.surfaceId[i];
            s.zMin = std::min(s.zMin, m.points[i].z);
            s.zMax = std::max(s.zMax, m.points[i].z);
            s.centroid += m.points[i];
            ++s.pointCount;
        }
        // Surface ids index the surface list: renumber densely.
        std::map<int, int> dense;
        for (auto& [id, s] : surfaces) {
            dense[id] = int(m.surfaces.size());
            s.id = int(m.surfaces.size());
            s.area = double(s.pointCount) * m_v * m_v;
            s.centroid /= float(s.pointCount);
            m.surfaces.push_back(s);
        }
        for (auto& id : m.surfaceId)
            if (id >= 0) id = dense[id];
        return m;
    }

  private:
    struct Floor {
        double x0, y0, x1, y1, z0, z1;
        int surface;
        double slopeX, slopeY;
    };
    double heightAt(const Floor& f, double x, double y) const {
        double z = f.z0 + f.slopeX * (x - f.x0);
        for (const auto& b : m_bumps)
            if (x > b.x0 && x < b.x1 && y > b.y0 && y < b.y1 && std::abs(f.z0 - b.z0) < 0.1) z += b.z1;
        return z;
    }
    bool keep(double x, double y, double z) const {
        for (const auto& s : m_solids)
            if (s.containsXY(x, y) && z >= s.z0 - 0.01 && z <= s.z1) return false;
        return true;
    }
    void addPoint(glm::dvec3 p, glm::vec3 n, bool walk, int surface) {
        m_points.emplace_back(p);
        m_normals.push_back(n);
        m_walk.push_back(walk ? 1 : 0);
        m_surface.push_back(surface);
    }
    double m_v;
    std::vector<Floor> m_floors;
    std::vector<Solid> m_solids;
    std::vector<Solid> m_bumps; // z0: the floor height it applies to, z1: the rise
    std::vector<glm::vec3> m_points, m_normals;
    std::vector<uint8_t> m_walk;
    std::vector<int32_t> m_surface;
};

} // namespace testsupport
