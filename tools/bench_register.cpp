// bench_register: registration accuracy and time on the office's stations and on PCL's two room scans.
//   1. office-small, each station's cloud moved off its place by a random rigid perturbation (up to 10° of yaw, 2° of
//      tilt and 1 m, seed 20 or BENCH_SEED) and registered with approximatePoses; the recovered poses against the
//      perturbations, up to the one motion of the whole set (the reference's frame, levelled): the worst angle and
//      shift at a scanner.
//   2. ../shared/data/scans/pcl_room (when present): overlap, residual RMS, yaw and shift of the second scan.
// Usage: bench_register [POINTS] (default 300000 for the office). For exploring the thresholds: BENCH_GLOBAL=1 (every
// yaw and shift, no approximate poses), BENCH_MIN_OVERLAP, BENCH_MIN_CONSTRAINT, BENCH_END_DISTANCE (metres),
// BENCH_SCALE (the perturbation's scale; 0 = the true poses), BENCH_GRAPH=1 (the pose graph instead of the growth one
// by one; WALKSCAN_GRAPH_DEBUG=1 prints its edges), BENCH_NO_JOINT_YAW=1 (RegisterConfig::jointYaw off). The room
// pair: BENCH_ROOM_VOXEL, BENCH_ROOM_END (the registration's
// voxel and final match distance), BENCH_ROOM_WRITE=DIR (walkscan's pose of scan 2 into scan 1, for bench_register_pcl
// --init), BENCH_ROOM_ONLY=1 (no office), BENCH_ROOM_SCALE=1 (scan 2 scaled by 0.990–1.010 and registered again),
// BENCH_ROOM_POSE=FILE (score that pose instead: one of bench_register_pcl's), BENCH_ROOM_FULL=M (then a point-to-plane
// ICP on the full-resolution points to a match distance of M metres), BENCH_ROOM_ELEVATION=K (both scans' elevation
// angles about their scanners stretched by 1 + K before the registration: a scanner's angular error undone),
// BENCH_ROOM_PROFILE=1 (each scan's floor and ceiling height against the distance from its own scanner),
// BENCH_ROOM_PATCHES=L (the scans compared plane by plane on cubes of L/2, L and 2L metres; BENCH_ROOM_PATCH_LIST=1
// lists every cube), BENCH_ROOM_BAND=1 (the residual of the points both scanners saw within 5, 10 and 20° of their
// horizon).
#include "core/context.h"
#include "io/scan_reader.h"
#include "register/linalg.h"
#include "register/register.h"
#include "scenes/scenes.h"
#include "walkscan/version.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <string>

namespace {

constexpr double DEG = M_PI / 180.0;

using host::reg::apply;
using host::reg::rotationAngleDeg;

glm::dmat4 perturbation(std::mt19937_64& rng, const glm::dvec3& pivot, double maxYawDeg, double maxTiltDeg,
                        double maxShift) {
    std::uniform_real_distribution<double> u(-1, 1), u01(0, 1);
    const double yaw = maxYawDeg * u(rng) * DEG, tilt = maxTiltDeg * u01(rng) * DEG, axis = M_PI * u(rng);
    const glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
    const glm::dvec3 shift = dir * (maxShift * u01(rng));
    glm::dmat4 m = glm::translate(glm::dmat4(1.0), pivot + shift);
    m = glm::rotate(m, tilt, glm::dvec3(std::cos(axis), std::sin(axis), 0));
    m = glm::rotate(m, yaw, glm::dvec3(0, 0, 1));
    return glm::translate(m, -pivot);
}

int office(size_t points) {
    host::Context ctx;
    auto scene = scenes::loadPreset(ctx, "office-small");
    if (!scene) return std::fprintf(stderr, "%s\n", scene.error().message.c_str()), 1;
    scenes::ScanConfig sc;
    sc.targetPoints = points;
    auto scan = scenes::scanScene(ctx, sc, *scene);
    if (!scan) return std::fprintf(stderr, "%s\n", scan.error().message.c_str()), 1;
    const char* seed = std::getenv("BENCH_SEED");
    std::mt19937_64 rng(seed ? std::strtoull(seed, nullptr, 10) : 20);
    std::vector<glm::dmat4> perturb;
    std::vector<host::PointCloud> clouds;
    for (size_t s = 0; s < scan->stations.size(); ++s) {
        const glm::dvec3 station = scan->cloud.origin + scan->stations[s].position;
        const double k = std::getenv("BENCH_SCALE") ? std::atof(std::getenv("BENCH_SCALE")) : 1.0;
        perturb.push_back(perturbation(rng, station, 10 * k, 2 * k, 1 * k));
        host::PointCloud c;
        c.source = "station_" + std::to_string(s);
        const glm::dvec3 moved = apply(perturb.back(), station);
        c.origin = glm::round(moved);
        c.scannerOrigins = {moved};
        for (size_t i = scan->stationBegin[s]; i < scan->stationBegin[s + 1]; ++i)
            c.positions.push_back(
                glm::vec3(apply(perturb.back(), scan->cloud.origin + glm::dvec3(scan->cloud.positions[i])) - c.origin));
        c.station.assign(c.positions.size(), 0);
        clouds.push_back(std::move(c));
    }
    if (std::getenv("BENCH_SPACING")) {
        host::Context sctx;
        for (const auto& c : clouds) {
            auto sm = host::sampleScan(sctx, host::SampleConfig{}, c);
            if (sm)
                std::printf("  %s: %zu points, %zu samples, spacing %.1f mm\n", c.source.c_str(), c.size(),
                            sm->points.size(), 1000 * sm->spacing);
        }
        return 0;
    }
    host::RegisterConfig cfg;
    cfg.approximatePoses = std::getenv("BENCH_GLOBAL") == nullptr;
    cfg.poseGraph = std::getenv("BENCH_GRAPH") != nullptr;
    if (const char* v = std::getenv("BENCH_MIN_OVERLAP")) cfg.minOverlap = cfg.minWallOverlap = std::atof(v);
    if (const char* v = std::getenv("BENCH_MIN_CONSTRAINT")) cfg.minConstraint = std::atof(v);
    if (const char* v = std::getenv("BENCH_END_DISTANCE")) cfg.icp.endDistance = std::atof(v);
    cfg.reachFromSpacing = std::getenv("BENCH_NO_REACH") == nullptr;
    cfg.checkFreeSpace = std::getenv("BENCH_NO_FREE_SPACE") == nullptr;
    cfg.jointYaw = std::getenv("BENCH_NO_JOINT_YAW") == nullptr;
    host::Context rctx;
    auto reg = host::registerScans(rctx, cfg, clouds);
    if (!reg) return std::fprintf(stderr, "%s\n", reg.error().message.c_str()), 1;
    std::printf("office-small, %zu stations, %zu points\n", clouds.size(), scan->cloud.size());
    for (const auto& t : rctx.timings()) std::printf("  %-18s %.2f s\n", t.stage.c_str(), t.seconds);
    // The recovered poses against the truth up to the one motion of the whole set: that of the first registered scan.
    size_t first = 0;
    while (first + 1 < clouds.size() && !reg->scans[first].registered) ++first;
    const glm::dmat4 gInv = glm::inverse(reg->scans[first].pose * perturb[first]);
    // The same up to the one motion that fits every registered scanner best (plan Procrustes and the mean height:
    // the set's own motion is no scan's error, and anchoring it on one scan adds that scan's error to every other).
    {
        std::vector<glm::dvec3> at, truth;
        for (size_t s = 0; s < clouds.size(); ++s) {
            if (!reg->scans[s].registered) continue;
            const glm::dvec3 st = scan->cloud.origin + scan->stations[s].position;
            at.push_back(apply(reg->scans[s].pose * perturb[s], st));
            truth.push_back(st);
        }
        const glm::dmat4 fit = host::reg::bestPlanMotion(at, truth);
        double fa = 0, fs = 0;
        for (size_t s = 0; s < clouds.size(); ++s) {
            if (!reg->scans[s].registered) continue;
            const glm::dmat4 e = fit * reg->scans[s].pose * perturb[s];
            const glm::dvec3 st = scan->cloud.origin + scan->stations[s].position;
            fa = std::max(fa, rotationAngleDeg(glm::dmat3(e)));
            fs = std::max(fs, glm::length(apply(e, st) - st));
        }
        std::printf("  up to the best-fitting motion of the set: worst %.4f deg, %.2f mm\n", fa, 1000 * fs);
        // Per station, registered or not: where the registration held it (a refused one's last pose, never applied)
        // against the truth, and the acceptance's figures. The frame: the motion of the station that the most others
        // agree with (within 2 cm at their scanners), so one wrong station does not bias every other's figure.
        size_t anchor = 0, agreeing = 0;
        for (size_t c = 0; c < clouds.size(); ++c) {
            const glm::dmat4 g = glm::inverse(reg->scans[c].heldPose * perturb[c]);
            size_t k = 0;
            for (size_t s = 0; s < clouds.size(); ++s) {
                const glm::dvec3 st = scan->cloud.origin + scan->stations[s].position;
                k += glm::length(apply(g * reg->scans[s].heldPose * perturb[s], st) - st) < 0.02;
            }
            if (k > agreeing) agreeing = k, anchor = c;
        }
        const glm::dmat4 frame = glm::inverse(reg->scans[anchor].heldPose * perturb[anchor]);
        std::printf("  per station against the frame of station %zu, with which %zu stations agree within 2 cm:\n",
                    anchor, agreeing);
        std::printf("  station  result    angle_deg   shift_mm  overlap  walls  constraint  free-space  reason\n");
        for (size_t s = 0; s < clouds.size(); ++s) {
            const auto& p = reg->scans[s];
            const glm::dmat4 e = frame * p.heldPose * perturb[s];
            const glm::dvec3 st = scan->cloud.origin + scan->stations[s].position;
            char fsText[48];
            std::snprintf(fsText, sizeof fsText, "%.1f%%/%zu", 100 * p.freeSpace.conflict,
                          p.freeSpace.conflicts + p.freeSpace.agreeing);
            std::printf("  %7zu  %-8s %10.4f %10.1f  %6.1f%% %5.1f%%  %10.4f  %10s  %.100s\n", s,
                        p.registered ? "posed" : "refused", rotationAngleDeg(glm::dmat3(e)),
                        1000 * glm::length(apply(e, st) - st), 100 * p.overlap, 100 * p.wallOverlap, p.constraint,
                        fsText, p.reason.c_str());
        }
    }
    double worstAngle = 0, worstShift = 0;
    size_t registered = 0;
    for (size_t s = 0; s < clouds.size(); ++s) {
        const auto& p = reg->scans[s];
        if (!p.registered) {
            std::printf("  %s: not registered: %s\n", p.source.c_str(), p.reason.c_str());
            continue;
        }
        ++registered;
        const glm::dmat4 e = gInv * p.pose * perturb[s];
        const glm::dvec3 st = scan->cloud.origin + scan->stations[s].position;
        const double angle = rotationAngleDeg(glm::dmat3(e)), shift = glm::length(apply(e, st) - st);
        worstAngle = std::max(worstAngle, angle);
        worstShift = std::max(worstShift, shift);
        const glm::dmat4& q = perturb[s];
        const glm::dvec3 ev = apply(e, st) - st;
        std::printf("  %s: %.4f deg, %.2f mm at its scanner (%.3f %.3f %.3f m); overlap %.1f %%, rms %.2f mm (given: "
                    "yaw %.2f deg, shift %.3f %.3f %.3f m)\n",
                    p.source.c_str(), angle, 1000 * shift, ev.x, ev.y, ev.z, 100 * p.overlap, 1000 * p.rms,
                    std::atan2(q[0][1], q[0][0]) / DEG, apply(q, st).x - st.x, apply(q, st).y - st.y,
                    apply(q, st).z - st.z);
    }
    if (cfg.poseGraph)
        std::printf("  pose graph: %zu pairs, %zu with a fitting candidate, %zu chosen; worst chosen edge %.2f mm, "
                    "%.4f deg\n",
                    reg->graphPairs, reg->graphEdges, reg->graphChosen, 1000 * reg->graphWorstShift,
                    reg->graphWorstAngleDeg);
    std::printf("  registered %zu of %zu; worst %.4f deg, %.2f mm\n", registered, clouds.size(), worstAngle,
                1000 * worstShift);
    return 0;
}

/// The points of cloud `k` in world coordinates under `m`.
std::vector<glm::dvec3> worldPoints(const std::vector<host::PointCloud>& clouds, size_t k, const glm::dmat4& m) {
    std::vector<glm::dvec3> out;
    for (const auto& p : clouds[k].positions) out.push_back(apply(m, clouds[k].origin + glm::dvec3(p)));
    return out;
}

/// BENCH_ROOM_FULL: a point-to-plane ICP on the full-resolution points (normals by PCA within 8 cm, facing the scanner
/// at each file's origin) from `rel`, to a match distance of `endDistance` metres; `rel` moved to its result.
void fullResolutionIcp(const std::vector<host::PointCloud>& clouds, double endDistance, glm::dmat4& rel) {
    auto world = [&](size_t k, const glm::dmat4& m) { return worldPoints(clouds, k, m); };
    auto withNormals = [&](size_t k, const glm::dmat4& m, std::vector<glm::dvec3>& pts, std::vector<glm::vec3>& ns) {
        const auto all = world(k, m);
        const host::IcpTarget tree(all, std::vector<glm::vec3>(all.size()));
        const glm::dvec3 eye = apply(m, glm::dvec3(0.0));
        std::vector<uint32_t> nb;
        for (const auto& p : all) {
            nb.clear();
            tree.within(p, 0.08, nb);
            if (nb.size() < 8) continue;
            glm::dvec3 c(0.0);
            for (auto j : nb) c += tree.points()[j];
            c /= double(nb.size());
            std::array<double, 9> cov{};
            for (auto j : nb) {
                const glm::dvec3 d = tree.points()[j] - c;
                for (int r = 0; r < 3; ++r)
                    for (int q = 0; q < 3; ++q) cov[size_t(3 * r + q)] += d[r] * d[q];
            }
            glm::dvec3 n = host::reg::smallestEigenvector(cov);
            if (glm::dot(n, eye - p) < 0) n = -n;
            pts.push_back(p);
            ns.push_back(glm::vec3(n));
        }
    };
    std::vector<glm::dvec3> tp, sp;
    std::vector<glm::vec3> tn, sn;
    withNormals(0, glm::dmat4(1.0), tp, tn);
    withNormals(1, rel, sp, sn);
    host::IcpConfig ic;
    ic.startDistance = 0.1;
    ic.endDistance = endDistance;
    const host::IcpTarget full(tp, tn);
    const auto r = host::icpPointToPlane(ic, full, sp, sn, glm::dmat4(1.0));
    std::printf("  full-resolution ICP to %.3f m: rms %.2f mm, overlap %.1f %%, %d iterations, converged %d, "
                "turned %.4f deg, moved %.2f mm\n",
                ic.endDistance, 1000 * r.rms, 100 * r.overlap, r.iterations, int(r.converged),
                rotationAngleDeg(glm::dmat3(r.transform)), 1000 * glm::length(glm::dvec3(r.transform[3])));
    rel = r.transform * rel;
}

/// BENCH_ROOM_SCALE: is scan 2 scaled against scan 1 (a range bias or a scale in one scanner's calibration)? Scan 2
/// scaled about its file origin by 0.990–1.010, registered again from `rel` (point-to-plane ICP on the 5 cm samples),
/// then the full-resolution residual on the overlap. Returns the exit code.
int scaleSweep(const std::vector<host::PointCloud>& clouds, const glm::dmat4& rel) {
    auto world = [&](size_t k, const glm::dmat4& m) { return worldPoints(clouds, k, m); };
    host::Context sctx;
    auto s0 = host::sampleScan(sctx, host::SampleConfig{}, clouds[0]);
    if (!s0) return std::fprintf(stderr, "%s\n", s0.error().message.c_str()), 1;
    std::vector<glm::dvec3> t0pts;
    for (const auto& p : s0->points) t0pts.push_back(p + s0->origin);
    const host::IcpTarget sampleTarget(t0pts, s0->normals);
    const auto full0 = world(0, glm::dmat4(1.0));
    const host::IcpTarget fullTarget(full0, std::vector<glm::vec3>(full0.size()));
    for (int k = -10; k <= 10; ++k) {
        const double scale = 1 + 0.001 * k;
        host::PointCloud c = clouds[1];
        for (auto& p : c.positions) p = glm::vec3(glm::dvec3(p) * scale + c.origin * (scale - 1));
        auto s1 = host::sampleScan(sctx, host::SampleConfig{}, c);
        if (!s1) return std::fprintf(stderr, "%s\n", s1.error().message.c_str()), 1;
        std::vector<glm::dvec3> src;
        for (const auto& p : s1->points) src.push_back(p + s1->origin);
        host::IcpConfig ic;
        ic.startDistance = 0.2;
        const auto r = host::icpPointToPlane(ic, sampleTarget, src, s1->normals, rel);
        std::vector<glm::dvec3> w;
        for (const auto& p : c.positions) w.push_back(apply(r.transform, c.origin + glm::dvec3(p)));
        const auto res = host::overlapResidual(host::ResidualConfig{}, fullTarget, w, false);
        std::printf("  scale %.3f: sample rms %.2f mm, overlap %.1f %%; full resolution rms %.2f mm (%.1f %%), "
                    "walls %.2f mm (%zu)\n",
                    scale, 1000 * r.rms, 100 * r.overlap, 1000 * res.rms, 100 * res.inlierFraction, 1000 * res.wallRms,
                    res.wallPoints);
    }
    return 0;
}

/// BENCH_ROOM_PATCHES=L: the two scans compared plane by plane. Cubes of L metres that hold a plane in both scans
/// (each scan's own PCA: thickness ≤ 10 % of the width, spread both ways), per cube each scan's RMS about its own
/// plane (the noise at that scale), scan 2's points on scan 1's plane, the offset of scan 2's plane from scan 1's at
/// scan 1's centroid and the angle between them.
void planePatches(const std::vector<glm::dvec3>& w0, const std::vector<glm::dvec3>& w1, double cube) {
    struct Acc {
        std::vector<glm::dvec3> p[2];
    };
    std::map<std::array<long, 3>, Acc> cells;
    auto key = [&](const glm::dvec3& p) {
        return std::array<long, 3>{long(std::floor(p.x / cube)), long(std::floor(p.y / cube)),
                                   long(std::floor(p.z / cube))};
    };
    for (const auto& p : w0) cells[key(p)].p[0].push_back(p);
    for (const auto& p : w1) cells[key(p)].p[1].push_back(p);
    struct Fit {
        glm::dvec3 c{0.0}, n{0.0};
        double rms = 0, ev[3]{};
        bool ok = false;
    };
    auto fit = [&](const std::vector<glm::dvec3>& pts) {
        Fit f;
        if (pts.size() < 30) return f;
        for (const auto& p : pts) f.c += p;
        f.c /= double(pts.size());
        std::array<double, 9> cov{};
        for (const auto& p : pts) {
            const glm::dvec3 d = p - f.c;
            for (int r = 0; r < 3; ++r)
                for (int q = 0; q < 3; ++q) cov[size_t(3 * r + q)] += d[r] * d[q];
        }
        f.n = host::reg::smallestEigenvector(cov);
        // in-plane spread: the eigenvalues of the covariance projected on the plane
        glm::dvec3 u = std::fabs(f.n.z) < 0.9 ? glm::normalize(glm::cross(f.n, glm::dvec3(0, 0, 1)))
                                              : glm::normalize(glm::cross(f.n, glm::dvec3(1, 0, 0)));
        const glm::dvec3 v = glm::cross(f.n, u);
        double suu = 0, svv = 0, suv = 0, snn = 0;
        for (const auto& p : pts) {
            const glm::dvec3 d = p - f.c;
            const double a = glm::dot(d, u), b = glm::dot(d, v), c = glm::dot(d, f.n);
            suu += a * a, svv += b * b, suv += a * b, snn += c * c;
        }
        const double m = double(pts.size());
        suu /= m, svv /= m, suv /= m, snn /= m;
        const double tr = suu + svv, det = suu * svv - suv * suv, disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
        f.ev[0] = snn, f.ev[1] = tr / 2 - disc, f.ev[2] = tr / 2 + disc;
        f.rms = std::sqrt(snn);
        f.ok = f.ev[1] >= 0.1 * f.ev[2] && f.rms <= 0.1 * std::sqrt(f.ev[2]);
        return f;
    };
    struct Patch {
        glm::dvec3 c, n;
        double off, ang, rms0, rms1, cross;
        size_t n0, n1;
        bool wall;
    };
    std::vector<Patch> patches;
    for (const auto& [k, a] : cells) {
        const Fit f0 = fit(a.p[0]), f1 = fit(a.p[1]);
        if (!f0.ok || !f1.ok) continue;
        const double ang = std::acos(std::min(1.0, std::fabs(glm::dot(f0.n, f1.n)))) / DEG;
        if (ang > 5) continue;
        double cross = 0;
        for (const auto& p : a.p[1]) cross += glm::dot(p - f0.c, f0.n) * glm::dot(p - f0.c, f0.n);
        cross = std::sqrt(cross / double(a.p[1].size()));
        patches.push_back({f0.c, f0.n, glm::dot(f1.c - f0.c, f0.n), ang, f0.rms, f1.rms, cross, a.p[0].size(),
                           a.p[1].size(), std::fabs(f0.n.z) < 0.3});
    }
    for (int walls = 0; walls < 2; ++walls) {
        double s0 = 0, s1 = 0, so = 0, sc = 0, sa = 0;
        size_t m = 0, pts = 0;
        for (const auto& p : patches) {
            if (walls && !p.wall) continue;
            s0 += p.rms0 * p.rms0, s1 += p.rms1 * p.rms1, so += p.off * p.off, sc += p.cross * p.cross,
                sa += p.ang * p.ang, ++m, pts += p.n1;
        }
        if (!m) continue;
        std::printf(
            "  patches of %.2f m (%s): %zu (%zu scan-2 points); own rms about the patch's plane: scan1 %.2f mm, "
            "scan2 %.2f mm; scan 2 on scan 1's plane %.2f mm; plane offsets rms %.2f mm, angles rms %.3f deg\n",
            cube, walls ? "walls" : "all", m, pts, 1000 * std::sqrt(s0 / m), 1000 * std::sqrt(s1 / m),
            1000 * std::sqrt(sc / m), 1000 * std::sqrt(so / m), std::sqrt(sa / m));
    }
    if (std::getenv("BENCH_ROOM_PATCH_LIST"))
        for (const auto& p : patches)
            std::printf("    patch %.2f %.2f %.2f n %.2f %.2f %.2f: off %.2f mm ang %.2f deg own %.2f/%.2f cross %.2f "
                        "(%zu/%zu)\n",
                        p.c.x, p.c.y, p.c.z, p.n.x, p.n.y, p.n.z, 1000 * p.off, p.ang, 1000 * p.rms0, 1000 * p.rms1,
                        1000 * p.cross, p.n0, p.n1);
}

/// BENCH_ROOM_PROFILE=1: each scan in its own file frame (scanner at the origin): the ceiling's and the floor's height
/// against the horizontal distance from the scanner (medians per 0.25 m ring: a tilt of the scanner averages out over
/// the azimuths the ring holds).
void heightProfiles(const std::vector<host::PointCloud>& clouds) {
    for (size_t k = 0; k < clouds.size(); ++k) {
        for (int ceiling = 0; ceiling < 2; ++ceiling) {
            std::map<int, std::vector<double>> rings;
            for (const auto& q : clouds[k].positions) {
                const glm::dvec3 p = clouds[k].origin + glm::dvec3(q);
                if (ceiling ? (p.z < 1.45 || p.z > 1.9) : (p.z < -1.55 || p.z > -1.15)) continue;
                rings[int(std::floor(std::hypot(p.x, p.y) / 0.25))].push_back(p.z);
            }
            std::printf("  scan %zu %s height (mm) by distance from its scanner:", k + 1,
                        ceiling ? "ceiling" : "floor");
            for (auto& [r, zs] : rings) {
                if (zs.size() < 50) continue;
                std::nth_element(zs.begin(), zs.begin() + long(zs.size() / 2), zs.end());
                std::printf(" %.2f:%.1f(%zu)", 0.25 * (r + 0.5), 1000 * zs[zs.size() / 2], zs.size());
            }
            std::printf("\n");
        }
    }
}

/// BENCH_ROOM_ELEVATION=K: both scans' elevation angles (about the scanner at the file origin) scaled by 1 + K before
/// anything else: a scanner that squeezes its beams toward the horizon by the fraction K is undone.
void scaleElevations(std::vector<host::PointCloud>& clouds, double k) {
    for (auto& c : clouds)
        for (auto& q : c.positions) {
            const glm::dvec3 p = c.origin + glm::dvec3(q);
            const double r = std::hypot(p.x, p.y), range = glm::length(p);
            if (range <= 0) continue;
            const double e = std::atan2(p.z, r) * (1 + k), rn = range * std::cos(e);
            const glm::dvec3 out = r > 0 ? glm::dvec3(p.x / r * rn, p.y / r * rn, range * std::sin(e))
                                         : glm::dvec3(0, 0, range * std::sin(e));
            q = glm::vec3(out - c.origin);
        }
}

/// BENCH_ROOM_POSE: a pose file of scan 2 into scan 1's frame (as bench_register_pcl writes them) into `rel`; false
/// with a message when it cannot be read.
bool readPose(const char* file, glm::dmat4& rel) {
    FILE* f = std::fopen(file, "r");
    if (!f) return std::fprintf(stderr, "%s: cannot read\n", file), false;
    char line[512];
    int r = 0;
    while (r < 4 && std::fgets(line, sizeof line, f)) {
        if (line[0] == '#') continue;
        double v[4];
        if (std::sscanf(line, "%lf %lf %lf %lf", &v[0], &v[1], &v[2], &v[3]) != 4) break;
        for (int c = 0; c < 4; ++c) rel[c][r] = v[c];
        ++r;
    }
    std::fclose(f);
    if (r < 4) return std::fprintf(stderr, "%s: not a 4x4 pose\n", file), false;
    return true;
}

int pclRoom() {
    const char* env = std::getenv("WALKSCAN_DATA");
    const std::filesystem::path dir =
        std::filesystem::path(env && *env ? env : WALKSCAN_DATA_DIR_DEFAULT) / "scans" / "pcl_room";
    if (!std::filesystem::exists(dir / "room_scan1.pcd")) {
        std::printf("pcl_room: shared data absent, skipped (%s)\n", dir.string().c_str());
        return 0;
    }
    std::vector<host::PointCloud> clouds;
    for (const char* f : {"room_scan1.pcd", "room_scan2.pcd"}) {
        auto c = host::readScan(dir / f);
        if (!c) return std::fprintf(stderr, "%s\n", c.error().message.c_str()), 1;
        clouds.push_back(std::move(*c));
    }
    if (const char* k = std::getenv("BENCH_ROOM_ELEVATION")) scaleElevations(clouds, std::atof(k));
    host::Context ctx;
    const double t0 = host::nowSeconds();
    host::RegisterConfig rcfg;
    if (const char* v = std::getenv("BENCH_ROOM_VOXEL")) rcfg.sample.voxelSize = std::atof(v);
    if (const char* v = std::getenv("BENCH_ROOM_END")) rcfg.icp.endDistance = std::atof(v);
    auto reg = host::registerScans(ctx, rcfg, clouds);
    if (!reg) return std::fprintf(stderr, "%s\n", reg.error().message.c_str()), 1;
    const auto& s = reg->scans[1];
    const glm::dvec3 t(s.pose[3]);
    std::printf("pcl_room: %s; overlap %.1f %%, rms %.2f mm, yaw %.2f deg, shift %.3f %.3f %.3f m, %.2f s\n",
                s.registered ? "registered" : s.reason.c_str(), 100 * s.overlap, 1000 * s.rms,
                std::atan2(s.pose[0][1], s.pose[0][0]) / DEG, t.x, t.y, t.z, host::nowSeconds() - t0);
    // Full resolution: scan 2 against scan 1 on their overlap (our pose, or BENCH_ROOM_POSE: a pose file of scan 2
    // into scan 1's frame, as bench_register_pcl writes them), and each scan's own noise floor.
    glm::dmat4 rel = glm::inverse(reg->scans[0].pose) * reg->scans[1].pose;
    if (const char* dirOut = std::getenv("BENCH_ROOM_WRITE")) {
        FILE* f = std::fopen((std::string(dirOut) + "/walkscan.pose.txt").c_str(), "w");
        if (!f) return std::fprintf(stderr, "%s: cannot write\n", dirOut), 1;
        std::fprintf(f, "# room_scan2 into room_scan1 (row-major; bench_register)\n");
        for (int r = 0; r < 4; ++r)
            std::fprintf(f, "%.9f %.9f %.9f %.9f\n", rel[0][r], rel[1][r], rel[2][r], rel[3][r]);
        std::fclose(f);
    }
    if (const char* file = std::getenv("BENCH_ROOM_POSE")) {
        if (!readPose(file, rel)) return 1;
        std::printf("  scored pose: %s\n", file);
    }
    auto world = [&](size_t k, const glm::dmat4& m) { return worldPoints(clouds, k, m); };
    if (const char* fullEnd = std::getenv("BENCH_ROOM_FULL")) fullResolutionIcp(clouds, std::atof(fullEnd), rel);
    if (std::getenv("BENCH_ROOM_SCALE"))
        if (int rc = scaleSweep(clouds, rel); rc) return rc;
    const auto w0 = world(0, glm::dmat4(1.0)), w1 = world(1, rel);
    const host::IcpTarget t0tree(w0, std::vector<glm::vec3>(w0.size())), t1tree(w1, std::vector<glm::vec3>(w1.size()));
    const glm::dmat4 d = glm::inverse(glm::inverse(reg->scans[0].pose) * reg->scans[1].pose) * rel;
    std::printf("  pose against walkscan's: %.4f deg, %.2f mm at scan 2's scanner\n", rotationAngleDeg(glm::dmat3(d)),
                1000 * glm::length(glm::dvec3(d[3])));
    if (std::getenv("BENCH_ROOM_PROFILE")) heightProfiles(clouds);
    if (const char* cube = std::getenv("BENCH_ROOM_PATCHES")) {
        const double l = std::atof(cube) > 0 ? std::atof(cube) : 0.5;
        for (double f : {0.5, 1.0, 2.0}) planePatches(w0, w1, f * l);
    }
    if (std::getenv("BENCH_ROOM_BAND")) {
        // Only the points both scanners saw within a few degrees of their horizon, where an error of the elevation
        // angles moves a point least: what is left there is the plan's misalignment and the points' noise.
        const glm::dvec3 eye1 = apply(rel, glm::dvec3(0.0));
        for (double band : {5.0, 10.0, 20.0}) {
            auto elevation = [](const glm::dvec3& v) { return std::atan2(std::fabs(v.z), std::hypot(v.x, v.y)) / DEG; };
            std::vector<glm::dvec3> q;
            for (const auto& p : w1)
                if (elevation(p) <= band && elevation(p - eye1) <= band) q.push_back(p);
            const auto r = host::overlapResidual(host::ResidualConfig{}, t0tree, q, false);
            const auto n = host::overlapResidual(host::ResidualConfig{}, t1tree, q, true);
            std::printf("  within %.0f deg of both horizons: %zu points, rms %.2f mm (%.1f %% of %zu), walls %.2f mm "
                        "(%zu); scan 2's noise floor there %.2f mm, walls %.2f mm\n",
                        band, q.size(), 1000 * r.rms, 100 * r.inlierFraction, r.overlapPoints, 1000 * r.wallRms,
                        r.wallPoints, 1000 * n.rms, 1000 * n.wallRms);
        }
    }
    for (double radius : {0.05, 0.08}) {
        host::ResidualConfig rc;
        rc.radius = radius;
        const auto cross = host::overlapResidual(rc, t0tree, w1, false);
        const auto n0 = host::overlapResidual(rc, t0tree, w0, true);
        const auto n1 = host::overlapResidual(rc, t1tree, w1, true);
        std::printf(
            "  full resolution, planes of %.2f m: rms %.2f mm on inliers <= %.0f mm (%.1f %% of %zu overlap "
            "points; all %.2f mm, robust sigma %.2f mm); noise floor scan1 %.2f mm (sigma %.2f), scan2 %.2f "
            "mm (sigma %.2f)\n    walls: rms %.2f mm on inliers (%.1f %% of %zu wall points), robust sigma %.2f mm\n",
            radius, 1000 * cross.rms, 1000 * rc.inlierThreshold, 100 * cross.inlierFraction, cross.overlapPoints,
            1000 * cross.allRms, 1000 * cross.robustSigma, 1000 * n0.rms, 1000 * n0.robustSigma, 1000 * n1.rms,
            1000 * n1.robustSigma, 1000 * cross.wallRms, 100 * cross.wallInlierFraction, cross.wallPoints,
            1000 * cross.wallRobustSigma);
    }
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    const size_t points = argc > 1 ? size_t(std::atol(argv[1])) : 300000;
    if (int rc = std::getenv("BENCH_ROOM_ONLY") ? 0 : office(points); rc) return rc;
    return pclRoom();
}
