#pragma once
// A registered point cloud in walkscan's frame: SI metres, +Z up. Readers convert units and axes; they shift the
// double-precision input to a local origin so that float positions keep sub-millimetre precision far from 0.

#include <glm/gtc/type_precision.hpp>
#include <glm/vec3.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace host {

struct PointCloud {
    glm::dvec3 origin{0.0};                 ///< world position = origin + positions[i] (metres)
    std::vector<glm::vec3> positions;       ///< local positions (metres, +Z up)
    std::vector<glm::vec3> normals;         ///< empty, or a unit normal per point (e.g. truth of simulated scans)
    std::vector<float> intensity;           ///< empty, or one per point (scanner units, usually [0, 1])
    std::vector<glm::u8vec3> colour;        ///< empty, or one RGB per point
    std::vector<uint16_t> label;            ///< empty, or a ground-truth class per point (see scenes/truth.h)
    std::vector<int32_t> labelId;           ///< empty, or a ground-truth instance (surface) id per point
    std::vector<glm::dvec3> scannerOrigins; ///< world positions of the stations that saw the cloud, if known
    std::vector<uint16_t> station;          ///< empty, or the index into scannerOrigins that saw each point
    std::string source;                     ///< file name(s) it was read from, for messages

    size_t size() const { return positions.size(); }
    bool empty() const { return positions.empty(); }
};

} // namespace host
