// The agreement of all the scans at once, for scans whose poses are approximately known (register.h
// RegisterConfig::approximatePoses): the yaws agreed on the walls' directions, the heights on the floors' own planes,
// then every shift solved as one least-squares system over the sweeps (jointScans, working.h).
#include "register/working.h"

#include "core/context.h"
#include "register/linalg.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <unordered_map>
#include <utility>

namespace host::register_detail {

namespace {

constexpr int AZIMUTH_BINS = 720; ///< 0.5° bins of the wall azimuths (oriented, over 360°)

/// The oriented azimuths of a scan's wall normals under `m`, smoothed over three bins.
std::vector<double> azimuthHistogram(const ScanSample& s, const glm::dmat4& m) {
    const glm::dmat3 r(m);
    std::vector<double> h(AZIMUTH_BINS, 0.0);
    for (const auto& n0 : s.normals) {
        const glm::dvec3 n = r * glm::dvec3(n0);
        if (std::fabs(n.z) >= 0.3) continue;
        double a = std::atan2(n.y, n.x);
        if (a < 0) a += 2 * M_PI;
        h[size_t(std::min(AZIMUTH_BINS - 1, int(a / (2 * M_PI) * AZIMUTH_BINS)))] += 1;
    }
    std::vector<double> out(h.size());
    for (int b = 0; b < AZIMUTH_BINS; ++b)
        out[size_t(b)] = 0.5 * h[size_t(b)] +
                         0.25 * (h[size_t((b + 1) % AZIMUTH_BINS)] + h[size_t((b + AZIMUTH_BINS - 1) % AZIMUTH_BINS)]);
    return out;
}

/// A turn by `yaw` (radians) about +Z through `pivot`.
glm::dmat4 yawAbout(double yaw, const glm::dvec3& pivot) {
    const glm::dmat3 r(std::cos(yaw), std::sin(yaw), 0, -std::sin(yaw), std::cos(yaw), 0, 0, 0, 1);
    return reg::rigid(r, pivot - r * pivot);
}

/// 2a. With approximate poses: the scans' yaws made to agree. Each scan's wall azimuths are correlated with the
/// others' (their sum) within twice placementYawDeg and the scan turned about its centroid to the peak; three rounds,
/// then the mean turn is taken out, so the common frame keeps the yaw the placements as given share.
void agreeYaws(const RegisterConfig& cfg, std::vector<Working>& work, const std::vector<size_t>& live) {
    const double bin = 2 * M_PI / AZIMUTH_BINS;
    const int reach = int(std::ceil(2 * cfg.placementYawDeg * M_PI / 180 / bin));
    std::vector<double> turned(work.size(), 0.0);
    for (int round = 0; round < 3; ++round) {
        std::vector<std::vector<double>> h(work.size());
        std::vector<double> sum(AZIMUTH_BINS, 0.0);
        for (size_t i : live) {
            h[i] = azimuthHistogram(work[i].sample, work[i].current);
            for (int b = 0; b < AZIMUTH_BINS; ++b) sum[size_t(b)] += h[i][size_t(b)];
        }
        for (size_t i : live) {
            std::vector<double> score(size_t(2 * reach + 1), 0.0);
            for (int sft = -reach; sft <= reach; ++sft) {
                double c = 0;
                for (int b = 0; b < AZIMUTH_BINS; ++b) {
                    const size_t k = size_t((b + sft + AZIMUTH_BINS) % AZIMUTH_BINS);
                    c += h[i][size_t(b)] * (sum[k] - h[i][k]);
                }
                score[size_t(sft + reach)] = c;
            }
            const size_t best = size_t(std::max_element(score.begin(), score.end()) - score.begin());
            double off = double(best) - reach;
            if (best > 0 && best + 1 < score.size()) {
                const double l = score[best - 1], c = score[best], r = score[best + 1], d = l - 2 * c + r;
                if (d < 0) off += std::clamp(0.5 * (l - r) / d, -0.5, 0.5);
            }
            const double yaw = off * bin;
            const glm::dvec3 pivot = reg::apply(work[i].current, work[i].sample.centroid);
            work[i].current = yawAbout(yaw, pivot) * work[i].current;
            turned[i] += yaw;
        }
    }
    double mean = 0;
    for (size_t i : live) mean += turned[i];
    mean /= double(live.size());
    for (size_t i : live)
        work[i].current = yawAbout(-mean, reg::apply(work[i].current, work[i].sample.centroid)) * work[i].current;
}

/// 2b. With approximate poses: the scans' heights made to agree on their floors' own planes. Per pair of scans whose
/// plans meet, the histogram (bins of coarse.heightBin) of the height differences of their horizontal samples
/// (|n.z| ≥ coarse.floorMinNz) facing the same way within one plan cell of HEIGHT_PAIR_CELL, over the pair's reach
/// (each placement is off by at most placementShift in height, so the pair by twice that); its peak, refined, is the
/// pair's height difference, weighted by the peak's support. Then every scan's height at once in the least squares
/// over the pairs (the mean held at 0), a pair whose difference the others contradict by more than HEIGHT_OUTLIER
/// dropped and the heights solved again. A nearest-neighbour ICP at a 2 m reach cannot do this: its pairs land on
/// tabletops and stair treads as readily as on the floor, and at 600 k points on the office it moved half the
/// stations a storey down and the other half up.
constexpr double HEIGHT_PAIR_CELL = 1.0;  ///< metres: plan cells in which two scans' floor samples pair
constexpr double HEIGHT_OUTLIER = 0.1;    ///< metres: a pair's difference that the solved heights miss by more
constexpr size_t HEIGHT_MIN_SUPPORT = 20; ///< paired samples at a pair's peak, at least
constexpr long HEIGHT_DISTINCT_BINS = 5;  ///< a second peak this many bins or more from the first is another height
/// A pair whose second peak holds this much of the first's support or more is ambiguous: the peaks tie. Tuned on the
/// office: room C and the corridor at 300 k points tie at 1.0 (a wrong height either way); stations 9 and 11 at 600 k,
/// seed 21, peak at 0.62 and their first peak is right (left out, the mezzanine went 68 mm off in height).
constexpr double HEIGHT_AMBIGUOUS = 0.8;

void agreeHeights(const RegisterConfig& cfg, std::vector<Working>& work, const std::vector<size_t>& live, bool debug) {
    const size_t m = live.size();
    const double bin = cfg.coarse.heightBin, reach = 2 * cfg.placementShift;
    const long half = long(std::ceil(reach / bin));
    auto key = [](const glm::dvec3& p, bool up) {
        const int64_t x = int64_t(std::floor(p.x / HEIGHT_PAIR_CELL)), y = int64_t(std::floor(p.y / HEIGHT_PAIR_CELL));
        return (uint64_t(x) << 32 ^ uint64_t(uint32_t(y))) * 2 + uint64_t(up);
    };
    // Per scan: its horizontal samples in the working frame, and the heights in each (cell, facing).
    std::vector<std::vector<std::pair<glm::dvec3, bool>>> flat(m);
    // A cell's heights as (height bin, samples) runs: a floor is one or two bins, so a pair costs its samples alone.
    std::vector<std::unordered_map<uint64_t, std::vector<std::pair<long, double>>>> cells(m);
    std::vector<glm::dvec2> lo(m, glm::dvec2(std::numeric_limits<double>::max())), hi(m, -lo[0]);
    for (size_t a = 0; a < m; ++a) {
        const Working& w = work[live[a]];
        const glm::dmat3 rot(w.current);
        for (size_t i = 0; i < w.sample.points.size(); ++i) {
            const glm::dvec3 n = rot * glm::dvec3(w.sample.normals[i]);
            if (std::fabs(n.z) < cfg.coarse.floorMinNz) continue;
            const glm::dvec3 q = reg::apply(w.current, w.sample.points[i]);
            flat[a].push_back({q, n.z > 0});
            cells[a][key(q, n.z > 0)].push_back({std::lround(q.z / bin), 1.0});
            lo[a] = glm::min(lo[a], glm::dvec2(q)), hi[a] = glm::max(hi[a], glm::dvec2(q));
        }
        for (auto& [k, runs] : cells[a]) {
            std::sort(runs.begin(), runs.end());
            size_t out = 0;
            for (size_t i = 0; i < runs.size(); ++i) {
                if (out > 0 && runs[out - 1].first == runs[i].first)
                    runs[out - 1].second += 1;
                else
                    runs[out++] = runs[i];
            }
            runs.resize(out);
        }
    }
    struct Pair {
        size_t a, b;
        double d, weight; ///< scan a is to rise by d against scan b
        bool kept = true;
    };
    std::vector<std::vector<Pair>> found(m);
    tbb::parallel_for(size_t(0), m, [&](size_t a) {
        for (size_t b = a + 1; b < m; ++b) {
            if (glm::any(glm::greaterThan(lo[a], hi[b] + reach)) || glm::any(glm::greaterThan(lo[b], hi[a] + reach)))
                continue;
            std::vector<double> hist(size_t(2 * half + 1), 0.0);
            for (const auto& [q, up] : flat[a]) {
                auto it = cells[b].find(key(q, up));
                if (it == cells[b].end()) continue;
                // Per sample of a, its cell's heights in b count once together: a cell with many samples of b does
                // not outweigh the others.
                double total = 0;
                for (const auto& run : it->second) total += run.second;
                for (const auto& [zb, count] : it->second) {
                    const long k = std::lround(double(zb) - q.z / bin);
                    if (k >= -half && k <= half) hist[size_t(k + half)] += count / total;
                }
            }
            // The support is the samples of a at the peak (its bin and the two beside).
            const size_t best = size_t(std::max_element(hist.begin(), hist.end()) - hist.begin());
            if (best == 0 || best + 1 >= hist.size()) continue;
            const double l = hist[best - 1], c = hist[best], r = hist[best + 1], support = l + c + r;
            if (support < double(HEIGHT_MIN_SUPPORT)) continue;
            // A pair whose histogram has a second peak of like support at another height says nothing about its
            // height: at 300 k points room C and the corridor meet only in cells across the wall with the window,
            // where one station's floor pairs with the other's sill and lintel (peaks at −1.00 and +0.98 m, none at
            // 0); the pairs there form a tree, so no loop could drop it, and it split the office by 1 m.
            double second = 0;
            for (size_t k = 1; k + 1 < hist.size(); ++k)
                if (std::labs(long(k) - long(best)) >= HEIGHT_DISTINCT_BINS)
                    second = std::max(second, hist[k - 1] + hist[k] + hist[k + 1]);
            if (second >= HEIGHT_AMBIGUOUS * support) {
                if (debug)
                    std::fprintf(stderr, "  heights: pair %s-%s ambiguous (peaks of %.0f and %.0f samples)\n",
                                 work[live[a]].sample.source.c_str(), work[live[b]].sample.source.c_str(), support,
                                 second);
                continue;
            }
            const double dd = l - 2 * c + r, off = dd < 0 ? std::clamp(0.5 * (l - r) / dd, -0.5, 0.5) : 0.0;
            found[a].push_back({a, b, (double(best) - double(half) + off) * bin, support});
        }
    });
    std::vector<Pair> pairs;
    for (auto& f : found) pairs.insert(pairs.end(), f.begin(), f.end());
    if (pairs.empty()) return;
    std::vector<double> x(m, 0.0);
    for (int round = 0; round < 4; ++round) {
        // Σ w (x_a − x_b − d)², the mean of x held at 0 (a stiff penalty), a tiny ridge for a scan with no pair.
        std::vector<double> h(m * m, 0.0), g(m, 0.0);
        double scale = 0;
        for (const auto& p : pairs) {
            if (!p.kept) continue;
            h[p.a * m + p.a] += p.weight, h[p.b * m + p.b] += p.weight;
            h[p.a * m + p.b] -= p.weight, h[p.b * m + p.a] -= p.weight;
            g[p.a] += p.weight * p.d, g[p.b] -= p.weight * p.d;
            scale = std::max({scale, h[p.a * m + p.a], h[p.b * m + p.b]});
        }
        for (size_t a = 0; a < m; ++a) {
            for (size_t b = 0; b < m; ++b) h[a * m + b] += scale / double(m);
            h[a * m + a] += 1e-9 * scale + 1e-12;
        }
        if (!reg::solveSpd(h, g, m, x)) return;
        bool changed = false;
        for (auto& p : pairs) {
            const bool keep = std::fabs(x[p.a] - x[p.b] - p.d) <= HEIGHT_OUTLIER;
            changed |= keep != p.kept;
            p.kept = keep;
        }
        if (!changed) break;
    }
    for (size_t a = 0; a < m; ++a) {
        work[live[a]].current = reg::rigid(glm::dmat3(1.0), glm::dvec3(0, 0, x[a])) * work[live[a]].current;
        if (debug) std::fprintf(stderr, "  heights: %s rises %.3f m\n", work[live[a]].sample.source.c_str(), x[a]);
    }
    if (debug)
        for (const auto& p : pairs)
            std::fprintf(stderr, "  heights: pair %s-%s d %.3f m, support %.0f%s\n",
                         work[live[p.a]].sample.source.c_str(), work[live[p.b]].sample.source.c_str(), p.d, p.weight,
                         p.kept ? "" : " (dropped)");
}

/// One Gauss-Newton step of every scan's translation (and, with `withYaw`, its turn about +Z through its centroid) at
/// once (the joint ICP): each scan's samples (about `samples` of them, evenly spread) pair with their nearest point in
/// each other scan within `distance` (oriented normals within the ICP's angle), and the point-to-plane residuals of all
/// pairs of all scans give one linear system in the 3 × n shifts (4 × n with the yaws; both ends of a pair move),
/// Huber-weighted at a quarter of the distance, the mean shift (and the mean yaw) held at 0 (the one motion of the
/// whole set is the gauge). `lockPlan`: heights only. `heldHeight` (per live scan, empty for none): each scan's
/// centroid height is held there by a spring of HEIGHT_SPRING × the stiffest axis: a scan whose pairs fix its height
/// (floors) moves as they say, one whose pairs barely do (walls through a door, their normals a hair off level) stays
/// at the height its floors agreed on instead of drifting (at 300 k points on the office a group of three stations
/// drifted 5 m down over the plan's sweeps). Returns the largest move of a scan's centroid, or of a sample at its
/// farthest reach for a turn (metres); 0 when no pair.
constexpr double HEIGHT_SPRING = 1e-3;
/// Metres: the reach of the heights' own sweep; beyond it the plan sweeps hold every height where the floors put it.
constexpr double HEIGHT_REACH = 0.3;

double jointShiftStep(const RegisterConfig& cfg, std::vector<Working>& work, const std::vector<size_t>& live,
                      const std::vector<std::unique_ptr<IcpTarget>>& tree, double distance, size_t samples,
                      bool lockPlan, bool lockHeight, const std::vector<double>& heldHeight, bool withYaw = false) {
    const size_t m = live.size(), per = withYaw ? 4 : 3, dim = per * m;
    const double cosMax = std::cos(cfg.icp.maxNormalAngleDeg * M_PI / 180), huber = distance / 4;
    std::vector<glm::dmat4> inverse(m);
    std::vector<glm::dvec3> lo(m, glm::dvec3(std::numeric_limits<double>::max())), hi(m, -lo[0]), pivot(m);
    std::vector<double> radius(m, 0.0);
    for (size_t a = 0; a < m; ++a) {
        const Working& w = work[live[a]];
        inverse[a] = glm::inverse(w.current);
        pivot[a] = reg::apply(w.current, w.sample.centroid);
        for (const auto& p : w.sample.points) {
            const glm::dvec3 q = reg::apply(w.current, p);
            lo[a] = glm::min(lo[a], q), hi[a] = glm::max(hi[a], q);
            radius[a] = std::max(radius[a], glm::length(glm::dvec2(q - pivot[a])));
        }
    }
    std::vector<std::vector<double>> hs(m, std::vector<double>(dim * dim, 0.0)), gs(m, std::vector<double>(dim, 0.0));
    std::vector<size_t> pairs(m, 0);
    tbb::parallel_for(size_t(0), m, [&](size_t a) {
        const Working& w = work[live[a]];
        const size_t stride = std::max<size_t>(1, w.sample.points.size() / samples);
        const glm::dmat3 rot(w.current);
        auto& h = hs[a];
        auto& g = gs[a];
        double ja[4], jb[4];
        for (size_t b = 0; b < m; ++b) {
            if (b == a || glm::any(glm::greaterThan(lo[a], hi[b] + distance)) ||
                glm::any(glm::greaterThan(lo[b], hi[a] + distance)))
                continue;
            const glm::dmat3 rotB(work[live[b]].current);
            for (size_t i = 0; i < w.sample.points.size(); i += stride) {
                const glm::dvec3 q = reg::apply(w.current, w.sample.points[i]);
                const int64_t j = tree[live[b]]->nearest(reg::apply(inverse[b], q), distance + cfg.icp.planeReach);
                if (j < 0) continue;
                const glm::dvec3 n = rotB * glm::dvec3(tree[live[b]]->normals()[size_t(j)]);
                if (glm::dot(rot * glm::dvec3(w.sample.normals[i]), n) < cosMax) continue;
                const glm::dvec3 p = reg::apply(work[live[b]].current, tree[live[b]]->points()[size_t(j)]);
                const glm::dvec3 off = q - p;
                const double r = glm::dot(off, n);
                // Beyond the match distance (within planeReach more) only on the other scan's plane (IcpConfig).
                if (glm::dot(off, off) > distance * distance && std::fabs(r) > distance / 2) continue;
                const double wt = std::fabs(r) <= huber ? 1.0 : huber / std::fabs(r);
                ++pairs[a];
                // r(x) = n·(q + x_a − p − x_b): the Jacobian is +n on a's shift and −n on b's; a turn θ about +Z
                // through a scan's centroid c moves its point by θ ẑ × (point − c).
                for (int u = 0; u < 3; ++u) ja[u] = n[u], jb[u] = -n[u];
                if (withYaw) {
                    const glm::dvec3 la = q - pivot[a], lb = p - pivot[b];
                    ja[3] = n.y * la.x - n.x * la.y;
                    jb[3] = -(n.y * lb.x - n.x * lb.y);
                }
                for (size_t u = 0; u < per; ++u) {
                    g[per * a + u] -= wt * ja[u] * r;
                    g[per * b + u] -= wt * jb[u] * r;
                    for (size_t v = 0; v < per; ++v) {
                        h[(per * a + u) * dim + per * a + v] += wt * ja[u] * ja[v];
                        h[(per * b + u) * dim + per * b + v] += wt * jb[u] * jb[v];
                        h[(per * a + u) * dim + per * b + v] += wt * ja[u] * jb[v];
                        h[(per * b + u) * dim + per * a + v] += wt * jb[u] * ja[v];
                    }
                }
            }
        }
    });
    std::vector<double> h(dim * dim, 0.0), g(dim, 0.0);
    size_t total = 0;
    for (size_t a = 0; a < m; ++a) {
        for (size_t k = 0; k < dim * dim; ++k) h[k] += hs[a][k];
        for (size_t k = 0; k < dim; ++k) g[k] += gs[a][k];
        total += pairs[a];
    }
    if (total == 0) return 0;
    // The stiffest axis, per kind of unknown (metres and radians differ).
    double scale = 0, yawScale = 0;
    for (size_t a = 0; a < m; ++a)
        for (size_t u = 0; u < per; ++u) {
            const size_t k = per * a + u;
            (u == 3 ? yawScale : scale) = std::max(u == 3 ? yawScale : scale, h[k * dim + k]);
        }
    for (size_t a = 0; a < m; ++a)
        for (size_t u = 0; u < per; ++u) {
            const size_t k = per * a + u;
            const double s = u == 3 ? yawScale : scale;
            // The gauge: the mean shift (and yaw) held at 0 (a stiff penalty on the sum); a tiny ridge keeps a scan
            // with no pair (or a locked axis) where it is.
            for (size_t b = 0; b < m; ++b) h[k * dim + per * b + u] += s / double(m);
            h[k * dim + k] += 1e-9 * s;
            if (u == 2 && !heldHeight.empty()) {
                const double z = pivot[a].z;
                h[k * dim + k] += HEIGHT_SPRING * s;
                g[k] -= HEIGHT_SPRING * s * (z - heldHeight[a]);
            }
            if ((lockPlan && u != 2) || (lockHeight && u == 2)) {
                for (size_t c = 0; c < dim; ++c) h[k * dim + c] = h[c * dim + k] = 0;
                h[k * dim + k] = 1, g[k] = 0;
            }
        }
    std::vector<double> x;
    if (!reg::solveSpd(h, g, dim, x)) return 0;
    double largest = 0;
    for (size_t a = 0; a < m; ++a) {
        const glm::dvec3 t(x[per * a], x[per * a + 1], x[per * a + 2]);
        const double yaw = withYaw ? x[per * a + 3] : 0.0;
        work[live[a]].current = reg::rigid(glm::dmat3(1.0), t) * yawAbout(yaw, pivot[a]) * work[live[a]].current;
        largest = std::max(largest, glm::length(t) + std::fabs(yaw) * radius[a]);
    }
    return largest;
}

} // namespace

/// 2. With approximate poses: every scan refined against all the others at once, from where its file put it
/// (levelled, the yaws agreed: agreeYaws), first in translation only, then turning about +Z, the match distance
/// shrinking over the sweeps; after each sweep the one motion of the whole set that the placements as given agree
/// on is restored (reg::bestPlanMotion), so the common frame stays the one the approximate poses share and no single
/// scan's error (the reference's included) turns the others' placements.
Status jointScans(Context& ctx, const RegisterConfig& cfg, std::vector<Working>& work, PhaseClock& clock) {
    const double t0 = nowSeconds();
    const size_t n = work.size();
    std::vector<size_t> live;
    for (size_t i = 0; i < n; ++i)
        if (work[i].level) live.push_back(i), work[i].current = work[i].pre, work[i].registered = true;
    std::vector<glm::dvec3> given;
    for (size_t i : live) given.push_back(work[i].pivot);
    const bool debug = std::getenv("WALKSCAN_JOINT_DEBUG") != nullptr;
    auto trace = [&](const char* stage) {
        if (!debug) return;
        for (size_t k = 0; k < live.size(); ++k) {
            const glm::dvec3 d = reg::apply(work[live[k]].current, work[live[k]].sample.centroid) - given[k];
            std::fprintf(stderr, "  %s: %s moved %.3f %.3f %.3f m\n", stage, work[live[k]].sample.source.c_str(), d.x,
                         d.y, d.z);
        }
    };
    double mark = nowSeconds();
    // Each step's time as its own timing ("register: joint …"), so a profile names the costly one.
    auto lap = [&](const char* stage) {
        const double now = nowSeconds();
        ctx.addTiming(std::string("register: joint ") + stage, now - mark);
        mark = now;
    };
    agreeYaws(cfg, work, live);
    lap("yaw histograms");
    // Heights first, from the floors' own planes over the whole reach of the placements (agreeHeights), then the
    // nearest-neighbour pairs at 0.3 m (a tabletop or the next stair tread is farther from its floor once the
    // floors agree): in the plan the office repeats every 2 m, and at that reach walls pair with the wall of the
    // next room. Then the plan within 1 m, every scan's shift at once (jointShiftStep), then each scan's yaw.
    agreeHeights(cfg, work, live, debug);
    trace("floor heights");
    lap("floor heights");
    std::vector<double> held;
    for (size_t i : live) held.push_back(reg::apply(work[i].current, work[i].sample.centroid).z);
    const double heights[] = {HEIGHT_REACH};
    const double shifts[] = {1.0, 0.8, 0.6, 0.45, 0.3, 0.2, 0.12, 0.08, 0.05};
    const double yaws[] = {0.2, 0.12, 0.08, 0.05};
    std::vector<std::unique_ptr<IcpTarget>> tree(n);
    for (size_t i : live) tree[i] = std::make_unique<IcpTarget>(work[i].sample.points, work[i].sample.normals);
    for (size_t k = 0; k < std::size(heights) + std::size(shifts); ++k) {
        const bool height = k < std::size(heights);
        const double d = height ? heights[k] : shifts[k - std::size(heights)];
        int it = 0;
        for (; it < 30; ++it) {
            const double mv = jointShiftStep(cfg, work, live, tree, d, cfg.candidateSamples, height,
                                             !height && d > HEIGHT_REACH, held);
            if (debug) std::fprintf(stderr, "    step %d: %.2e m\n", it, mv);
            if (mv < 1e-4) break;
        }
        if (debug) std::fprintf(stderr, "  shifts at %.2f m: %d steps\n", d, it + 1);
        if (debug && !height && d <= 0.45) {
            char stage[32];
            std::snprintf(stage, sizeof stage, "at %.2f m", d);
            trace(stage);
        }
    }
    trace("shifts");
    lap("shifts");
    for (const double d : yaws) {
        for (size_t i : live) {
            std::vector<PosedTarget> t;
            for (size_t j : live)
                if (j != i) t.push_back({tree[j].get(), work[j].current});
            IcpConfig c = cfg.icp;
            c.startDistance = c.endDistance = d;
            c.maxIterations = 20;
            c.lockTilt = true;
            // The heights are the floors' and the joint steps' (held by the spring): a scan turned alone against
            // the others does not move up or down. With its height free, the closed store (no overlap) climbed
            // 2.8 m at 300 k points from the true poses, and the restored mean height took every other station
            // 0.2 m down with it.
            c.lockHeight = true;
            const auto r = icpPointToPlane(c, t, work[i].sample.points, work[i].sample.normals, work[i].current);
            if (r.pairs >= 6) work[i].current = r.transform;
        }
        std::vector<glm::dvec3> now;
        for (size_t i : live) now.push_back(reg::apply(work[i].current, work[i].sample.centroid));
        const glm::dmat4 g = reg::bestPlanMotion(now, given);
        for (size_t i : live) work[i].current = g * work[i].current;
        if (ctx.isCancelled()) return Error::cancelled();
    }
    trace("yaws");
    lap("yaws");
    // The shifts once more at the final distance, all at once: the yaws moved each scan alone. Then the yaws and
    // shifts together (RegisterConfig::jointYaw): one scan's yaw turned alone against the others leaves the far
    // stations off by the lever of its small error (at 600 k points, seed 21, the mezzanine 11–15 mm off at
    // 0.03–0.04°).
    int steps = 0;
    for (; steps < 30; ++steps) {
        const double mv =
            jointShiftStep(cfg, work, live, tree, cfg.icp.endDistance, size_t(1) << 30, false, false, held);
        if (debug) std::fprintf(stderr, "    step %d: %.2e m\n", steps, mv);
        if (mv < 1e-5) break;
    }
    if (debug) std::fprintf(stderr, "  final shifts: %d steps\n", steps + 1);
    if (cfg.jointYaw) {
        for (steps = 0; steps < 30; ++steps) {
            const double mv =
                jointShiftStep(cfg, work, live, tree, cfg.icp.endDistance, size_t(1) << 30, false, false, held, true);
            if (debug) std::fprintf(stderr, "    step %d: %.2e m\n", steps, mv);
            if (mv < 1e-5) break;
        }
        if (debug) std::fprintf(stderr, "  final yaws and shifts: %d steps\n", steps + 1);
        std::vector<glm::dvec3> now;
        for (size_t i : live) now.push_back(reg::apply(work[i].current, work[i].sample.centroid));
        const glm::dmat4 g = reg::bestPlanMotion(now, given);
        for (size_t i : live) work[i].current = g * work[i].current;
    }
    trace("joint yaws");
    lap("final");
    // A scan the agreement moved farther than its placement can be off (twice placementShift; its yaw turns it about
    // its own centroid) is not where the others put it but where nothing holds it (a closed room that overlaps none).
    for (size_t k = 0; k < live.size(); ++k) {
        Working& w = work[live[k]];
        const double moved = glm::length(reg::apply(w.current, w.sample.centroid) - given[k]);
        if (moved <= 2 * cfg.placementShift) continue;
        w.registered = false;
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "the scans agree on no place for it within %.2f m of its placement as given (it moved %.2f m; "
                      "it overlaps the others too little to be held)",
                      2 * cfg.placementShift, moved);
        w.refusal = buf;
    }
    clock.icp += nowSeconds() - t0;
    return Ok{};
}

} // namespace host::register_detail
