#pragma once
// The navigation graph (A3): where a person can walk, how much room there is and how the spaces connect.
//
// Built from the environment model in the manner of Pettré et al.: each node is a vertical cylinder standing on a
// walk surface, of radius r = the distance to the nearest obstacle and height h = the walkable step height; an edge
// joins two nodes whose cylinders overlap (horizontally, and vertically within the step height) and whose common
// region is walkable. Free space is computed on a 2.5D layered height field (one or more walk spans per grid column,
// as Recast's compact height field) so that storeys and a landing above a corridor stay separate layers; a staircase
// becomes a chain of nodes. Barriers (thresholds, single steps, steps too high, steep slopes, narrow passages) are
// reported with the edges they affect. Built data is immutable; queries (NodeLocator) own their own indices.

#include "core/context.h"
#include "core/result.h"
#include "model/environment_model.h"

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace host {

/// Parameters of buildNavGraph. Lengths in metres, angles in radians. Limits are checked; a violation is BadInput.
struct NavGraphConfig {
    /// Walkable step height h (m), > 0 and below bodyHeight. Height jumps up to h are walked over; larger ones are
    /// drops or walls. Also the height of every node's cylinder.
    double stepHeight = 0.2;
    /// Clear height a person needs above the walk surface (m), in (stepHeight, 4]. Any point (walk or not) between
    /// stepHeight and bodyHeight above a walk span makes that span an obstacle (walls, furniture, door frames, a low
    /// landing above a corridor).
    double bodyHeight = 1.8;
    /// Grid cell of the layered height field (m); 0 = the model's voxel size. Limits: [voxel/2, 1].
    double cellSize = 0;
    /// Smallest node radius (m), >= 0. Free space closer to an obstacle than this gets no node of its own but is still
    /// covered by the cylinders of nearby nodes. 0 = 1.5 cells.
    double minNodeRadius = 0;
    /// A height jump between neighbouring cells of at least this (m) that is not explained by the surface slope is a
    /// floor barrier (threshold, cable, single step). Limits: (0, stepHeight).
    double barrierMinHeight = 0.01;
    /// A step at least this high (m) makes an edge a stair edge (isStair). Limits: [barrierMinHeight, stepHeight].
    double stairRiserMin = 0.1;
    /// Jumps taller than stepHeight and up to this (m) are reported as "step too high" barriers; taller ones are
    /// drops, furniture or walls and are not reported. Limits: [stepHeight, bodyHeight].
    double highStepMax = 0.6;
    /// Surface inclinations steeper than this (rad) are reported as steep-slope barriers. Default 6° (a 1:12 ramp is
    /// 4.8°). Limits: (0, 60°).
    double slopeLimit = 6.0 * 3.14159265358979323846 / 180.0;
    /// Smallest area (m²) of a steep-slope region worth reporting (smaller ones are normal noise at edges).
    double slopeMinArea = 0.25;
    /// Passages narrower than this (m) are reported as narrow-passage barriers. Limits: (0, 10].
    double minPassageWidth = 0.8;
    /// Free regions smaller than this (m²) get no nodes (specks of floor between furniture, scan artefacts).
    double minRegionArea = 0.25;
    /// Holes in a walk surface up to this wide (m) are filled: gaps between scan lines where the floor is seen at a
    /// grazing angle, the shadow behind a threshold, a cable cover's top the model did not flag walkable. Wider ones
    /// are holes (or drops, where the surface beyond is lower by more than a step). Limits: [0, 1]. The unseen floor
    /// within 2 m of a scanner station (the model's scannerOrigins) is filled whatever this is.
    double maxHoleWidth = 0.3;
};

/// One node: a vertical cylinder on a walk surface.
struct NavNode {
    glm::vec3 position{0.f}; ///< centre of the cylinder's base, on the walk surface (local, m)
    float radius = 0;        ///< r(v): horizontal distance to the nearest obstacle (m)
    float height = 0;        ///< h: the walkable step height the graph was built with (m)
    int32_t surfaceId = -1;  ///< the model's walk surface under the centre, or -1
    int32_t layer = -1;      ///< continuous free-space region (no jump of barrierMinHeight or more inside it)
    int32_t component = -1;  ///< connected component of the graph (nodes joined by edges)
};

/// One edge between two overlapping cylinders. Directional attributes (stepUp, stepDown) read from a to b.
struct NavEdge {
    uint32_t a = 0, b = 0;  ///< node indices, a < b
    float length = 0;       ///< 3D distance between the node centres (m)
    float minClearance = 0; ///< smallest distance to an obstacle along the segment a→b (m); passage width ≈ 2×
    float stepUp = 0;       ///< highest single step up walking a→b (m), >= 0
    float stepDown = 0;     ///< highest single step down walking a→b (m), >= 0
    float slope = 0;        ///< inclination of the segment with the steps taken out (rad), >= 0
    bool isStair = false;   ///< crosses a step of at least stairRiserMin
    std::vector<uint32_t> barriers; ///< indices into NavGraph::barriers of the barriers the edge crosses

    float minWidth() const { return 2.f * minClearance; }
    float stepUpFrom(uint32_t node) const { return node == a ? stepUp : stepDown; }
    float stepDownFrom(uint32_t node) const { return node == a ? stepDown : stepUp; }
};

enum class BarrierKind : uint8_t {
    SmallBarrier = 0,  ///< height jump in [barrierMinHeight, stepHeight]: threshold, cable, single step
    HighStep = 1,      ///< height jump in (stepHeight, highStepMax]: a step that cannot be walked up
    SteepSlope = 2,    ///< a region inclined more than slopeLimit
    NarrowPassage = 3, ///< free space narrower than minPassageWidth between two wider spaces
};
const char* barrierKindName(BarrierKind kind);

struct Barrier {
    BarrierKind kind = BarrierKind::SmallBarrier;
    glm::vec3 position{0.f}; ///< centre of the barrier on the lower walk surface (local, m)
    /// SmallBarrier/HighStep: height (m); SteepSlope: inclination (rad); NarrowPassage: width (m).
    float value = 0;
    float extent = 0;            ///< length of the barrier along the floor (m)
    std::vector<uint32_t> edges; ///< edges that cross it (for HighStep: none can; see nodes)
    std::vector<uint32_t> nodes; ///< nodes whose cylinders touch it
};

/// The graph. Node positions are local to the model (world = model origin + local).
struct NavGraph {
    static constexpr uint32_t FORMAT_VERSION = 3;

    NavGraphConfig config;  ///< what it was built with
    double cellSize = 0;    ///< the grid cell actually used (m)
    glm::dvec3 origin{0.0}; ///< the model's origin (world of local 0)
    std::vector<NavNode> nodes;
    std::vector<NavEdge> edges;
    std::vector<Barrier> barriers;
    /// Adjacency in compressed rows: the edges of node i are adjEdges[adjStart[i] .. adjStart[i+1]).
    std::vector<uint32_t> adjStart;
    std::vector<uint32_t> adjEdges;
    uint32_t componentCount = 0;
    double freeArea = 0;    ///< walkable free area of the height field (m²)
    double coveredArea = 0; ///< part of freeArea inside some node's cylinder (m²)
    /// Content id of the model it was built on (EnvironmentModel::contentId, model.json "content_id"); the loader
    /// refuses a graph whose id differs from its folder's model. Empty: the model was not saved yet.
    std::string modelId;
    /// Seconds per build step (height field, clearance, regions, nodes, barriers, edges, finish); not stored.
    std::vector<StageTiming> buildTimings;

    /// The node at the other end of edge e from node i.
    uint32_t other(uint32_t e, uint32_t i) const { return edges[e].a == i ? edges[e].b : edges[e].a; }
    /// Fills adjStart/adjEdges from edges and the component of every node (called by the builder and the loader).
    void finalize();
};

/// Builds the graph. Errors (BadInput): a model without walk surfaces, inconsistent model arrays, a configuration
/// outside its limits (a step height <= 0 or not below the body height: taller than a storey). Cancellable.
Result<NavGraph> buildNavGraph(Context& ctx, const NavGraphConfig& cfg, const EnvironmentModel& model);

/// Spatial queries over a graph. Owns its own bucket index; the graph must outlive it and must not change.
class NodeLocator {
  public:
    explicit NodeLocator(const NavGraph& graph, float bucketSize = 1.0f);

    /// The node for a point p on a walk surface: among nodes whose base is at most maxVertical (m) above or below p
    /// and whose cylinder comes within maxHorizontal (m) of p horizontally, a node whose cylinder contains p wins (the
    /// nearest centre among those), else the one whose cylinder is nearest. -1 when there is none (or p not finite).
    int32_t nearest(const glm::vec3& p, float maxVertical = 0.5f, float maxHorizontal = 2.0f) const;
    /// All nodes whose cylinder contains p horizontally and whose base is within maxVertical of p.z.
    std::vector<uint32_t> containing(const glm::vec3& p, float maxVertical = 0.5f) const {
        return touching(p, 0, maxVertical);
    }
    /// All nodes whose cylinder comes within reach (m) of p horizontally and whose base is within maxVertical of p.z.
    std::vector<uint32_t> touching(const glm::vec3& p, float reach, float maxVertical) const;

  private:
    template <class F> void forBuckets(float x0, float y0, float x1, float y1, F&& f) const;
    const NavGraph* m_graph;
    float m_bucket;
    glm::vec2 m_min{0.f};
    int m_nx = 0, m_ny = 0;
    std::vector<uint32_t> m_start; ///< per bucket, into m_items
    std::vector<uint32_t> m_items; ///< node ids, each in every bucket its cylinder overlaps
};

} // namespace host
