// A scan snapped to the centres of a cubic lattice, one point per occupied cell: what occupancy maps (OctoMap, many
// SLAM tools) export. It reproduces the sampling of such files on any of our own scans.
#include "scenes/scenes.h"

#include <cmath>
#include <unordered_map>

namespace scenes {

host::Result<host::PointCloud> snapToLattice(const host::PointCloud& cloud, double cell) {
    if (!(cell >= 0.001 && cell <= 10))
        return host::Error::badInput("--lattice " + std::to_string(cell) + ": the cell must lie in [0.001, 10] m");
    host::PointCloud out;
    out.origin = cloud.origin;
    out.source = cloud.source;
    // The scanner positions stay: the floor a terrestrial scanner never sees under itself is a property of the scan,
    // not of the lattice (an occupancy map from a moving sensor has no such holes), and the graph fills it from them.
    // Each cell keeps the station of its first point, as it keeps its truth label: the cell's centre lies within
    // half a cell of a point that station saw.
    out.scannerOrigins = cloud.scannerOrigins;
    const bool labels = cloud.label.size() == cloud.size(), ids = cloud.labelId.size() == cloud.size();
    const bool stations = cloud.station.size() == cloud.size();
    // Cells on world multiples of `cell` (world = origin + local, in double), so the lattice does not depend on the
    // cloud's local frame; the first point of a cell gives its truth label, in the order the scan holds them.
    std::unordered_map<uint64_t, uint32_t> seen;
    seen.reserve(cloud.size() / 4);
    auto key = [](int64_t x, int64_t y, int64_t z) {
        constexpr int64_t BIAS = int64_t(1) << 20, MASK = (int64_t(1) << 21) - 1;
        return uint64_t((x + BIAS) & MASK) << 42 | uint64_t((y + BIAS) & MASK) << 21 | uint64_t((z + BIAS) & MASK);
    };
    for (size_t i = 0; i < cloud.size(); ++i) {
        const glm::dvec3 w = cloud.origin + glm::dvec3(cloud.positions[i]);
        const glm::dvec3 k = glm::floor(w / cell);
        if (glm::any(glm::greaterThan(glm::abs(k), glm::dvec3(double(1 << 20) - 1))))
            return host::Error::badInput(cloud.source + ": a point lies more than 2^20 lattice cells from 0");
        if (!seen.emplace(key(int64_t(k.x), int64_t(k.y), int64_t(k.z)), uint32_t(out.size())).second) continue;
        out.positions.push_back(glm::vec3((k + 0.5) * cell - cloud.origin));
        if (labels) out.label.push_back(cloud.label[i]);
        if (ids) out.labelId.push_back(cloud.labelId[i]);
        if (stations) out.station.push_back(cloud.station[i]);
    }
    return out;
}

} // namespace scenes
