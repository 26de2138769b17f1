#include "route/constraints.h"

#include "core/parse.h"

#include <glm/common.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <limits>
#include <queue>

namespace host {

namespace {

constexpr double PI = 3.14159265358979323846;

std::string metres(double v) {
    return formatMetres(v);
}

using Mask = uint32_t; // one bit per Constraint

Mask bit(Constraint c) {
    return Mask(1) << static_cast<int>(c);
}

Mask violationMask(const AbilityProfile& profile, const NavGraph& graph, uint32_t e, uint32_t from) {
    Mask m = 0;
    for (const EdgeViolation& v : edgeViolations(profile, graph, e, from)) m |= bit(v.kind);
    return m;
}

/// Where an obstacle of this kind on edge e is (local): the barrier the graph found there where it found one (the
/// highest threshold, a narrow passage), else the centre of the edge's narrower end for a width, else the edge's
/// middle.
glm::dvec3 obstaclePlace(const NavGraph& g, uint32_t e, Constraint kind) {
    const NavEdge& edge = g.edges[e];
    const BarrierKind want = kind == Constraint::Width       ? BarrierKind::NarrowPassage
                             : kind == Constraint::Slope     ? BarrierKind::SteepSlope
                             : kind == Constraint::Threshold ? BarrierKind::SmallBarrier
                                                             : BarrierKind::HighStep;
    int best = -1;
    for (uint32_t b : edge.barriers) {
        if (g.barriers[b].kind != want) continue;
        if (best < 0 || (want == BarrierKind::NarrowPassage ? g.barriers[b].value < g.barriers[size_t(best)].value
                                                            : g.barriers[b].value > g.barriers[size_t(best)].value))
            best = static_cast<int>(b);
    }
    if (best >= 0) return glm::dvec3(g.barriers[size_t(best)].position);
    const NavNode& a = g.nodes[edge.a];
    const NavNode& b = g.nodes[edge.b];
    if (kind == Constraint::Width) return glm::dvec3(a.radius <= b.radius ? a.position : b.position);
    return 0.5 * (glm::dvec3(a.position) + glm::dvec3(b.position));
}

/// "x,y,z" in world metres to the centimetre (no "-0.00").
std::string place(const glm::dvec3& p) {
    glm::dvec3 r = glm::round(p * 100.0) / 100.0;
    for (int i = 0; i < 3; ++i) r[i] = r[i] == 0 ? 0.0 : r[i];
    return formatVec3(r, 2);
}

/// Nodes reachable from s over the arcs whose violations all lie in `relaxed` (maskFrom[2e] leaving e.a,
/// maskFrom[2e + 1] leaving e.b); whether t is among them.
bool reaches(const NavGraph& g, const std::vector<Mask>& maskFrom, Mask relaxed, uint32_t s, uint32_t t,
             std::vector<uint8_t>& seen, std::vector<uint32_t>& stack) {
    std::fill(seen.begin(), seen.end(), 0);
    stack.assign(1, s);
    seen[s] = 1;
    while (!stack.empty()) {
        const uint32_t v = stack.back();
        stack.pop_back();
        if (v == t) return true;
        for (uint32_t k = g.adjStart[v]; k < g.adjStart[v + 1]; ++k) {
            const uint32_t e = g.adjEdges[k];
            const uint32_t u = g.other(e, v);
            if (seen[u] || (maskFrom[2 * e + (g.edges[e].a == v ? 0 : 1)] & ~relaxed)) continue;
            seen[u] = 1;
            stack.push_back(u);
        }
    }
    return false;
}

/// The shortest way (horizontal length) from s to t over the arcs whose violations lie in `relaxed`, as
/// (from node, edge) steps; empty when there is none.
std::vector<std::pair<uint32_t, uint32_t>> shortestWay(const NavGraph& g, const std::vector<Mask>& maskFrom,
                                                       Mask relaxed, uint32_t s, uint32_t t) {
    const double INF = std::numeric_limits<double>::infinity();
    std::vector<double> dist(g.nodes.size(), INF);
    std::vector<uint32_t> via(g.nodes.size(), UINT32_MAX);
    using Item = std::pair<double, uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
    dist[s] = 0;
    open.push({0, s});
    while (!open.empty()) {
        auto [d, v] = open.top();
        open.pop();
        if (d > dist[v]) continue;
        if (v == t) break;
        for (uint32_t k = g.adjStart[v]; k < g.adjStart[v + 1]; ++k) {
            const uint32_t e = g.adjEdges[k];
            if (maskFrom[2 * e + (g.edges[e].a == v ? 0 : 1)] & ~relaxed) continue;
            const uint32_t u = g.other(e, v);
            const glm::vec3 dp = g.nodes[u].position - g.nodes[v].position;
            const double nd = d + std::max(1e-4, std::sqrt(double(dp.x * dp.x + dp.y * dp.y)));
            if (nd < dist[u]) {
                dist[u] = nd;
                via[u] = e;
                open.push({nd, u});
            }
        }
    }
    std::vector<std::pair<uint32_t, uint32_t>> way;
    if (dist[t] == INF) return way;
    for (uint32_t v = t; v != s;) {
        const uint32_t e = via[v];
        const uint32_t from = g.other(e, v);
        way.push_back({from, e});
        v = from;
    }
    std::reverse(way.begin(), way.end());
    return way;
}

/// The obstacles on a way: consecutive edges that break the same limit are one obstacle, named by its worst value
/// and where that is. In the order they are met.
std::vector<std::string> obstaclesOn(const NavGraph& g, const AbilityProfile& profile,
                                     const std::vector<std::pair<uint32_t, uint32_t>>& way) {
    struct Run {
        EdgeViolation worst;
        uint32_t edge = 0;
        size_t first = 0, last = 0;
    };
    std::vector<Run> runs;
    std::vector<int> open(CONSTRAINT_COUNT, -1); // per kind, the run that the previous edge extended
    for (size_t i = 0; i < way.size(); ++i) {
        std::vector<int> next(CONSTRAINT_COUNT, -1);
        for (const EdgeViolation& v : edgeViolations(profile, g, way[i].second, way[i].first)) {
            const int k = static_cast<int>(v.kind);
            int r = open[static_cast<size_t>(k)];
            if (r < 0) {
                runs.push_back({v, way[i].second, i, i});
                r = static_cast<int>(runs.size()) - 1;
            }
            Run& run = runs[static_cast<size_t>(r)];
            run.last = i;
            // Worst: the narrowest passage, the highest step or threshold, the steepest slope.
            const bool worse = v.kind == Constraint::Width ? v.value < run.worst.value : v.value > run.worst.value;
            if (worse) {
                run.worst = v;
                run.edge = way[i].second;
            }
            next[static_cast<size_t>(k)] = r;
        }
        open = next;
    }
    std::vector<std::string> out;
    for (const Run& r : runs) {
        const std::string what = describe(r.worst);
        // One "needs stairs" for a whole staircase is enough, wherever it is.
        if (r.worst.kind == Constraint::Stairs) {
            if (std::find(out.begin(), out.end(), what) == out.end()) out.push_back(what);
            continue;
        }
        out.push_back(what + " at (" + place(g.origin + obstaclePlace(g, r.edge, r.worst.kind)) + ")");
    }
    return out;
}

} // namespace

std::string describe(const EdgeViolation& v) {
    switch (v.kind) {
    case Constraint::Stairs:
        return "needs stairs, profile forbids them";
    case Constraint::Width:
        return "passage " + metres(v.value) + " is narrower than " + metres(v.limit);
    case Constraint::Threshold:
        return "threshold " + metres(v.value) + " is higher than " + metres(v.limit);
    case Constraint::StepUp:
        return "step up " + metres(v.value) + " is higher than " + metres(v.limit);
    case Constraint::StepDown:
        return "step down " + metres(v.value) + " is deeper than " + metres(v.limit);
    case Constraint::Slope: {
        char buf[96];
        std::snprintf(buf, sizeof buf, "slope %.1f deg is steeper than %.1f deg", v.value, v.limit);
        return buf;
    }
    }
    return "unknown limit";
}

double edgePassageWidth(const NavGraph& graph, uint32_t e) {
    const NavEdge& edge = graph.edges[e];
    const NavNode& a = graph.nodes[edge.a];
    const NavNode& b = graph.nodes[edge.b];
    const double d =
        std::hypot(static_cast<double>(a.position.x - b.position.x), static_cast<double>(a.position.y - b.position.y));
    const double ra = a.radius, rb = b.radius;
    double half = 0;
    if (d < 1e-9)
        half = std::min(ra, rb);
    else if (d < ra + rb) {
        // Distance from a's centre to the chord of the two circles, then the half-chord.
        const double x = (d * d + ra * ra - rb * rb) / (2 * d);
        half = std::sqrt(std::max(0.0, ra * ra - x * x));
        if (x < 0 || x > d) half = std::min(ra, rb); // one circle holds the other's centre: the smaller disc fits
    }
    return 2.0 * std::max(static_cast<double>(edge.minClearance), half);
}

double edgeBarrierHeight(const NavGraph& graph, uint32_t e) {
    const NavEdge& edge = graph.edges[e];
    if (edge.isStair) return -1;
    double barrier = -1;
    for (uint32_t b : edge.barriers)
        if (graph.barriers[b].kind == BarrierKind::SmallBarrier)
            barrier = std::max(barrier, static_cast<double>(graph.barriers[b].value));
    return barrier;
}

double edgeStep(const NavGraph& graph, uint32_t e, uint32_t from, bool up) {
    const double barrier = edgeBarrierHeight(graph, e);
    if (barrier >= 0) return barrier;
    const NavEdge& edge = graph.edges[e];
    return up ? edge.stepUpFrom(from) : edge.stepDownFrom(from);
}

std::vector<EdgeViolation> edgeViolations(const AbilityProfile& profile, const NavGraph& graph, uint32_t e,
                                          uint32_t from) {
    std::vector<EdgeViolation> out;
    const NavEdge& edge = graph.edges[e];
    if (edge.isStair && !profile.mayUseStairs) out.push_back({Constraint::Stairs, 0, 0});
    const double width = edgePassageWidth(graph, e);
    if (width + 1e-3 < profile.minPassageWidth) out.push_back({Constraint::Width, width, profile.minPassageWidth});
    const double barrier = edgeBarrierHeight(graph, e);
    if (barrier >= 0) {
        // A threshold is climbed and then stepped down from: both limits apply, the lower binds.
        const double limit = std::min(profile.maxStepUp, profile.maxStepDown);
        if (barrier > limit + 0.005) out.push_back({Constraint::Threshold, barrier, limit});
    } else {
        const double up = edge.stepUpFrom(from), down = edge.stepDownFrom(from);
        if (up > profile.maxStepUp + 0.005) out.push_back({Constraint::StepUp, up, profile.maxStepUp});
        if (down > profile.maxStepDown + 0.005) out.push_back({Constraint::StepDown, down, profile.maxStepDown});
    }
    // A stair's inclination is the stairs' business (mayUseStairs), not a ramp slope.
    const double slopeDeg = static_cast<double>(edge.slope) * 180.0 / PI;
    if (!edge.isStair && slopeDeg > profile.maxSlopeDeg + 0.5)
        out.push_back({Constraint::Slope, slopeDeg, profile.maxSlopeDeg});
    return out;
}

bool profileAllowsEdge(const AbilityProfile& profile, const NavGraph& graph, uint32_t e, uint32_t from,
                       std::string* why) {
    const std::vector<EdgeViolation> v = edgeViolations(profile, graph, e, from);
    if (why) {
        why->clear();
        for (size_t i = 0; i < v.size(); ++i) *why += (i ? " and " : "") + describe(v[i]);
    }
    return v.empty();
}

std::string explainUnreachable(const NavGraph& graph, const AbilityProfile& profile, uint32_t s, uint32_t t) {
    if (s >= graph.nodes.size() || t >= graph.nodes.size() || graph.adjStart.size() != graph.nodes.size() + 1)
        return "";
    // 1. What each arc breaks, and which limits break anything at all.
    std::vector<Mask> maskFrom(2 * graph.edges.size());
    Mask present = 0;
    for (uint32_t e = 0; e < graph.edges.size(); ++e) {
        maskFrom[2 * e] = violationMask(profile, graph, e, graph.edges[e].a);
        maskFrom[2 * e + 1] = violationMask(profile, graph, e, graph.edges[e].b);
        present |= maskFrom[2 * e] | maskFrom[2 * e + 1];
    }
    // 2. The inclusion-minimal sets of limits whose relaxation opens a way, smallest first.
    std::vector<Mask> subsets;
    for (Mask m = present;; m = (m - 1) & present) {
        if (m) subsets.push_back(m);
        if (!m) break;
    }
    std::stable_sort(subsets.begin(), subsets.end(), [](Mask a, Mask b) {
        return std::popcount(a) != std::popcount(b) ? std::popcount(a) < std::popcount(b) : a < b;
    });
    std::vector<uint8_t> seen(graph.nodes.size());
    std::vector<uint32_t> stack;
    if (reaches(graph, maskFrom, 0, s, t, seen, stack)) return "";
    std::vector<Mask> binding;
    for (Mask m : subsets) {
        bool superset = false;
        for (Mask b : binding) superset = superset || (m & b) == b;
        if (superset) continue;
        if (reaches(graph, maskFrom, m, s, t, seen, stack)) binding.push_back(m);
    }
    // 3. Each set with the obstacles on the shortest way it opens.
    constexpr size_t MAX_WAYS = 3;
    std::string out;
    for (size_t i = 0; i < binding.size() && i < MAX_WAYS; ++i) {
        const std::vector<std::string> obstacles =
            obstaclesOn(graph, profile, shortestWay(graph, maskFrom, binding[i], s, t));
        std::string way;
        for (size_t k = 0; k < obstacles.size(); ++k) way += (k ? " and " : "") + obstacles[k];
        if (way.empty()) continue;
        out += (out.empty() ? "" : "; ") + way;
    }
    if (binding.size() > MAX_WAYS)
        out += "; and " + std::to_string(binding.size() - MAX_WAYS) + " more ways, each blocked";
    return out;
}

} // namespace host
