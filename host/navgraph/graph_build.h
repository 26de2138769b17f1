#pragma once
// Internal to navgraph/: the steps of buildNavGraph after the layered height field (layer_field.h).

#include "navgraph/layer_field.h"

#include <vector>

namespace host::navgraph_detail {

/// 1 for free spans of a connected free region of at least minArea (m²); 0 for the rest (specks, blocked spans).
std::vector<uint8_t> regionMask(const LayerField& field, double minArea);

struct Placement {
    std::vector<NavNode> nodes;
    std::vector<uint32_t> nodeSpan; ///< the span under each node's centre
    double freeArea = 0;            ///< m², free spans in kept regions
    double coveredArea = 0;         ///< m², of which inside some node's cylinder
};

/// Greedy cover of the free space by cylinders, largest clearance first: the first nodes fall on the medial axis
/// (the ridge of the clearance), later ones fill the gaps it leaves, down to minRadius.
Placement placeNodes(Context& ctx, const NavGraphConfig& cfg, const LayerField& field, const std::vector<uint8_t>& mask,
                     const std::vector<int32_t>& layers, double minRadius);

/// Barriers found on the height field, and a per-span tag (index into barriers, or -1) where each lies.
struct BarrierSet {
    std::vector<Barrier> barriers;
    std::vector<int32_t> tag;
    std::vector<uint8_t> side; ///< floor barriers and steps: 0 on the low side, 1 on the high side
    float noise = 0;           ///< robust spread of the height change between neighbouring cells (m)
};
/// Robust spread (m) of the height change between neighbouring cells of the walk surfaces: surface noise.
float jumpNoise(const LayerField& field, const std::vector<uint8_t>& mask);
BarrierSet detectBarriers(const NavGraphConfig& cfg, const LayerField& field, const std::vector<uint8_t>& mask,
                          double minRadius);

/// Edges between overlapping cylinders whose straight walk over the height field succeeds, with their attributes and
/// the barriers they cross (a floor barrier when the walk steps over its jump; a passage or slope when it enters it).
std::vector<NavEdge> buildEdges(Context& ctx, const NavGraphConfig& cfg, const LayerField& field,
                                const std::vector<NavNode>& nodes, const std::vector<uint32_t>& nodeSpan,
                                const BarrierSet& barriers);

} // namespace host::navgraph_detail
