// The registration's orchestration (register.h): sample and level every scan, then grow the map scan by scan (coarse
// hypotheses, each refined by ICP), then refine every scan against all the others.
#include "register/register.h"

#include "core/context.h"
#include "register/linalg.h"
#include "register/working.h"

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

using namespace register_detail;

namespace {

/// With approximate poses, heights are searched this far (metres): less than a storey, so a floor never meets the
/// ceiling below it.
constexpr double APPROXIMATE_HEIGHT = 1.5;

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

/// 3. Every registered scan refined against all the others, from where it lies (the reference stays put).
Status refineScans(Context& ctx, const RegisterConfig& cfg, std::vector<Working>& work, std::vector<Try>& tries,
                   std::vector<std::string>& reasons, PhaseClock& clock) {
    const double t0 = nowSeconds();
    IcpConfig fine = fineConfig(cfg);
    // The stations' turns agreed all together (jointYaw): refined one by one, each would turn alone again.
    if (cfg.approximatePoses && !cfg.poseGraph && cfg.jointYaw) fine.lockYaw = true;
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
        in[i].returns = transformed(work[i].sample.bare, work[i].current);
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
/// planeReach on the plane); the pairs' plan normals summed as Σ n nᵀ (2 × 2, in samples), and their Σ n_z². Groups
/// merge while the sum between two of them fixes the plan in both directions and the height (the smaller eigenvalue
/// and Σ n_z² each ≥ HOLD_MIN_STRENGTH); the largest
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
    // strength[a][b]: Σ n nᵀ (xx, xy, yy, and zz) of a's samples paired on b, scaled to all of a's samples.
    std::vector<std::vector<glm::dvec4>> strength(m, std::vector<glm::dvec4>(m, glm::dvec4(0.0)));
    tbb::parallel_for(size_t(0), m, [&](size_t a) {
        const size_t stride = std::max<size_t>(1, pts[a].size() / HOLD_SAMPLES);
        for (size_t b = 0; b < m; ++b) {
            if (b == a || glm::any(glm::greaterThan(lo[a], hi[b] + reach)) ||
                glm::any(glm::greaterThan(lo[b], hi[a] + reach)))
                continue;
            glm::dvec4 sum(0.0);
            for (size_t i = 0; i < pts[a].size(); i += stride) {
                const int64_t j = tree[b]->nearest(pts[a][i], reach);
                if (j < 0) continue;
                const glm::dvec3 n(tree[b]->normals()[size_t(j)]);
                if (glm::dot(glm::dvec3(nrm[a][i]), n) < cosMax) continue;
                const glm::dvec3 off = pts[a][i] - tree[b]->points()[size_t(j)];
                if (glm::dot(off, off) > d * d && std::fabs(glm::dot(off, n)) > d / 2) continue;
                sum += glm::dvec4(n.x * n.x, n.x * n.y, n.y * n.y, n.z * n.z);
            }
            strength[a][b] = sum * double(stride);
        }
    });
    // The weaker of the plan's smaller eigenvalue and the height's: a group whose pairs with the others are walls
    // alone holds in the plan but not in height (at 300 k points the mezzanine's two stations, whose floors pair only
    // with each other, were posed 0.12 m off in height, their walls on the others').
    auto smallest = [](const glm::dvec4& s) {
        const double t = 0.5 * (s.x + s.z), q = std::sqrt(0.25 * (s.x - s.z) * (s.x - s.z) + s.y * s.y);
        return std::min(t - q, s.w);
    };
    std::vector<size_t> group(m);
    for (size_t a = 0; a < m; ++a) group[a] = a;
    for (bool merged = true; merged;) {
        merged = false;
        for (size_t ga = 0; ga < m && !merged; ++ga)
            for (size_t gb = ga + 1; gb < m && !merged; ++gb) {
                glm::dvec4 cross(0.0);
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
        glm::dvec4 cross(0.0);
        for (size_t b = 0; b < m; ++b) {
            if (b != a && group[b] == group[a]) with += (with.empty() ? "" : ", ") + work[posed[b]].sample.source;
            if (group[b] != group[a]) continue;
            for (size_t c = 0; c < m; ++c)
                if (group[c] == keep) cross += strength[b][c] + strength[c][b];
        }
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "posed %s, but the %zu posed scans beyond meet %s on too little to fix the plan in both "
                      "directions and the height (%.0f samples, %.0f needed): its place against them is not held",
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

    // 3b. No pose that another station saw through, judged among the scans held together (3c) only: a group of scans
    // that fit each other and nothing else says nothing about where the others lie. At 300 k points on the office
    // (seed 21) room D's two stations, fitting each other 0.38 m off, conflicted with the corridor's station 6, right
    // to 2 mm: 6 conflicted on the larger fraction of its samples and was refused first, 8 and 9 then by the
    // hold-together check.
    std::vector<FreeSpaceVerdict> freeSpace(scans.size());
    if (cfg.checkFreeSpace) {
        verifyHeldTogether(cfg, work, reasons);
        const double t3 = nowSeconds();
        freeSpace = verifyFreeSpace(cfg, work, reasons);
        ctx.addTiming("register: free space", nowSeconds() - t3);
        // The scans left refined and checked once more without the refused ones: an overlap that lay on a refused
        // scan holds nothing.
        if (std::any_of(freeSpace.begin(), freeSpace.end(), [](const FreeSpaceVerdict& v) { return v.refused; })) {
            RegisterConfig once = cfg;
            once.refineSweeps = 1;
            WS_TRY(refineScans(ctx, once, work, tries, reasons, clock));
        }
    }

    // 3c. No group of posed scans that the others do not hold.
    const double t3c = nowSeconds();
    verifyHeldTogether(cfg, work, reasons);
    ctx.addTiming("register: held together", nowSeconds() - t3c);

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
