#pragma once
// Point colours for the viewer's colour modes. Pure functions over host data; colours are packed RGBA8 in memory
// order (r in the lowest byte), as the renderer's R8G8B8A8_UNORM vertex attribute reads them.

#include "io/point_cloud.h"
#include "model/environment_model.h"

#include <cstdint>
#include <string_view>
#include <vector>

namespace ui {

enum class ColourBy {
    Class,   ///< model: walk surface / other; scan: ground-truth class when present, else its RGB or intensity
    Normal,  ///< |n| as RGB (model only; scans fall back to height)
    Height,  ///< a blue→red ramp over the z range
    Surface, ///< walk-surface id (model) or ground-truth instance id (scan); others grey
};
std::string_view colourByName(ColourBy c);
/// "class", "normal", "height", "surface"; false when unknown.
bool parseColourBy(std::string_view text, ColourBy& out);

constexpr uint32_t packRgba(uint8_t r, uint8_t g, uint8_t b, uint8_t a = 255) {
    return uint32_t(r) | (uint32_t(g) << 8) | (uint32_t(b) << 16) | (uint32_t(a) << 24);
}
/// A ramp from blue (t = 0) through green and yellow to red (t = 1); t clamped.
uint32_t rampColour(float t);
/// Well-separated colours for ids (golden-ratio hues, alternating brightness); id < 0 is grey.
uint32_t idColour(int64_t id);
uint32_t normalColour(const glm::vec3& n);

/// Colours of `cloud`'s points listed in `order` (indices into the cloud), one per entry.
std::vector<uint32_t> colourCloud(const host::PointCloud& cloud, ColourBy by, const std::vector<uint32_t>& order);
/// Colours of the model's points listed in `order`.
std::vector<uint32_t> colourModel(const host::EnvironmentModel& model, ColourBy by, const std::vector<uint32_t>& order);

} // namespace ui
