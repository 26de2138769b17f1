#pragma once
// Clouds for the benchmarks: a building-like cloud generated with a fixed seed.

#include "io/point_cloud.h"

#include <glm/geometric.hpp>

#include <random>
#include <vector>

namespace bench {

/// N points on a 4 × 4 grid of 5 × 4 m rooms, 2.7 m high (floors, ceilings, two walls each, a table top each), with
/// 3 mm noise and one scanner station per room.
inline host::PointCloud generateBuilding(size_t n) {
    struct Rect {
        glm::dvec3 o, a, b;
    };
    std::vector<Rect> rects;
    std::vector<glm::dvec3> stations;
    const double W = 5, D = 4, H = 2.7;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            const glm::dvec3 o(i * W, j * D, 0);
            rects.push_back({o, {W, 0, 0}, {0, D, 0}});
            rects.push_back({o + glm::dvec3(0, 0, H), {W, 0, 0}, {0, D, 0}});
            rects.push_back({o, {W, 0, 0}, {0, 0, H}});
            rects.push_back({o, {0, D, 0}, {0, 0, H}});
            rects.push_back({o + glm::dvec3(1.5, 1.5, 0.75), {1.2, 0, 0}, {0, 0.8, 0}});
            stations.push_back(o + glm::dvec3(W / 2, D / 2, 1.5));
        }
    double total = 0;
    for (const auto& r : rects) total += glm::length(glm::cross(r.a, r.b));
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(0, 1);
    std::normal_distribution<double> noise(0, 0.003);
    host::PointCloud c;
    c.origin = {10, 8, 1};
    c.scannerOrigins = stations;
    c.positions.reserve(n);
    c.station.reserve(n);
    for (size_t k = 0; k < rects.size(); ++k) {
        const auto& r = rects[k];
        const size_t m = size_t(double(n) * glm::length(glm::cross(r.a, r.b)) / total);
        const glm::dvec3 nrm = glm::normalize(glm::cross(r.a, r.b));
        for (size_t i = 0; i < m; ++i) {
            const glm::dvec3 p = r.o + r.a * u(rng) + r.b * u(rng) + nrm * noise(rng);
            c.positions.emplace_back(glm::vec3(p - c.origin));
            c.station.push_back(uint16_t(k / 5));
        }
    }
    c.source = "generated building";
    return c;
}

} // namespace bench
