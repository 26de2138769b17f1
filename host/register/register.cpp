// The registration's orchestration (register.h): sample and level every scan, then grow the map scan by scan (coarse
// hypotheses, each refined by ICP), then refine every scan against all the others.
#include "register/register.h"

#include "core/context.h"
#include "register/linalg.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <optional>
#include <unordered_map>
#include <unordered_set>

namespace host {

namespace {

/// With approximate poses, heights are searched this far (metres): less than a storey, so a floor never meets the
/// ceiling below it.
constexpr double APPROXIMATE_HEIGHT = 1.5;

/// The working frame is the reference scan's local frame (relative to its origin), levelled. A scan's working
/// transform maps its own local points (relative to its origin) into it.
struct Working {
    ScanSample sample;
    std::optional<Levelling> level;
    std::string levelError;
    std::string refusal;     ///< why the agreement of all the scans (jointScans) refused it
    glm::dmat4 pre{1.0};     ///< levelled about its centroid, where its file put it: the prior hypothesis
    glm::dvec3 pivot{0.0};   ///< its centroid there
    glm::dmat4 current{1.0}; ///< the registered transform, once registered
    bool registered = false;
};

/// A growing set of samples with at most one per voxel (the first scan to fill a voxel keeps it): where two scans
/// overlap the map holds the surface once, so its histograms and ICP pairs weigh every surface alike.
class SampleMap {
  public:
    explicit SampleMap(double voxel) : m_voxel(voxel) {}
    void add(const ScanSample& s, const glm::dmat4& toWorking) {
        const glm::dmat3 rot(toWorking);
        for (size_t i = 0; i < s.points.size(); ++i) {
            const glm::dvec3 p = reg::apply(toWorking, s.points[i]);
            const glm::ivec3 c(glm::floor(p / m_voxel));
            const uint64_t key = (uint64_t(uint32_t(c.x)) & 0x1FFFFF) << 42 |
                                 (uint64_t(uint32_t(c.y)) & 0x1FFFFF) << 21 | (uint64_t(uint32_t(c.z)) & 0x1FFFFF);
            if (!m_keys.insert(key).second) continue;
            points.push_back(p);
            normals.push_back(glm::vec3(rot * glm::dvec3(s.normals[i])));
        }
    }
    std::vector<glm::dvec3> points;
    std::vector<glm::vec3> normals;

  private:
    double m_voxel;
    std::unordered_set<uint64_t> m_keys;
};

std::string percent(double f) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f %%", 100 * f);
    return buf;
}

std::vector<glm::dvec3> transformed(const std::vector<glm::dvec3>& pts, const glm::dmat4& m) {
    std::vector<glm::dvec3> out(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) out[i] = reg::apply(m, pts[i]);
    return out;
}

std::vector<glm::vec3> rotated(const std::vector<glm::vec3>& ns, const glm::dmat4& m) {
    const glm::dmat3 r(m);
    std::vector<glm::vec3> out(ns.size());
    for (size_t i = 0; i < ns.size(); ++i) out[i] = glm::vec3(r * glm::dvec3(ns[i]));
    return out;
}

/// The ICP from a pose already within a few voxels: the match distance starts at four times its end.
IcpConfig fineConfig(const RegisterConfig& cfg) {
    IcpConfig fine = cfg.icp;
    fine.startDistance = std::min(cfg.icp.startDistance, 4 * cfg.icp.endDistance);
    return fine;
}

/// Phase timers summed over the scans, added to the context once each.
struct PhaseClock {
    double sample = 0, level = 0, coarse = 0, icp = 0, refine = 0;
};

/// One try of scan `w` against the map: the coarse hypotheses, the best few refined by ICP, the largest overlap kept.
struct Try {
    IcpResult icp;
    double coarseScore = 0;
    bool any = false;
    std::string ambiguity; ///< why the pose cannot be trusted although it fits
};

/// The coarse search near a placement as given (approximate poses): yaw, shift and height within their bounds.
CoarseConfig nearCoarse(const RegisterConfig& cfg) {
    CoarseConfig coarse = cfg.coarse;
    coarse.maxYawDeg = std::min(coarse.maxYawDeg, cfg.approximateYawDeg);
    coarse.maxShift = cfg.approximateShift;
    coarse.maxHeightShift = std::min(cfg.approximateShift, APPROXIMATE_HEIGHT);
    return coarse;
}

/// About `n` points and their normals, evenly spaced through the sample (the hypotheses' refinement runs on them).
void evenSubsample(const std::vector<glm::dvec3>& pts, const std::vector<glm::vec3>& nrm, size_t n,
                   std::vector<glm::dvec3>& subPts, std::vector<glm::vec3>& subNrm) {
    const size_t stride = std::max<size_t>(1, pts.size() / n);
    for (size_t i = 0; i < pts.size(); i += stride) subPts.push_back(pts[i]), subNrm.push_back(nrm[i]);
}

/// Two results that put the scan in different places (its centroid 0.3 m or more apart, or 3° or more of turn).
bool distinct(const glm::dmat4& a, const glm::dmat4& b, const glm::dvec3& centroid) {
    return glm::length(reg::apply(a, centroid) - reg::apply(b, centroid)) > 0.3 ||
           reg::rotationAngleDeg(glm::dmat3(glm::inverse(a) * b)) > 3.0;
}

/// `prior` places the scan where it is expected (its own frame levelled); every yaw and shift is searched from there.
Try tryScan(const RegisterConfig& cfg, const SampleMap& map, const IcpTarget& target, const Working& w,
            const glm::dmat4& prior, PhaseClock& clock) {
    double t0 = nowSeconds();
    const auto pts = transformed(w.sample.points, prior);
    const auto nrm = rotated(w.sample.normals, prior);
    const glm::dvec3 pivot = reg::apply(prior, w.sample.centroid);
    auto candidates = coarseAlign(cfg.coarse, map.points, map.normals, pts, nrm, pivot);
    clock.coarse += nowSeconds() - t0;
    t0 = nowSeconds();
    // Each hypothesis (the best few) refined on an even subsample.
    std::vector<glm::dvec3> subPts;
    std::vector<glm::vec3> subNrm;
    evenSubsample(pts, nrm, cfg.candidateSamples, subPts, subNrm);
    struct Refined {
        IcpResult icp;
        double coarseScore;
        // The overlap of all samples and of the walls together: the floor alone matches on any floor.
        double score() const { return icp.overlap + icp.wallOverlap; }
    };
    std::vector<Refined> refined;
    for (size_t k = 0; k < candidates.size() && int(k) < cfg.icpCandidates; ++k) {
        const auto& c = candidates[k];
        refined.push_back({icpPointToPlane(cfg.icp, target, subPts, subNrm, reg::rigid(c.rotation, c.shift)), c.score});
    }
    Try out;
    if (refined.empty()) {
        clock.icp += nowSeconds() - t0;
        return out;
    }
    // The best fit; a distinct pose that fits within ambiguityTolerance of it makes the scan ambiguous.
    std::sort(refined.begin(), refined.end(), [](const auto& a, const auto& b) { return a.score() > b.score(); });
    const double tie = (1 - cfg.ambiguityTolerance) * refined[0].score();
    const Refined* chosen = &refined[0];
    for (const auto& r : refined) {
        if (&r == &refined[0] || r.score() < tie || !distinct(r.icp.transform, refined[0].icp.transform, pivot))
            continue;
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "ambiguous: two distinct poses fit alike (overlap %.1f %% and %.1f %%), as in repeated rooms "
                      "or a corridor; give the scans approximate poses",
                      100 * refined[0].icp.overlap, 100 * r.icp.overlap);
        out.ambiguity = buf;
        break;
    }
    out.coarseScore = chosen->coarseScore;
    out.any = true;
    out.icp = icpPointToPlane(fineConfig(cfg), target, pts, nrm, chosen->icp.transform);
    out.icp.transform = out.icp.transform * prior;
    clock.icp += nowSeconds() - t0;
    return out;
}

std::string rejection(const RegisterConfig& cfg, const Try& t) {
    if (!t.any) return "no walls to align on (the coarse search found no hypothesis)";
    if (!t.ambiguity.empty()) return t.ambiguity;
    if (t.icp.overlap < cfg.minOverlap)
        return "overlap " + percent(t.icp.overlap) + " with the registered scans is below the " +
               percent(cfg.minOverlap) + " needed";
    if (t.icp.wallOverlap < cfg.minWallOverlap)
        return "the walls' overlap " + percent(t.icp.wallOverlap) + " with the registered scans is below the " +
               percent(cfg.minWallOverlap) + " needed (only floors meet)";
    if (t.icp.constraint < cfg.minConstraint) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "the overlap does not fix the pose (constraint %.3f below %.3f): it could slide, as along a "
                      "corridor",
                      t.icp.constraint, cfg.minConstraint);
        return buf;
    }
    if (!t.icp.converged)
        return "ICP did not converge in " + std::to_string(t.icp.iterations) + " iterations (overlap " +
               percent(t.icp.overlap) + ")";
    return {};
}

/// 1. Every scan's samples and levelling, and the levelled frames (the prior hypothesis); the reference registered.
Result<std::vector<Working>> prepareScans(Context& ctx, const RegisterConfig& cfg, const std::vector<PointCloud>& scans,
                                          PhaseClock& clock) {
    std::vector<Working> work(scans.size());
    for (size_t i = 0; i < scans.size(); ++i) {
        double t0 = nowSeconds();
        auto s = sampleScan(ctx, cfg.sample, scans[i]);
        if (!s) return s.error();
        work[i].sample = std::move(*s);
        clock.sample += nowSeconds() - t0;
        t0 = nowSeconds();
        auto l = levelScan(cfg.level, work[i].sample);
        clock.level += nowSeconds() - t0;
        if (l) {
            work[i].level = *l;
        } else if (i == 0) {
            return l.error().withContext("the reference scan");
        } else {
            work[i].levelError = l.error().message;
        }
        ctx.progress("register", 0.2 * double(i + 1) / double(scans.size()));
        if (ctx.isCancelled()) return Error::cancelled();
    }
    // The levelled frames: each scan turned level about its centroid, where its file put it (relative to the
    // reference's origin): the prior hypothesis.
    for (auto& w : work) {
        if (!w.level) continue;
        w.pivot = w.sample.centroid + (w.sample.origin - work[0].sample.origin);
        w.pre = reg::rigid(w.level->rotation, w.pivot - w.level->rotation * w.sample.centroid);
    }
    work[0].current = work[0].pre;
    work[0].registered = true;
    return work;
}

/// A plan box: the scan's samples under `m`, x and y only.
struct PlanBox {
    glm::dvec2 lo{std::numeric_limits<double>::max()}, hi{-std::numeric_limits<double>::max()};
    bool meets(const PlanBox& o) const { return lo.x <= o.hi.x && o.lo.x <= hi.x && lo.y <= o.hi.y && o.lo.y <= hi.y; }
};

/// The fitting hypotheses of scan `b` against scan `a` alone, both where their files put them (levelled): the
/// placement and the coarse stage's peaks near it, each refined by ICP on a subsample; the distinct ones that fit
/// (best first, at most cfg.pairCandidates), each as the pose of b in a's frame. `why`: the best one's rejection when
/// none fits.
std::vector<PoseGraphCandidate> pairCandidates(const RegisterConfig& cfg, const IcpTarget& target,
                                               const std::vector<glm::dvec3>& aPts, const std::vector<glm::vec3>& aNrm,
                                               const glm::dvec3& aPivot, const Working& b, PhaseClock& clock,
                                               std::string& why) {
    double t0 = nowSeconds();
    const auto pts = transformed(b.sample.points, b.pre);
    const auto nrm = rotated(b.sample.normals, b.pre);
    const CoarseConfig coarse = nearCoarse(cfg);
    auto candidates = coarseAlign(coarse, aPts, aNrm, pts, nrm, b.pivot);
    candidates.insert(candidates.begin(), CoarseCandidate{0.0, glm::dmat3(1.0), glm::dvec3(0.0), 1.0});
    clock.coarse += nowSeconds() - t0;
    t0 = nowSeconds();
    std::vector<glm::dvec3> subPts;
    std::vector<glm::vec3> subNrm;
    evenSubsample(pts, nrm, cfg.candidateSamples, subPts, subNrm);
    std::vector<IcpResult> fitting;
    Try best;
    const size_t tried = size_t(std::max(cfg.icpCandidates, cfg.pairCandidates)) + 1;
    for (size_t k = 0; k < candidates.size() && k < tried; ++k) {
        Try t;
        t.any = true;
        t.icp =
            icpPointToPlane(cfg.icp, target, subPts, subNrm, reg::rigid(candidates[k].rotation, candidates[k].shift));
        const std::string r = rejection(cfg, t);
        if (r.empty()) {
            fitting.push_back(t.icp);
        } else if (!best.any || t.icp.overlap + t.icp.wallOverlap > best.icp.overlap + best.icp.wallOverlap) {
            best = t;
            why = r;
        }
    }
    std::sort(fitting.begin(), fitting.end(),
              [](const auto& x, const auto& y) { return x.overlap + x.wallOverlap > y.overlap + y.wallOverlap; });
    std::vector<PoseGraphCandidate> out;
    std::vector<glm::dmat4> kept;
    const double lever = glm::length(glm::dvec2(b.pivot - aPivot));
    const double reach = 2 * cfg.placementShift + lever * 2 * std::sin(cfg.placementYawDeg * M_PI / 360);
    for (const auto& f : fitting) {
        if (int(out.size()) >= cfg.pairCandidates) break;
        const glm::dvec3 move = reg::apply(f.transform, b.pivot) - b.pivot;
        if (glm::length(glm::dvec2(move)) > reach || std::abs(move.z) > 2 * cfg.placementShift ||
            reg::rotationAngleDeg(glm::dmat3(f.transform)) > 2 * cfg.placementYawDeg)
            continue;
        if (std::any_of(kept.begin(), kept.end(),
                        [&](const glm::dmat4& k) { return !distinct(k, f.transform, b.pivot); }))
            continue;
        kept.push_back(f.transform);
        out.push_back({yawOnly(f.transform, b.pivot), f.overlap + f.wallOverlap});
    }
    clock.icp += nowSeconds() - t0;
    return out;
}

/// 2. With approximate poses: the pose graph. Every pair of scans whose plans as placed meet is fitted on its own
/// (pairCandidates), one candidate per edge is chosen so that the loops close and the poses adjusted over them
/// (solvePoseGraph); the chosen edges are refined on all samples and the graph solved again. The scans the chosen
/// edges reach from the reference are registered where the graph puts them; the others keep why.
Status graphScans(Context& ctx, const RegisterConfig& cfg, std::vector<Working>& work, std::vector<Try>& tries,
                  std::vector<std::string>& reasons, PhaseClock& clock, Registration& stats) {
    const size_t n = work.size();
    std::vector<PlanBox> box(n);
    std::vector<std::vector<glm::dvec3>> pts(n);
    std::vector<std::vector<glm::vec3>> nrm(n);
    std::vector<std::unique_ptr<IcpTarget>> target(n);
    std::vector<glm::dvec3> pivots(n);
    for (size_t i = 0; i < n; ++i) {
        pivots[i] = work[i].pivot;
        if (!work[i].level) continue;
        pts[i] = transformed(work[i].sample.points, work[i].pre);
        nrm[i] = rotated(work[i].sample.normals, work[i].pre);
        for (const auto& p : pts[i])
            box[i].lo = glm::min(box[i].lo, glm::dvec2(p)), box[i].hi = glm::max(box[i].hi, glm::dvec2(p));
        target[i] = std::make_unique<IcpTarget>(pts[i], nrm[i]);
    }
    std::vector<PoseGraphEdge> edges;
    std::vector<std::string> pairWhy(n);
    size_t pairs = 0, pairsDone = 0;
    for (size_t a = 0; a < n; ++a)
        for (size_t b = a + 1; b < n; ++b) pairs += work[a].level && work[b].level && box[a].meets(box[b]);
    for (size_t a = 0; a < n; ++a) {
        for (size_t b = a + 1; b < n; ++b) {
            if (!work[a].level || !work[b].level || !box[a].meets(box[b])) continue;
            std::string why;
            auto c = pairCandidates(cfg, *target[a], pts[a], nrm[a], work[a].pivot, work[b], clock, why);
            if (c.empty()) {
                for (size_t k : {a, b})
                    if (pairWhy[k].empty()) pairWhy[k] = "with " + work[k == a ? b : a].sample.source + ": " + why;
            } else {
                edges.push_back({a, b, std::move(c)});
            }
            ctx.progress("register", 0.2 + 0.5 * double(++pairsDone) / double(std::max<size_t>(1, pairs)));
            if (ctx.isCancelled()) return Error::cancelled();
        }
    }
    double t0 = nowSeconds();
    auto first = solvePoseGraph(cfg.graph, pivots, edges);
    // The chosen edges refined on all samples, from the candidate kept.
    const IcpConfig fine = fineConfig(cfg);
    std::vector<PoseGraphEdge> chosen;
    for (size_t e = 0; e < edges.size(); ++e) {
        if (first.chosen[e] < 0) continue;
        const auto& edge = edges[e];
        const auto r = icpPointToPlane(fine, *target[edge.a], pts[edge.b], nrm[edge.b],
                                       edge.candidates[size_t(first.chosen[e])].relative);
        Try t;
        t.any = true;
        t.icp = r;
        if (!rejection(cfg, t).empty()) continue;
        chosen.push_back({edge.a, edge.b, {{yawOnly(r.transform, work[edge.b].pivot), r.overlap + r.wallOverlap}}});
    }
    auto sol = solvePoseGraph(cfg.graph, pivots, chosen);
    stats.graphPairs = pairs;
    stats.graphEdges = edges.size();
    stats.graphChosen = size_t(std::count_if(sol.chosen.begin(), sol.chosen.end(), [](int c) { return c >= 0; }));
    stats.graphWorstShift = sol.worstEdgeShift;
    stats.graphWorstAngleDeg = sol.worstEdgeAngleDeg;
    clock.icp += nowSeconds() - t0;
    std::vector<bool> anyEdge(n, false), inconsistent(n, false);
    for (size_t e = 0; e < edges.size(); ++e) {
        anyEdge[edges[e].a] = anyEdge[edges[e].b] = true;
        if (first.chosen[e] < 0) inconsistent[edges[e].a] = inconsistent[edges[e].b] = true;
    }
    for (size_t i = 1; i < n; ++i) {
        if (!work[i].level) continue;
        if (sol.posed[i]) {
            work[i].current = sol.poses[i] * work[i].pre;
            work[i].registered = true;
            tries[i].any = true; // the refinement below measures and checks it against all the others
            continue;
        }
        if (!anyEdge[i])
            reasons[i] = "no other scan fits it on their overlap (" +
                         (pairWhy[i].empty() ? std::string("no scan's plan meets its own") : pairWhy[i]) + ")";
        else
            reasons[i] = std::string("its fits with the other scans reach no chain to the reference") +
                         (inconsistent[i] ? " (one breaks the loops through the others, as a repeated room does)" : "");
    }
    return Ok{};
}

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

/// One Gauss-Newton step of every scan's translation at once (the joint ICP): each scan's samples (about
/// `samples` of them, evenly spread) pair with their nearest point in each other scan within `distance` (oriented
/// normals within the ICP's angle), and the point-to-plane residuals of all pairs of all scans give one linear system
/// in the 3 × n shifts (both ends of a pair move), Huber-weighted at a quarter of the distance, the mean shift held at
/// 0 (the one motion of the whole set is the gauge). `lockPlan`: heights only. `heldHeight` (per live scan, empty for
/// none): each scan's centroid height is held there by a spring of HEIGHT_SPRING × the stiffest axis: a scan whose
/// pairs fix its height (floors) moves as they say, one whose pairs barely do (walls through a door, their normals a
/// hair off level) stays at the height its floors agreed on instead of drifting (at 300 k points on the office a
/// group of three stations drifted 5 m down over the plan's sweeps). Returns the largest shift (metres); 0 when no
/// pair.
constexpr double HEIGHT_SPRING = 1e-3;

double jointShiftStep(const RegisterConfig& cfg, std::vector<Working>& work, const std::vector<size_t>& live,
                      const std::vector<std::unique_ptr<IcpTarget>>& tree, double distance, size_t samples,
                      bool lockPlan, const std::vector<double>& heldHeight) {
    const size_t m = live.size(), dim = 3 * m;
    const double cosMax = std::cos(cfg.icp.maxNormalAngleDeg * M_PI / 180), huber = distance / 4;
    std::vector<glm::dmat4> inverse(m);
    std::vector<glm::dvec3> lo(m, glm::dvec3(std::numeric_limits<double>::max())), hi(m, -lo[0]);
    for (size_t a = 0; a < m; ++a) {
        const Working& w = work[live[a]];
        inverse[a] = glm::inverse(w.current);
        for (const auto& p : w.sample.points) {
            const glm::dvec3 q = reg::apply(w.current, p);
            lo[a] = glm::min(lo[a], q), hi[a] = glm::max(hi[a], q);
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
                const glm::dvec3 off = q - reg::apply(work[live[b]].current, tree[live[b]]->points()[size_t(j)]);
                const double r = glm::dot(off, n);
                // Beyond the match distance (within planeReach more) only on the other scan's plane (IcpConfig).
                if (glm::dot(off, off) > distance * distance && std::fabs(r) > distance / 2) continue;
                const double wt = std::fabs(r) <= huber ? 1.0 : huber / std::fabs(r);
                ++pairs[a];
                // r(x) = n·(q + x_a − p − x_b): the Jacobian is +n on a's shift and −n on b's.
                for (int u = 0; u < 3; ++u) {
                    g[3 * a + size_t(u)] -= wt * n[u] * r;
                    g[3 * b + size_t(u)] += wt * n[u] * r;
                    for (int v = 0; v < 3; ++v) {
                        const double e = wt * n[u] * n[v];
                        h[(3 * a + size_t(u)) * dim + 3 * a + size_t(v)] += e;
                        h[(3 * b + size_t(u)) * dim + 3 * b + size_t(v)] += e;
                        h[(3 * a + size_t(u)) * dim + 3 * b + size_t(v)] -= e;
                        h[(3 * b + size_t(u)) * dim + 3 * a + size_t(v)] -= e;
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
    double scale = 0;
    for (size_t k = 0; k < dim; ++k) scale = std::max(scale, h[k * dim + k]);
    for (size_t a = 0; a < m; ++a)
        for (int u = 0; u < 3; ++u) {
            const size_t k = 3 * a + size_t(u);
            // The gauge: the mean shift held at 0 (a stiff penalty on the sum); a tiny ridge keeps a scan with no pair
            // (or a locked axis) where it is.
            for (size_t b = 0; b < m; ++b) h[k * dim + 3 * b + size_t(u)] += scale / double(m);
            h[k * dim + k] += 1e-9 * scale;
            if (u == 2 && !heldHeight.empty()) {
                const double z = reg::apply(work[live[a]].current, work[live[a]].sample.centroid).z;
                h[k * dim + k] += HEIGHT_SPRING * scale;
                g[k] -= HEIGHT_SPRING * scale * (z - heldHeight[a]);
            }
            if (lockPlan && u < 2) {
                for (size_t c = 0; c < dim; ++c) h[k * dim + c] = h[c * dim + k] = 0;
                h[k * dim + k] = 1, g[k] = 0;
            }
        }
    std::vector<double> x;
    if (!reg::solveSpd(h, g, dim, x)) return 0;
    double largest = 0;
    for (size_t a = 0; a < m; ++a) {
        const glm::dvec3 t(x[3 * a], x[3 * a + 1], x[3 * a + 2]);
        work[live[a]].current = reg::rigid(glm::dmat3(1.0), t) * work[live[a]].current;
        largest = std::max(largest, glm::length(t));
    }
    return largest;
}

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
    agreeYaws(cfg, work, live);
    // Heights first, from the floors' own planes over the whole reach of the placements (agreeHeights), then the
    // nearest-neighbour pairs at 0.3 m (a tabletop or the next stair tread is farther from its floor once the
    // floors agree): in the plan the office repeats every 2 m, and at that reach walls pair with the wall of the
    // next room. Then the plan within 1 m, every scan's shift at once (jointShiftStep), then each scan's yaw.
    agreeHeights(cfg, work, live, debug);
    trace("floor heights");
    std::vector<double> held;
    for (size_t i : live) held.push_back(reg::apply(work[i].current, work[i].sample.centroid).z);
    const double heights[] = {0.3};
    const double shifts[] = {1.0, 0.8, 0.6, 0.45, 0.3, 0.2, 0.12, 0.08, 0.05};
    const double yaws[] = {0.2, 0.12, 0.08, 0.05};
    std::vector<std::unique_ptr<IcpTarget>> tree(n);
    for (size_t i : live) tree[i] = std::make_unique<IcpTarget>(work[i].sample.points, work[i].sample.normals);
    for (size_t k = 0; k < std::size(heights) + std::size(shifts); ++k) {
        const bool height = k < std::size(heights);
        const double d = height ? heights[k] : shifts[k - std::size(heights)];
        for (int it = 0; it < 30; ++it)
            if (jointShiftStep(cfg, work, live, tree, d, cfg.candidateSamples, height, held) < 1e-4) break;
    }
    trace("shifts");
    for (const double d : yaws) {
        for (size_t i : live) {
            std::vector<PosedTarget> t;
            for (size_t j : live)
                if (j != i) t.push_back({tree[j].get(), work[j].current});
            IcpConfig c = cfg.icp;
            c.startDistance = c.endDistance = d;
            c.maxIterations = 20;
            c.lockTilt = true;
            const auto r = icpPointToPlane(c, t, work[i].sample.points, work[i].sample.normals, work[i].current);
            if (r.pairs >= 6) work[i].current = r.transform;
        }
        std::vector<glm::dvec3> now;
        for (size_t i : live) now.push_back(reg::apply(work[i].current, work[i].sample.centroid));
        const glm::dmat4 g = reg::bestPlanMotion(now, given);
        for (size_t i : live) work[i].current = g * work[i].current;
        if (ctx.isCancelled()) return Error::cancelled();
    }
    // The shifts once more at the final distance, all at once: the yaws moved each scan alone.
    for (int it = 0; it < 30; ++it)
        if (jointShiftStep(cfg, work, live, tree, cfg.icp.endDistance, size_t(1) << 30, false, held) < 1e-5) break;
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

/// 3. Every registered scan refined against all the others, from where it lies (the reference stays put).
Status refineScans(Context& ctx, const RegisterConfig& cfg, std::vector<Working>& work, std::vector<Try>& tries,
                   std::vector<std::string>& reasons, PhaseClock& clock) {
    const double t0 = nowSeconds();
    const IcpConfig fine = fineConfig(cfg);
    for (int sweep = 0; sweep < cfg.refineSweeps; ++sweep) {
        for (size_t i = 0; i < work.size(); ++i) {
            if (!work[i].registered) continue;
            SampleMap others(cfg.sample.voxelSize);
            for (size_t j = 0; j < work.size(); ++j)
                if (j != i && work[j].registered) others.add(work[j].sample, work[j].current);
            if (others.points.empty()) continue;
            const IcpTarget t(std::move(others.points), std::move(others.normals));
            // The reference is the gauge (only its overlap and residual, where it lies), except where the scans'
            // agreement set the frame (jointScans): there it is refined and checked like the others.
            if (i == 0 && !(cfg.approximatePoses && !cfg.poseGraph)) {
                IcpConfig stats = fine;
                stats.maxIterations = 0;
                tries[0].icp =
                    icpPointToPlane(stats, t, work[0].sample.points, work[0].sample.normals, work[0].current);
                tries[0].any = true;
                continue;
            }
            auto r = icpPointToPlane(fine, t, work[i].sample.points, work[i].sample.normals, work[i].current);
            tries[i].icp = r;
            reasons[i] = rejection(cfg, tries[i]);
            if (reasons[i].empty()) {
                work[i].current = r.transform;
            } else {
                work[i].registered = false; // never a pose the ICP could not settle
            }
        }
        if (ctx.isCancelled()) return Error::cancelled();
    }
    clock.refine += nowSeconds() - t0;
    return Ok{};
}

/// 3b. The registered scans checked against the stations' free space (checkFreeSpace); a scan refused there keeps the
/// reason, naming the station that saw through it.
std::vector<FreeSpaceVerdict> verifyFreeSpace(const RegisterConfig& cfg, std::vector<Working>& work,
                                              std::vector<std::string>& reasons) {
    std::vector<FreeSpaceScan> in(work.size());
    for (size_t i = 0; i < work.size(); ++i) {
        in[i].active = work[i].registered;
        if (!in[i].active) continue;
        in[i].points = transformed(work[i].sample.points, work[i].current);
        in[i].hasScanner = work[i].sample.stations.size() == 1;
        if (in[i].hasScanner) in[i].scanner = reg::apply(work[i].current, work[i].sample.stations[0]);
    }
    auto out = checkFreeSpace(cfg.freeSpace, in);
    for (size_t i = 0; i < work.size(); ++i) {
        if (!out[i].refused) continue;
        work[i].registered = false;
        char buf[320];
        std::snprintf(buf, sizeof buf,
                      "posed where the other stations saw empty space: %zu samples conflict (its own in their free "
                      "space, theirs in its), %.1f %% of the %zu judged, above the %.1f %% allowed; most with %s (a "
                      "room laid on the one beside it, or a storey off, does this)",
                      out[i].conflicts, 100 * out[i].conflict, out[i].conflicts + out[i].agreeing,
                      100 * cfg.freeSpace.maxConflict, work[size_t(out[i].worstOther)].sample.source.c_str());
        reasons[i] = buf;
    }
    return out;
}

/// 3c. The posed scans must hold together: two groups of stations that each fit among themselves, their place against
/// each other held by nothing, are no one registration. Per pair of posed scans, each one's samples (about
/// HOLD_SAMPLES, evenly spread) paired with the other's at the end distance as the ICP pairs them (oriented normals,
/// planeReach on the plane); the pairs' plan normals summed as Σ n nᵀ (2 × 2, in samples). Groups merge while the sum
/// between two of them fixes the plan in both directions (its smaller eigenvalue ≥ HOLD_MIN_STRENGTH); the largest
/// group is kept (with approximate poses; else the reference's) and every other posed scan is refused, saying with
/// which it was posed. At 300 k points on the office stations 0 and 4 fitted each other 0.12 m off the other posed
/// stations, met by them only on walls across that shift.
constexpr size_t HOLD_SAMPLES = 8000;
constexpr double HOLD_MIN_STRENGTH = 20;

void verifyHeldTogether(const RegisterConfig& cfg, std::vector<Working>& work, std::vector<std::string>& reasons) {
    std::vector<size_t> posed;
    for (size_t i = 0; i < work.size(); ++i)
        if (work[i].registered) posed.push_back(i);
    const size_t m = posed.size();
    if (m < 2) return;
    const bool debug = std::getenv("WALKSCAN_JOINT_DEBUG") != nullptr;
    std::vector<std::unique_ptr<IcpTarget>> tree(m);
    std::vector<std::vector<glm::dvec3>> pts(m);
    std::vector<std::vector<glm::vec3>> nrm(m);
    std::vector<glm::dvec3> lo(m, glm::dvec3(std::numeric_limits<double>::max())), hi(m, -lo[0]);
    for (size_t a = 0; a < m; ++a) {
        const Working& w = work[posed[a]];
        pts[a] = transformed(w.sample.points, w.current);
        nrm[a] = rotated(w.sample.normals, w.current);
        for (const auto& q : pts[a]) lo[a] = glm::min(lo[a], q), hi[a] = glm::max(hi[a], q);
        tree[a] = std::make_unique<IcpTarget>(pts[a], nrm[a]);
    }
    const double d = cfg.icp.endDistance, reach = d + cfg.icp.planeReach;
    const double cosMax = std::cos(cfg.icp.maxNormalAngleDeg * M_PI / 180);
    // strength[a][b]: Σ n nᵀ (xx, xy, yy) of a's samples paired on b, scaled to all of a's samples.
    std::vector<std::vector<glm::dvec3>> strength(m, std::vector<glm::dvec3>(m, glm::dvec3(0.0)));
    tbb::parallel_for(size_t(0), m, [&](size_t a) {
        const size_t stride = std::max<size_t>(1, pts[a].size() / HOLD_SAMPLES);
        for (size_t b = 0; b < m; ++b) {
            if (b == a || glm::any(glm::greaterThan(lo[a], hi[b] + reach)) ||
                glm::any(glm::greaterThan(lo[b], hi[a] + reach)))
                continue;
            glm::dvec3 sum(0.0);
            for (size_t i = 0; i < pts[a].size(); i += stride) {
                const int64_t j = tree[b]->nearest(pts[a][i], reach);
                if (j < 0) continue;
                const glm::dvec3 n(tree[b]->normals()[size_t(j)]);
                if (glm::dot(glm::dvec3(nrm[a][i]), n) < cosMax) continue;
                const glm::dvec3 off = pts[a][i] - tree[b]->points()[size_t(j)];
                if (glm::dot(off, off) > d * d && std::fabs(glm::dot(off, n)) > d / 2) continue;
                sum += glm::dvec3(n.x * n.x, n.x * n.y, n.y * n.y);
            }
            strength[a][b] = sum * double(stride);
        }
    });
    auto smallest = [](const glm::dvec3& s) {
        const double t = 0.5 * (s.x + s.z), q = std::sqrt(0.25 * (s.x - s.z) * (s.x - s.z) + s.y * s.y);
        return t - q;
    };
    std::vector<size_t> group(m);
    for (size_t a = 0; a < m; ++a) group[a] = a;
    for (bool merged = true; merged;) {
        merged = false;
        for (size_t ga = 0; ga < m && !merged; ++ga)
            for (size_t gb = ga + 1; gb < m && !merged; ++gb) {
                glm::dvec3 cross(0.0);
                bool any = false;
                for (size_t a = 0; a < m; ++a)
                    for (size_t b = 0; b < m; ++b)
                        if (group[a] == ga && group[b] == gb) cross += strength[a][b] + strength[b][a], any = true;
                if (!any || smallest(cross) < HOLD_MIN_STRENGTH) continue;
                for (auto& g : group)
                    if (g == gb) g = ga;
                merged = true;
            }
    }
    std::vector<size_t> count(m, 0);
    for (size_t g : group) ++count[g];
    size_t keep = size_t(std::max_element(count.begin(), count.end()) - count.begin());
    if (!(cfg.approximatePoses && !cfg.poseGraph) && posed[0] == 0) keep = group[0];
    for (size_t a = 0; a < m; ++a) {
        if (debug)
            for (size_t b = a + 1; b < m; ++b)
                if (smallest(strength[a][b] + strength[b][a]) > 0)
                    std::fprintf(stderr, "  held: %s-%s strength %.1f\n", work[posed[a]].sample.source.c_str(),
                                 work[posed[b]].sample.source.c_str(), smallest(strength[a][b] + strength[b][a]));
        if (group[a] == keep) continue;
        std::string with;
        glm::dvec3 cross(0.0);
        for (size_t b = 0; b < m; ++b) {
            if (b != a && group[b] == group[a]) with += (with.empty() ? "" : ", ") + work[posed[b]].sample.source;
            if (group[b] != group[a]) continue;
            for (size_t c = 0; c < m; ++c)
                if (group[c] == keep) cross += strength[b][c] + strength[c][b];
        }
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "posed %s, but the %zu posed scans beyond meet %s on too little to fix the plan in both "
                      "directions (%.0f samples, %.0f needed): its place against them is not held",
                      with.empty() ? "alone" : ("with " + with + " only").c_str(), count[keep],
                      with.empty() ? "it" : "them", smallest(cross), HOLD_MIN_STRENGTH);
        work[posed[a]].registered = false;
        reasons[posed[a]] = buf;
    }
}

/// 4. Every registered scan's full-resolution points against the other registered scans' (in the common frame,
/// relative to the reference's origin), and against themselves (the noise floor).
void measureResiduals(const RegisterConfig& cfg, const std::vector<PointCloud>& scans, const std::vector<Working>& work,
                      std::vector<OverlapResidual>& residual, std::vector<OverlapResidual>& noise) {
    std::vector<std::vector<glm::dvec3>> pts(scans.size());
    for (size_t i = 0; i < scans.size(); ++i) {
        if (!work[i].registered) continue;
        const glm::dmat4 m = work[i].current * reg::rigid(glm::dmat3(1.0), -work[i].sample.origin);
        pts[i].reserve(scans[i].positions.size());
        for (const auto& p : scans[i].positions) pts[i].push_back(reg::apply(m, scans[i].origin + glm::dvec3(p)));
    }
    for (size_t i = 0; i < scans.size(); ++i) {
        if (pts[i].empty()) continue;
        glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
        for (const auto& p : pts[i]) lo = glm::min(lo, p), hi = glm::max(hi, p);
        lo -= cfg.residual.radius, hi += cfg.residual.radius;
        auto inside = [&](const glm::dvec3& p) {
            return glm::all(glm::greaterThanEqual(p, lo)) && glm::all(glm::lessThanEqual(p, hi));
        };
        size_t count = 0;
        for (size_t j = 0; j < scans.size(); ++j)
            if (j != i)
                for (const auto& p : pts[j]) count += inside(p);
        if (count == 0) continue;
        const size_t stride = std::max<size_t>(1, (count + cfg.residualTargetPoints - 1) / cfg.residualTargetPoints);
        std::vector<glm::dvec3> others;
        others.reserve(count / stride + 1);
        size_t k = 0;
        for (size_t j = 0; j < scans.size(); ++j)
            if (j != i)
                for (const auto& p : pts[j])
                    if (inside(p) && k++ % stride == 0) others.push_back(p);
        const size_t n = others.size();
        residual[i] =
            overlapResidual(cfg.residual, IcpTarget(std::move(others), std::vector<glm::vec3>(n)), pts[i], false);
        const size_t own = pts[i].size();
        noise[i] = overlapResidual(cfg.residual, IcpTarget(pts[i], std::vector<glm::vec3>(own)), pts[i], true);
    }
}

} // namespace

Result<Registration> registerScans(Context& ctx, const RegisterConfig& asked, const std::vector<PointCloud>& scans) {
    ScopedTimer timer(ctx, "register");
    WS_TRY(checkRegisterConfig(asked));
    if (scans.size() < 2)
        return Error::badInput("registration needs at least two scans, got " + std::to_string(scans.size()));
    PhaseClock clock;

    // 1. Every scan's samples and levelling.
    auto prepared = prepareScans(ctx, asked, scans, clock);
    if (!prepared) return prepared.error();
    std::vector<Working> work = std::move(*prepared);
    // The pairs reach as far beyond the match distance as the sparsest scan's samples lie beyond the voxel.
    RegisterConfig cfg = asked;
    if (cfg.reachFromSpacing)
        for (const auto& w : work)
            cfg.icp.planeReach = std::max(cfg.icp.planeReach, w.sample.spacing - cfg.sample.voxelSize);

    // 2. The map grows scan by scan: passes over the pending scans while a pass adds one.
    std::vector<std::string> reasons(scans.size());
    for (size_t i = 1; i < work.size(); ++i)
        if (!work[i].level) reasons[i] = work[i].levelError;
    std::vector<Try> tries(scans.size());
    Registration out;
    SampleMap map(cfg.sample.voxelSize);
    map.add(work[0].sample, work[0].current);
    auto target = std::make_unique<IcpTarget>(map.points, map.normals);
    size_t done = 1;
    auto accept = [&](size_t i, const Try& t) {
        work[i].current = t.icp.transform;
        work[i].registered = true;
        map.add(work[i].sample, work[i].current);
        target = std::make_unique<IcpTarget>(map.points, map.normals);
        ctx.progress("register", 0.2 + 0.6 * double(++done) / double(scans.size()));
    };
    if (cfg.approximatePoses && !cfg.poseGraph) {
        WS_TRY(jointScans(ctx, cfg, work, clock));
        for (size_t i = 0; i < work.size(); ++i) {
            tries[i].any = work[i].registered;
            if (!work[i].registered && work[i].level) reasons[i] = work[i].refusal;
        }
    } else if (cfg.approximatePoses) {
        WS_TRY(graphScans(ctx, cfg, work, tries, reasons, clock, out));
    } else {
        for (bool added = true; added;) {
            added = false;
            for (size_t i = 1; i < work.size(); ++i) {
                if (work[i].registered || !work[i].level) continue;
                Try t = tryScan(cfg, map, *target, work[i], work[i].pre, clock);
                tries[i] = t;
                reasons[i] = rejection(cfg, t);
                if (!reasons[i].empty()) continue;
                accept(i, t);
                added = true;
                if (ctx.isCancelled()) return Error::cancelled();
            }
        }
    }

    // 3. Every registered scan refined against all the others, from where it lies (the reference stays put).
    WS_TRY(refineScans(ctx, cfg, work, tries, reasons, clock));

    // 3b. No pose that another station saw through.
    std::vector<FreeSpaceVerdict> freeSpace(scans.size());
    if (cfg.checkFreeSpace) {
        freeSpace = verifyFreeSpace(cfg, work, reasons);
        // The scans left refined and checked once more without the refused ones: an overlap that lay on a refused
        // scan holds nothing.
        if (std::any_of(freeSpace.begin(), freeSpace.end(), [](const FreeSpaceVerdict& v) { return v.refused; })) {
            RegisterConfig once = cfg;
            once.refineSweeps = 1;
            WS_TRY(refineScans(ctx, once, work, tries, reasons, clock));
        }
    }

    // 3c. No group of posed scans that the others do not hold.
    verifyHeldTogether(cfg, work, reasons);

    // 4. The full-resolution residuals on the overlaps, and each scan's noise floor.
    double t4 = nowSeconds();
    std::vector<OverlapResidual> residual(scans.size()), noise(scans.size());
    measureResiduals(cfg, scans, work, residual, noise);
    ctx.addTiming("register: residual", nowSeconds() - t4);

    // 5. Poses in file coordinates: world = o0 + W (x − oi).
    out.voxelSize = cfg.sample.voxelSize;
    for (size_t i = 0; i < work.size(); ++i) {
        ScanPose p;
        p.source = scans[i].source;
        p.registered = work[i].registered;
        p.reason = p.registered ? std::string() : reasons[i];
        if (!p.registered && p.reason.empty()) p.reason = "not registered";
        if (work[i].level)
            p.heldPose = reg::rigid(glm::dmat3(1.0), work[0].sample.origin) * work[i].current *
                         reg::rigid(glm::dmat3(1.0), -work[i].sample.origin);
        if (p.registered) p.pose = p.heldPose;
        p.overlap = tries[i].icp.overlap;
        p.wallOverlap = tries[i].icp.wallOverlap;
        p.constraint = tries[i].icp.constraint;
        p.rms = tries[i].icp.rms;
        p.iterations = tries[i].icp.iterations;
        p.converged = i == 0 ? true : tries[i].icp.converged;
        p.tiltDeg = work[i].level ? work[i].level->tiltDeg : 0;
        p.coarseScore = tries[i].coarseScore;
        p.samples = work[i].sample.points.size();
        p.residual = residual[i];
        p.noise = noise[i];
        p.freeSpace = freeSpace[i];
        out.scans.push_back(std::move(p));
    }
    ctx.addTiming("register: sample", clock.sample);
    ctx.addTiming("register: level", clock.level);
    ctx.addTiming("register: coarse", clock.coarse);
    ctx.addTiming("register: icp", clock.icp);
    ctx.addTiming("register: refine", clock.refine);
    ctx.progress("register", 1.0);
    return out;
}

} // namespace host
