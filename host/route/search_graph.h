#pragma once
// Path search over a compact directed graph (CSR): Dijkstra, Yen's k shortest loopless paths and the method's
// bounded depth-first enumeration. The graph is read-only and can be shared; a PathSearch owns the scratch memory
// of one query thread.

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

namespace host {

/// Directed arcs in compressed rows. An undirected edge appears as two arcs with the same edge id.
struct SearchGraph {
    std::vector<uint32_t> offsets; ///< size nodeCount()+1; arcs of node v are [offsets[v], offsets[v+1])
    std::vector<uint32_t> targets; ///< arc → head node
    std::vector<double> weights;   ///< arc → weight (> 0, finite)
    std::vector<uint32_t> edgeIds; ///< arc → id of the edge it came from

    size_t nodeCount() const { return offsets.empty() ? 0 : offsets.size() - 1; }
    size_t arcCount() const { return targets.size(); }
};

struct Arc {
    uint32_t from, to;
    double weight;
    uint32_t edgeId;
};

/// Builds the CSR from an arc list (any order). Arcs with a node index ≥ nodeCount are a programmer error.
SearchGraph buildSearchGraph(size_t nodeCount, const std::vector<Arc>& arcs);

struct GraphPath {
    std::vector<uint32_t> nodes; ///< from source to target
    std::vector<uint32_t> arcs;  ///< arc indices, nodes.size()-1 of them
    double weight = 0;
};

/// The largest w such that some path s→t uses only arcs with capacity ≥ w (the maximin or "widest path" value);
/// 0 when t cannot be reached, +infinity when s == t. `capacity` has one value per arc.
double widestPathCapacity(const SearchGraph& graph, const std::vector<double>& capacity, uint32_t s, uint32_t t);

/// The graph with only the arcs whose capacity is at least `minCapacity` (node indices unchanged).
SearchGraph filterArcs(const SearchGraph& graph, const std::vector<double>& capacity, double minCapacity);

class PathSearch {
  public:
    explicit PathSearch(const SearchGraph& graph);

    /// Shortest path from s to t, or nullopt when t cannot be reached.
    std::optional<GraphPath> shortest(uint32_t s, uint32_t t);

    /// Up to k shortest loopless paths in order of weight (Yen 1971). Spur searches are A* guided by the exact
    /// distances to t on the whole graph, which stay admissible when nodes and arcs are banned.
    std::vector<GraphPath> kShortest(uint32_t s, uint32_t t, size_t k);

    /// The method's bounded depth-first search: loopless paths s→t with weight ≤ maxWeight, at most maxPaths of them,
    /// and at most maxExpansions node expansions (so large graphs stay bounded). Pruned by the distance to t.
    std::vector<GraphPath> boundedDepthFirst(uint32_t s, uint32_t t, double maxWeight, size_t maxPaths,
                                             size_t maxExpansions = 200000);

    /// Distances from every node to t (infinity when unreachable), computed once per target and cached.
    const std::vector<double>& distancesTo(uint32_t t);

    static constexpr double INF = std::numeric_limits<double>::infinity();

  private:
    std::optional<GraphPath> aStar(uint32_t s, uint32_t t, const std::vector<uint8_t>& bannedNode,
                                   const std::vector<uint8_t>& bannedArc);
    const SearchGraph* m_graph;
    // Reverse adjacency for distances to a target.
    std::vector<uint32_t> m_revOffsets, m_revArcs, m_arcTail;
    uint32_t m_cachedTarget = UINT32_MAX;
    std::vector<double> m_toTarget;
    std::vector<double> m_g;
    std::vector<uint32_t> m_prevArc;
    std::vector<uint32_t> m_touched;
};

} // namespace host
