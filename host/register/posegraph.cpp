// The pose graph of the registration (register.h): every candidate relative pose of every pair, one chosen per edge
// so that the loops close, then the poses adjusted by least squares over the chosen edges.
#include "register/linalg.h"
#include "register/register.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace host {

namespace {

/// A pose in the levelled frame: a turn about +Z and a shift (gravity is the levelling's).
struct Yaw4 {
    double yaw = 0;
    glm::dvec3 t{0.0};
};

glm::dmat4 toMatrix(const Yaw4& p) {
    const double c = std::cos(p.yaw), s = std::sin(p.yaw);
    glm::dmat3 r(1.0);
    r[0][0] = c, r[0][1] = s, r[1][0] = -s, r[1][1] = c;
    return reg::rigid(r, p.t);
}

double wrap(double a) {
    return std::remainder(a, 2 * M_PI);
}

/// How far `a` and `b` disagree: their turn (degrees) and the distance (metres) at which they put `pivot`.
struct Gap {
    double shift = 0, angleDeg = 0;
};

Gap gap(const glm::dmat4& a, const glm::dmat4& b, const glm::dvec3& pivot) {
    return {glm::length(reg::apply(a, pivot) - reg::apply(b, pivot)),
            reg::rotationAngleDeg(glm::dmat3(glm::inverse(a) * b))};
}

bool agrees(const PoseGraphConfig& cfg, const Gap& g) {
    return g.shift <= cfg.loopShift && g.angleDeg <= cfg.loopAngleDeg;
}

/// Dense symmetric solve (Gaussian elimination with partial pivoting); false when singular.
bool solveDense(std::vector<double> a, std::vector<double>& b, size_t n) {
    for (size_t c = 0; c < n; ++c) {
        size_t p = c;
        for (size_t r = c + 1; r < n; ++r)
            if (std::abs(a[r * n + c]) > std::abs(a[p * n + c])) p = r;
        if (std::abs(a[p * n + c]) < 1e-12) return false;
        if (p != c) {
            for (size_t k = 0; k < n; ++k) std::swap(a[c * n + k], a[p * n + k]);
            std::swap(b[c], b[p]);
        }
        for (size_t r = c + 1; r < n; ++r) {
            const double f = a[r * n + c] / a[c * n + c];
            if (f == 0) continue;
            for (size_t k = c; k < n; ++k) a[r * n + k] -= f * a[c * n + k];
            b[r] -= f * b[c];
        }
    }
    for (size_t c = n; c-- > 0;) {
        for (size_t k = c + 1; k < n; ++k) b[c] -= a[c * n + k] * b[k];
        b[c] /= a[c * n + c];
    }
    return true;
}

} // namespace

glm::dmat4 yawOnly(const glm::dmat4& m, const glm::dvec3& pivot) {
    Yaw4 p;
    p.yaw = std::atan2(m[0][1], m[0][0]);
    const glm::dmat4 r = toMatrix(p);
    p.t = reg::apply(m, pivot) - glm::dvec3(r * glm::dvec4(pivot, 0.0));
    return toMatrix(p);
}

namespace {

/// 1. Each candidate's support: the triangles a–k–b whose other two edges hold candidates that compose to it.
void candidateSupport(const PoseGraphConfig& cfg, const std::vector<glm::dvec3>& pivots,
                      const std::vector<PoseGraphEdge>& edges, PoseGraphSolution& out) {
    const size_t n = pivots.size();
    std::vector<std::vector<std::pair<size_t, bool>>> at(n); // per node: (edge, node is the edge's a)
    for (size_t e = 0; e < edges.size(); ++e) {
        at[edges[e].a].push_back({e, true});
        at[edges[e].b].push_back({e, false});
    }
    auto relative = [&](size_t e, size_t c, bool fromA) { // the pose of the far node in the near node's frame
        const glm::dmat4& m = edges[e].candidates[c].relative;
        return fromA ? m : glm::inverse(m);
    };
    auto other = [&](size_t e, bool isA) { return isA ? edges[e].b : edges[e].a; };
    for (size_t e = 0; e < edges.size(); ++e) {
        const auto& edge = edges[e];
        out.support[e].assign(edge.candidates.size(), 0);
        for (const auto& [ea, aIsA] : at[edge.a]) {
            if (ea == e) continue;
            const size_t k = other(ea, aIsA);
            for (const auto& [eb, kIsA] : at[k]) {
                if (eb == e || eb == ea || other(eb, kIsA) != edge.b) continue;
                for (size_t c = 0; c < edge.candidates.size(); ++c) {
                    bool found = false;
                    for (size_t ca = 0; ca < edges[ea].candidates.size() && !found; ++ca)
                        for (size_t cb = 0; cb < edges[eb].candidates.size() && !found; ++cb)
                            found = agrees(cfg, gap(relative(ea, ca, aIsA) * relative(eb, cb, kIsA),
                                                    edge.candidates[c].relative, pivots[edge.b]));
                    out.support[e][c] += found;
                }
            }
        }
    }
}

/// 2. Kruskal on the candidates, best supported first: one joining two groups of nodes is taken (the second group
/// moved onto the first), one within a group only where it agrees with the poses there (else its edge's next
/// candidate may). An edge with no agreeing candidate is left out. Sets out.chosen, out.posed and out.poses.
void chooseCandidates(const PoseGraphConfig& cfg, const std::vector<glm::dvec3>& pivots,
                      const std::vector<PoseGraphEdge>& edges, PoseGraphSolution& out) {
    const size_t n = pivots.size();
    struct Item {
        size_t edge, cand, support;
        double score;
    };
    std::vector<Item> items;
    for (size_t e = 0; e < edges.size(); ++e)
        for (size_t c = 0; c < edges[e].candidates.size(); ++c)
            items.push_back({e, c, out.support[e][c], edges[e].candidates[c].score});
    std::stable_sort(items.begin(), items.end(), [](const Item& x, const Item& y) {
        return x.support != y.support ? x.support > y.support : x.score > y.score;
    });
    std::vector<size_t> group(n);
    std::iota(group.begin(), group.end(), size_t(0));
    std::vector<glm::dmat4> pose(n, glm::dmat4(1.0));
    for (const auto& it : items) {
        if (out.chosen[it.edge] >= 0) continue;
        const auto& edge = edges[it.edge];
        const glm::dmat4& rel = edge.candidates[it.cand].relative;
        if (group[edge.a] == group[edge.b]) {
            if (!agrees(cfg, gap(pose[edge.a] * rel, pose[edge.b], pivots[edge.b]))) continue;
        } else {
            const glm::dmat4 move = pose[edge.a] * rel * glm::inverse(pose[edge.b]);
            const size_t from = group[edge.b], into = group[edge.a];
            for (size_t k = 0; k < n; ++k)
                if (group[k] == from) pose[k] = move * pose[k], group[k] = into;
        }
        out.chosen[it.edge] = int(it.cand);
    }
    const glm::dmat4 gauge = glm::inverse(pose[0]);
    for (size_t k = 0; k < n; ++k) {
        out.posed[k] = group[k] == group[0];
        if (out.posed[k]) out.poses[k] = yawOnly(gauge * pose[k], pivots[k]);
    }
}

/// 3. Gauss-Newton on (yaw, x, y, z) of every posed node but node 0 over the chosen edges: each edge's residual is the
/// distance at which the two ends put the far node's pivot, and the turn between them (weighted by cfg.angleWeight
/// metres per radian).
void adjustPoses(const PoseGraphConfig& cfg, const std::vector<glm::dvec3>& pivots,
                 const std::vector<PoseGraphEdge>& edges, PoseGraphSolution& out) {
    const size_t n = pivots.size();
    std::vector<size_t> index(n, SIZE_MAX);
    size_t unknowns = 0;
    for (size_t k = 1; k < n; ++k)
        if (out.posed[k]) index[k] = unknowns++;
    std::vector<Yaw4> x(n);
    for (size_t k = 0; k < n; ++k) {
        x[k].yaw = std::atan2(out.poses[k][0][1], out.poses[k][0][0]);
        x[k].t = glm::dvec3(out.poses[k][3]);
    }
    auto residual = [&](size_t e, const Yaw4& pa, const Yaw4& pb, double r[4]) {
        const auto& edge = edges[e];
        const glm::dmat4& rel = edge.candidates[size_t(out.chosen[e])].relative;
        const glm::dvec3 p = pivots[edge.b];
        const glm::dvec3 d = reg::apply(toMatrix(pa) * rel, p) - reg::apply(toMatrix(pb), p);
        r[0] = d.x, r[1] = d.y, r[2] = d.z;
        r[3] = cfg.angleWeight * wrap(pa.yaw + std::atan2(rel[0][1], rel[0][0]) - pb.yaw);
    };
    const size_t m = 4 * unknowns;
    for (int iter = 0; iter < cfg.iterations && m > 0; ++iter) {
        std::vector<double> h(m * m, 0.0), g(m, 0.0);
        for (size_t e = 0; e < edges.size(); ++e) {
            if (out.chosen[e] < 0 || !out.posed[edges[e].a]) continue;
            const size_t ends[2] = {edges[e].a, edges[e].b};
            double r0[4];
            residual(e, x[ends[0]], x[ends[1]], r0);
            double jac[4][8] = {};
            for (int side = 0; side < 2; ++side) {
                for (int q = 0; q < 4; ++q) {
                    Yaw4 pa = x[ends[0]], pb = x[ends[1]];
                    Yaw4& v = side == 0 ? pa : pb;
                    const double step = 1e-6;
                    if (q == 0)
                        v.yaw += step;
                    else
                        v.t[q - 1] += step;
                    double r1[4];
                    residual(e, pa, pb, r1);
                    for (int k = 0; k < 4; ++k) jac[k][side * 4 + q] = (r1[k] - r0[k]) / step;
                }
            }
            for (int u = 0; u < 8; ++u) {
                const size_t iu = index[ends[u / 4]];
                if (iu == SIZE_MAX) continue;
                const size_t ru = 4 * iu + size_t(u % 4);
                for (int k = 0; k < 4; ++k) g[ru] -= jac[k][u] * r0[k];
                for (int v = 0; v < 8; ++v) {
                    const size_t iv = index[ends[v / 4]];
                    if (iv == SIZE_MAX) continue;
                    const size_t rv = 4 * iv + size_t(v % 4);
                    for (int k = 0; k < 4; ++k) h[ru * m + rv] += jac[k][u] * jac[k][v];
                }
            }
        }
        for (size_t k = 0; k < m; ++k) h[k * m + k] += 1e-9; // a node held by one edge only stays solvable
        if (!solveDense(h, g, m)) break;
        double biggest = 0;
        for (size_t k = 1; k < n; ++k) {
            if (index[k] == SIZE_MAX) continue;
            const double* s = &g[4 * index[k]];
            x[k].yaw += s[0];
            x[k].t += glm::dvec3(s[1], s[2], s[3]);
            biggest = std::max({biggest, std::abs(s[0]), std::abs(s[1]), std::abs(s[2]), std::abs(s[3])});
        }
        if (biggest < 1e-9) break;
    }
    for (size_t k = 0; k < n; ++k)
        if (out.posed[k]) out.poses[k] = toMatrix(x[k]);
}

} // namespace

PoseGraphSolution solvePoseGraph(const PoseGraphConfig& cfg, const std::vector<glm::dvec3>& pivots,
                                 const std::vector<PoseGraphEdge>& edges) {
    const size_t n = pivots.size();
    PoseGraphSolution out;
    out.poses.assign(n, glm::dmat4(1.0));
    out.posed.assign(n, false);
    out.chosen.assign(edges.size(), -1);
    out.support.resize(edges.size());
    if (n == 0) return out;
    candidateSupport(cfg, pivots, edges, out);
    chooseCandidates(cfg, pivots, edges, out);
    adjustPoses(cfg, pivots, edges, out);
    // 4. What is left on the chosen edges after the adjustment: the loops' disagreement spread over them.
    for (size_t e = 0; e < edges.size(); ++e) {
        if (out.chosen[e] < 0 || !out.posed[edges[e].a]) continue;
        const auto& edge = edges[e];
        const Gap g =
            gap(out.poses[edge.a] * edge.candidates[size_t(out.chosen[e])].relative, out.poses[edge.b], pivots[edge.b]);
        out.worstEdgeShift = std::max(out.worstEdgeShift, g.shift);
        out.worstEdgeAngleDeg = std::max(out.worstEdgeAngleDeg, g.angleDeg);
    }
    return out;
}

} // namespace host
