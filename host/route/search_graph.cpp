#include "route/search_graph.h"

#include <algorithm>
#include <cassert>
#include <queue>
#include <set>

namespace host {

SearchGraph buildSearchGraph(size_t nodeCount, const std::vector<Arc>& arcs) {
    SearchGraph g;
    g.offsets.assign(nodeCount + 1, 0);
    for (const Arc& a : arcs) {
        assert(a.from < nodeCount && a.to < nodeCount);
        ++g.offsets[a.from + 1];
    }
    for (size_t i = 0; i < nodeCount; ++i) g.offsets[i + 1] += g.offsets[i];
    g.targets.resize(arcs.size());
    g.weights.resize(arcs.size());
    g.edgeIds.resize(arcs.size());
    std::vector<uint32_t> fill(g.offsets.begin(), g.offsets.end() - 1);
    for (const Arc& a : arcs) {
        const uint32_t slot = fill[a.from]++;
        g.targets[slot] = a.to;
        g.weights[slot] = a.weight;
        g.edgeIds[slot] = a.edgeId;
    }
    return g;
}

double widestPathCapacity(const SearchGraph& g, const std::vector<double>& capacity, uint32_t s, uint32_t t) {
    if (s >= g.nodeCount() || t >= g.nodeCount()) return 0;
    if (s == t) return std::numeric_limits<double>::infinity();
    std::vector<double> best(g.nodeCount(), 0);
    std::priority_queue<std::pair<double, uint32_t>> heap; // max-heap on the bottleneck so far
    best[s] = std::numeric_limits<double>::infinity();
    heap.push({best[s], s});
    while (!heap.empty()) {
        auto [b, v] = heap.top();
        heap.pop();
        if (b < best[v]) continue;
        if (v == t) return b;
        for (uint32_t a = g.offsets[v]; a < g.offsets[v + 1]; ++a) {
            const double nb = std::min(b, capacity[a]);
            const uint32_t u = g.targets[a];
            if (nb > best[u]) {
                best[u] = nb;
                heap.push({nb, u});
            }
        }
    }
    return 0;
}

SearchGraph filterArcs(const SearchGraph& g, const std::vector<double>& capacity, double minCapacity) {
    std::vector<Arc> arcs;
    for (uint32_t v = 0; v < g.nodeCount(); ++v)
        for (uint32_t a = g.offsets[v]; a < g.offsets[v + 1]; ++a)
            if (capacity[a] >= minCapacity) arcs.push_back({v, g.targets[a], g.weights[a], g.edgeIds[a]});
    return buildSearchGraph(g.nodeCount(), arcs);
}

PathSearch::PathSearch(const SearchGraph& graph) : m_graph(&graph) {
    const size_t n = graph.nodeCount();
    m_revOffsets.assign(n + 1, 0);
    for (uint32_t t : graph.targets) ++m_revOffsets[t + 1];
    for (size_t i = 0; i < n; ++i) m_revOffsets[i + 1] += m_revOffsets[i];
    m_revArcs.resize(graph.arcCount());
    m_arcTail.resize(graph.arcCount());
    for (uint32_t v = 0; v < n; ++v)
        for (uint32_t a = graph.offsets[v]; a < graph.offsets[v + 1]; ++a) m_arcTail[a] = v;
    std::vector<uint32_t> fill(m_revOffsets.begin(), m_revOffsets.end() - 1);
    for (uint32_t v = 0; v < n; ++v)
        for (uint32_t a = graph.offsets[v]; a < graph.offsets[v + 1]; ++a) m_revArcs[fill[graph.targets[a]]++] = a;
    m_g.assign(n, INF);
    m_prevArc.assign(n, UINT32_MAX);
}

const std::vector<double>& PathSearch::distancesTo(uint32_t t) {
    if (m_cachedTarget == t) return m_toTarget;
    const SearchGraph& g = *m_graph;
    const size_t n = g.nodeCount();
    m_toTarget.assign(n, INF);
    using Item = std::pair<double, uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
    m_toTarget[t] = 0;
    heap.push({0, t});
    while (!heap.empty()) {
        auto [d, v] = heap.top();
        heap.pop();
        if (d > m_toTarget[v]) continue;
        for (uint32_t i = m_revOffsets[v]; i < m_revOffsets[v + 1]; ++i) {
            const uint32_t a = m_revArcs[i];
            const uint32_t u = m_arcTail[a];
            const double nd = d + g.weights[a];
            if (nd < m_toTarget[u]) {
                m_toTarget[u] = nd;
                heap.push({nd, u});
            }
        }
    }
    m_cachedTarget = t;
    return m_toTarget;
}

std::optional<GraphPath> PathSearch::aStar(uint32_t s, uint32_t t, const std::vector<uint8_t>& bannedNode,
                                           const std::vector<uint8_t>& bannedArc) {
    const SearchGraph& g = *m_graph;
    const std::vector<double>& h = distancesTo(t);
    if (h[s] == INF || bannedNode[s]) return std::nullopt;
    for (uint32_t v : m_touched) {
        m_g[v] = INF;
        m_prevArc[v] = UINT32_MAX;
    }
    m_touched.clear();
    using Item = std::pair<double, uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
    m_g[s] = 0;
    m_touched.push_back(s);
    open.push({h[s], s});
    bool found = false;
    while (!open.empty()) {
        auto [f, v] = open.top();
        open.pop();
        if (f > m_g[v] + h[v] + 1e-12) continue;
        if (v == t) {
            found = true;
            break;
        }
        for (uint32_t a = g.offsets[v]; a < g.offsets[v + 1]; ++a) {
            const uint32_t u = g.targets[a];
            if (bannedArc[a] || bannedNode[u] || h[u] == INF) continue;
            const double ng = m_g[v] + g.weights[a];
            if (ng < m_g[u]) {
                if (m_g[u] == INF) m_touched.push_back(u);
                m_g[u] = ng;
                m_prevArc[u] = a;
                open.push({ng + h[u], u});
            }
        }
    }
    if (!found) return std::nullopt;
    GraphPath p;
    p.weight = m_g[t];
    for (uint32_t v = t; v != s;) {
        const uint32_t a = m_prevArc[v];
        p.arcs.push_back(a);
        p.nodes.push_back(v);
        v = m_arcTail[a];
    }
    p.nodes.push_back(s);
    std::reverse(p.nodes.begin(), p.nodes.end());
    std::reverse(p.arcs.begin(), p.arcs.end());
    return p;
}

std::optional<GraphPath> PathSearch::shortest(uint32_t s, uint32_t t) {
    if (s >= m_graph->nodeCount() || t >= m_graph->nodeCount()) return std::nullopt;
    std::vector<uint8_t> noNodes(m_graph->nodeCount(), 0), noArcs(m_graph->arcCount(), 0);
    if (s == t) return GraphPath{{s}, {}, 0};
    return aStar(s, t, noNodes, noArcs);
}

std::vector<GraphPath> PathSearch::kShortest(uint32_t s, uint32_t t, size_t k) {
    std::vector<GraphPath> result;
    if (k == 0) return result;
    auto first = shortest(s, t);
    if (!first) return result;
    result.push_back(*first);
    if (s == t) return result;
    const SearchGraph& g = *m_graph;
    std::vector<uint8_t> bannedNode(g.nodeCount(), 0), bannedArc(g.arcCount(), 0);
    // Candidates ordered by weight, then by node sequence so that ties are deterministic.
    auto less = [](const GraphPath& a, const GraphPath& b) {
        return a.weight != b.weight ? a.weight < b.weight : a.nodes < b.nodes;
    };
    std::set<GraphPath, decltype(less)> candidates(less);
    auto arcBetween = [&](uint32_t from, uint32_t to, std::vector<uint32_t>& out) {
        for (uint32_t a = g.offsets[from]; a < g.offsets[from + 1]; ++a)
            if (g.targets[a] == to) out.push_back(a);
    };
    std::vector<uint32_t> banned;
    while (result.size() < k) {
        const GraphPath& last = result.back();
        for (size_t i = 0; i + 1 < last.nodes.size(); ++i) {
            const uint32_t spur = last.nodes[i];
            // Ban the next arc of every accepted path that shares this root.
            banned.clear();
            for (const GraphPath& p : result) {
                if (p.nodes.size() > i + 1 &&
                    std::equal(p.nodes.begin(), p.nodes.begin() + static_cast<long>(i) + 1, last.nodes.begin())) {
                    arcBetween(p.nodes[i], p.nodes[i + 1], banned);
                }
            }
            for (uint32_t a : banned) bannedArc[a] = 1;
            for (size_t j = 0; j < i; ++j) bannedNode[last.nodes[j]] = 1;
            auto spurPath = aStar(spur, t, bannedNode, bannedArc);
            for (uint32_t a : banned) bannedArc[a] = 0;
            for (size_t j = 0; j < i; ++j) bannedNode[last.nodes[j]] = 0;
            if (!spurPath) continue;
            GraphPath total;
            total.nodes.assign(last.nodes.begin(), last.nodes.begin() + static_cast<long>(i));
            total.arcs.assign(last.arcs.begin(), last.arcs.begin() + static_cast<long>(i));
            total.weight = 0;
            for (uint32_t a : total.arcs) total.weight += g.weights[a];
            total.nodes.insert(total.nodes.end(), spurPath->nodes.begin(), spurPath->nodes.end());
            total.arcs.insert(total.arcs.end(), spurPath->arcs.begin(), spurPath->arcs.end());
            total.weight += spurPath->weight;
            bool known = false;
            for (const GraphPath& p : result) known = known || p.nodes == total.nodes;
            if (!known) candidates.insert(std::move(total));
        }
        if (candidates.empty()) break;
        result.push_back(*candidates.begin());
        candidates.erase(candidates.begin());
    }
    return result;
}

std::vector<GraphPath> PathSearch::boundedDepthFirst(uint32_t s, uint32_t t, double maxWeight, size_t maxPaths,
                                                     size_t maxExpansions) {
    std::vector<GraphPath> out;
    const SearchGraph& g = *m_graph;
    if (s >= g.nodeCount() || t >= g.nodeCount() || maxPaths == 0) return out;
    const std::vector<double>& h = distancesTo(t);
    if (h[s] > maxWeight) return out;
    std::vector<uint8_t> onPath(g.nodeCount(), 0);
    struct Frame {
        uint32_t node;
        uint32_t nextArc;
        double weight;
    };
    std::vector<Frame> stack{{s, g.offsets[s], 0}};
    std::vector<uint32_t> arcs;
    onPath[s] = 1;
    size_t expansions = 0;
    while (!stack.empty() && out.size() < maxPaths && expansions < maxExpansions) {
        Frame& f = stack.back();
        if (f.node == t) {
            GraphPath p;
            for (const Frame& fr : stack) p.nodes.push_back(fr.node);
            p.arcs = arcs;
            p.weight = f.weight;
            out.push_back(std::move(p));
            onPath[f.node] = 0;
            stack.pop_back();
            if (!arcs.empty()) arcs.pop_back();
            continue;
        }
        if (f.nextArc >= g.offsets[f.node + 1]) {
            onPath[f.node] = 0;
            stack.pop_back();
            if (!arcs.empty()) arcs.pop_back();
            continue;
        }
        const uint32_t a = f.nextArc++;
        const uint32_t u = g.targets[a];
        const double w = f.weight + g.weights[a];
        if (onPath[u] || w + h[u] > maxWeight) continue;
        ++expansions;
        onPath[u] = 1;
        arcs.push_back(a);
        stack.push_back({u, g.offsets[u], w});
    }
    std::sort(out.begin(), out.end(), [](const GraphPath& a, const GraphPath& b) { return a.weight < b.weight; });
    return out;
}

} // namespace host
