#pragma once
// A small synthetic room sampled like a scan (uniform random points with millimetre noise), with the true class and
// normal of every point: floor, ceiling, four walls, a table top and a three-tread stair. Used by the model tests to
// check properties against known truth without the scenes module.

#include "io/point_cloud.h"

#include <glm/geometric.hpp>

#include <cmath>
#include <random>
#include <vector>

namespace synth {

enum Class : uint16_t { FLOOR = 1, CEILING = 2, WALL = 3, TABLE = 4, TREAD = 5, RISER = 6, TABLE_SIDE = 7 };

struct Truth {
    std::vector<uint16_t> cls;
    std::vector<glm::vec3> normal; ///< true outward normal (toward the room's air)
    std::vector<int> part;         ///< which surface instance (tread k, table, floor...)
};

struct Room {
    host::PointCloud cloud;
    Truth truth;
};

/// Room of 4 × 3 m, 2.5 m high, floor at z = 0 (plus `offset`), a 1 × 0.8 m table top at 0.75 m, three stair treads
/// 0.3 m deep and 0.17 m high along the x = 4 wall. `perM2` points per m²; noise σ = 2 mm. With `scanner` the cloud
/// records a station at (2, 1.5, 1.2) + offset.
inline Room makeRoom(double perM2, glm::dvec3 offset = {0, 0, 0}, bool scanner = true, unsigned seed = 7) {
    Room r;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::normal_distribution<double> noise(0, 0.002);
    std::vector<glm::dvec3> world;
    auto rect = [&](glm::dvec3 o, glm::dvec3 a, glm::dvec3 b, glm::vec3 n, Class c, int part) {
        const double area = glm::length(glm::cross(a, b));
        const size_t count = size_t(area * perM2);
        for (size_t i = 0; i < count; ++i) {
            glm::dvec3 p = o + a * u(rng) + b * u(rng) + glm::dvec3(n) * noise(rng);
            world.push_back(p);
            r.truth.cls.push_back(c);
            r.truth.normal.push_back(n);
            r.truth.part.push_back(part);
        }
    };
    const double W = 4, D = 3, H = 2.5;
    // Floor, except under the stair footprint (x in [3.1, 4]).
    rect({0, 0, 0}, {3.1, 0, 0}, {0, D, 0}, {0, 0, 1}, FLOOR, 0);
    rect({0, 0, H}, {W, 0, 0}, {0, D, 0}, {0, 0, -1}, CEILING, 1);
    rect({0, 0, 0}, {W, 0, 0}, {0, 0, H}, {0, 1, 0}, WALL, 2);
    rect({0, D, 0}, {W, 0, 0}, {0, 0, H}, {0, -1, 0}, WALL, 3);
    rect({0, 0, 0}, {0, D, 0}, {0, 0, H}, {1, 0, 0}, WALL, 4);
    rect({W, 0, 0}, {0, D, 0}, {0, 0, H}, {-1, 0, 0}, WALL, 5);
    // Table top and its edge band.
    rect({0.8, 0.8, 0.75}, {1.0, 0, 0}, {0, 0.8, 0}, {0, 0, 1}, TABLE, 6);
    // Stairs along the x = 4 wall: treads at 0.17, 0.34, 0.51 m, each 0.3 m deep, full width.
    for (int k = 0; k < 3; ++k) {
        const double x0 = 3.1 + 0.3 * k, z = 0.17 * (k + 1);
        rect({x0, 0, z}, {0.3, 0, 0}, {0, D, 0}, {0, 0, 1}, TREAD, 10 + k);
        rect({x0, 0, z - 0.17}, {0, D, 0}, {0, 0, 0.17}, {-1, 0, 0}, RISER, 20 + k);
    }
    r.cloud.origin = glm::floor(offset + glm::dvec3(W / 2, D / 2, H / 2));
    for (const auto& p : world) r.cloud.positions.emplace_back(glm::vec3(p + offset - r.cloud.origin));
    if (scanner) {
        r.cloud.scannerOrigins.push_back(offset + glm::dvec3(2, 1.5, 1.2));
        r.cloud.station.assign(world.size(), 0);
    }
    r.cloud.source = "synthetic room";
    return r;
}

/// A 6 × 6 m floor at z = 0 seen far from its scanner: points only on concentric scan rings 0.25 m apart (1 cm along
/// each ring, σ = 2 mm), from 1.5 m out, around a station 1.5 m above the floor's centre. At 5 cm voxels the default
/// 3-voxel PCA sphere around a ring voxel holds that ring alone.
inline host::PointCloud makeRingFloor() {
    host::PointCloud c;
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.002);
    for (double r = 1.5; r < 4.2; r += 0.25)
        for (double t = 0; t < 2 * M_PI; t += 0.01 / r) {
            const double x = r * std::cos(t), y = r * std::sin(t);
            if (std::abs(x) > 3 || std::abs(y) > 3) continue;
            c.positions.emplace_back(float(x + noise(rng)), float(y + noise(rng)), float(noise(rng)));
        }
    c.scannerOrigins.push_back({0, 0, 1.5});
    c.station.assign(c.positions.size(), 0);
    c.source = "ring floor";
    return c;
}

} // namespace synth
