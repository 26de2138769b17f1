#pragma once
// Internal to navgraph/: the 2.5D layered height field the graph is built on. Each grid column holds zero or more
// walk spans (one per walk surface crossing the column); spans link to the span of each of the 8 neighbour columns
// whose height differs by at most the step height, so storeys and overlapping floors never link. This is the one
// place where world units become grid units.

#include "core/context.h"
#include "core/result.h"
#include "model/environment_model.h"
#include "navgraph/navgraph.h"

#include <glm/glm.hpp>
#include <glm/gtc/type_precision.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace host::navgraph_detail {

/// Direction d: 0 +x, 1 +x+y, 2 +y, 3 -x+y, 4 -x, 5 -x-y, 6 -y, 7 +x-y. Opposite of d is (d + 4) % 8.
inline constexpr std::array<int, 8> DX{1, 1, 0, -1, -1, -1, 0, 1};
inline constexpr std::array<int, 8> DY{0, 1, 1, 1, 0, -1, -1, -1};
inline constexpr uint8_t NO_LINK = 0xFF;

struct LayerField {
    double cell = 0;                 ///< m
    glm::dvec2 corner{0.0};          ///< local xy of column (0,0)'s lower corner
    int nx = 0, ny = 0;              ///< at most 65535 each
    std::array<int64_t, 8> offset{}; ///< column index step of each direction (DX + DY·nx)
    std::vector<uint32_t> cellStart; ///< nx*ny+1; spans of column c are [cellStart[c], cellStart[c+1])
    // per span
    std::vector<uint32_t> column;             ///< column index of the span
    std::vector<glm::u16vec2> colXY;          ///< column x, y of the span
    std::vector<float> z;                     ///< surface height (m, local)
    std::vector<glm::vec2> grad;              ///< dz/dx, dz/dy of the surface from the walk normals
    std::vector<int32_t> surfaceId;           ///< the model's walk surface (majority), or -1
    std::vector<uint8_t> blocked;             ///< 1: an obstacle stands on it within the body height
    std::vector<uint8_t> filled;              ///< 1: filled into a one-column hole (no walk point of its own)
    std::vector<glm::vec2> obstacleXY;        ///< blocked spans: one obstacle point (local xy)
    std::vector<std::array<uint8_t, 8>> link; ///< per direction, index of the linked span within its column
    /// Per span, bit d / 2 for the directions d = 0, 2, 4, 6: no link that way, and the next column holds no point
    /// below the span's height + bodyHeight other than within a step of it, or only points under an underside less
    /// than 0.6 m below it there or in the columns beyond (the slab over a storey beneath): a gap in the floor points
    /// (unseen floor, a lattice's missing cells), not a wall, a step too high, furniture or a drop.
    std::vector<uint8_t> gapSide;
    // filled by computeClearance
    std::vector<float> clearance; ///< m; 0 on blocked spans; to obstacles and to the edges of the walk spans
    std::vector<glm::vec2> site;  ///< nearest obstacle point (local xy)
    /// m: the same, with gaps in the floor points (gapSide) not counted as obstacles: what passage widths (narrow
    /// passages, the edges' minClearance) are measured with, so a passage comes only from obstacle points in the
    /// body's height band (or a drop), never from floor the scan did not see.
    std::vector<float> wallClearance;
    std::vector<glm::vec2> wallSite; ///< nearest obstacle point of wallClearance (local xy)

    size_t spanCount() const { return z.size(); }
    int cx(uint32_t s) const { return colXY[s].x; }
    int cy(uint32_t s) const { return colXY[s].y; }
    glm::vec2 centre(uint32_t s) const {
        return {float(corner.x + (cx(s) + 0.5) * cell), float(corner.y + (cy(s) + 0.5) * cell)};
    }
    /// The span linked in direction d, or -1.
    int64_t neighbour(uint32_t s, int d) const {
        uint8_t l = link[s][size_t(d)];
        if (l == NO_LINK) return -1;
        return int64_t(cellStart[size_t(int64_t(column[s]) + offset[size_t(d)])]) + l;
    }
    /// Height difference to a linked neighbour not explained by the surface slope (m).
    float jump(uint32_t s, uint32_t n, int d) const {
        // The slope that both spans agree on (the smaller of their directional slopes when of one sign, else 0): a
        // ramp predicts its rise, a riser next to a flat tread is not explained away by the slope at its nosing.
        const float a = grad[s].x * float(DX[size_t(d)]) + grad[s].y * float(DY[size_t(d)]);
        const float b = grad[n].x * float(DX[size_t(d)]) + grad[n].y * float(DY[size_t(d)]);
        const float both = a * b > 0 ? (std::abs(a) < std::abs(b) ? a : b) : 0.f;
        const float pred = float(cell) * both;
        return (z[n] - z[s]) - pred;
    }
};

/// Connected components of the spans where keep(s) holds, joined through 4-direction links where join(s, n, d)
/// holds (join must be symmetric). A raster-order union-find: sequential memory access, unlike a flood. Returns a
/// label per span (-1 where !keep) numbered in raster order of first appearance, and the count.
template <class Keep, class Join>
std::vector<int32_t> labelComponents(const LayerField& f, Keep&& keep, Join&& join, uint32_t& count) {
    const size_t spans = f.spanCount();
    std::vector<uint32_t> parent(spans);
    auto find = [&](uint32_t a) {
        while (parent[a] != a) a = parent[a] = parent[parent[a]];
        return a;
    };
    for (uint32_t s = 0; s < spans; ++s) {
        parent[s] = s;
        if (!keep(s)) continue;
        for (int d : {4, 6}) { // -x and -y: spans already visited in raster order
            int64_t nb = f.neighbour(s, d);
            if (nb < 0 || !keep(uint32_t(nb)) || !join(s, uint32_t(nb), d)) continue;
            uint32_t a = find(s), b = find(uint32_t(nb));
            if (a != b) parent[std::max(a, b)] = std::min(a, b);
        }
    }
    std::vector<int32_t> label(spans, -1);
    count = 0;
    for (uint32_t s = 0; s < spans; ++s) {
        if (!keep(s)) continue;
        uint32_t r = find(s);
        label[s] = r == s ? int32_t(count++) : label[r];
    }
    return label;
}

/// Bins the model's points into columns, forms walk spans, marks obstacles and links neighbours.
Result<LayerField> buildLayerField(Context& ctx, const NavGraphConfig& cfg, double cell, const EnvironmentModel& model);

/// Distance from every free span to the nearest obstacle (blocked span, hole, or drop/wall beyond the step height),
/// exact-Euclidean to the obstacle points by vector propagation over the span links.
void computeClearance(LayerField& field);

/// Continuous regions: spans joined by links without a barrier-sized jump. Returns a label per span (-1 blocked).
std::vector<int32_t> labelLayers(const LayerField& field, double barrierMinHeight, uint32_t& count);

} // namespace host::navgraph_detail
