// The registration's refusals on the office's station clouds: one scan, an empty scan (named by its file); the
// full-resolution residual on planes of known noise and offset; the pose graph's loop check on a graph with a 2 m
// alias. The recovery of perturbed station poses and the PCL room pair are measured by tools/bench_register
// (docs/design/register.md).
#include "register/register.h"

#include "core/context.h"
#include "register/linalg.h"
#include "scenes/scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>

namespace {

/// Station 0 of a small office scan as its own cloud, its scanner known.
host::PointCloud firstStation() {
    static const host::PointCloud c = [] {
        host::Context ctx;
        auto scene = scenes::loadPreset(ctx, "office-small");
        EXPECT_TRUE(scene.ok()) << scene.error().message;
        scenes::ScanConfig cfg;
        cfg.targetPoints = 60000;
        auto scan = scenes::scanScene(ctx, cfg, *scene);
        EXPECT_TRUE(scan.ok()) << scan.error().message;
        host::PointCloud out;
        out.source = "station_00.ply";
        out.origin = scan->cloud.origin;
        out.scannerOrigins = {scan->cloud.origin + scan->stations[0].position};
        for (size_t i = scan->stationBegin[0]; i < scan->stationBegin[1]; ++i)
            out.positions.push_back(scan->cloud.positions[i]);
        out.station.assign(out.positions.size(), 0);
        return out;
    }();
    return c;
}

} // namespace

TEST(Register, OneScanIsRefused) {
    host::Context ctx;
    auto reg = host::registerScans(ctx, {}, {firstStation()});
    ASSERT_FALSE(reg.ok());
    EXPECT_EQ(reg.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(reg.error().message.find("at least two scans, got 1"), std::string::npos) << reg.error().message;
}

TEST(Register, EmptyScanIsRefusedByName) {
    host::PointCloud empty;
    empty.source = "empty.ply";
    host::Context ctx;
    auto reg = host::registerScans(ctx, {}, {firstStation(), empty});
    ASSERT_FALSE(reg.ok());
    EXPECT_EQ(reg.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(reg.error().message.find("empty.ply: the scan holds no points"), std::string::npos)
        << reg.error().message;
}

TEST(Register, ConfigOutOfRangeIsRefusedByField) {
    host::RegisterConfig cfg;
    cfg.minOverlap = 0;
    auto st = host::checkRegisterConfig(cfg);
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.error().message.find("minimum overlap"), std::string::npos) << st.error().message;
}

namespace {

/// A 1 m × 1 m plane sampled every 1 cm with Gaussian noise of `sigma` along its normal, `offset` along it: the floor
/// (normal +Z) or a wall (normal +X).
std::vector<glm::dvec3> noisyPlane(bool wall, double sigma, double offset, uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, sigma);
    std::vector<glm::dvec3> out;
    for (int i = 0; i < 100; ++i)
        for (int j = 0; j < 100; ++j) {
            const double u = 0.01 * i, v = 0.01 * j, h = offset + noise(rng);
            out.push_back(wall ? glm::dvec3(h, u, v) : glm::dvec3(u, v, h));
        }
    return out;
}

} // namespace

TEST(Register, ResidualSeparatesOffsetFromNoise) {
    const double sigma = 0.002, offset = 0.005;
    const auto a = noisyPlane(true, sigma, 0, 1), b = noisyPlane(true, sigma, offset, 2);
    const host::IcpTarget target(a, std::vector<glm::vec3>(a.size()));
    host::ResidualConfig cfg;
    const auto cross = host::overlapResidual(cfg, target, b, false);
    const auto floor = host::overlapResidual(cfg, target, a, true);
    // The offset and both scans' noise: sqrt(5² + 2² + 2²/k) mm, k ≈ 78 neighbours within 5 cm.
    EXPECT_NEAR(cross.rms, std::sqrt(offset * offset + sigma * sigma), 0.0004);
    EXPECT_GT(cross.overlapPoints, 0.9 * double(cross.queries));
    EXPECT_DOUBLE_EQ(cross.inlierFraction, 1.0);
    EXPECT_EQ(cross.wallPoints, cross.overlapPoints);
    EXPECT_NEAR(cross.wallRms, cross.rms, 1e-12);
    // Against itself, each point left out of its own plane: the noise alone.
    EXPECT_NEAR(floor.rms, sigma, 0.0003);
    // A residual beyond the inlier threshold leaves the inliers, and the fraction says how many.
    cfg.inlierThreshold = offset;
    const auto strict = host::overlapResidual(cfg, target, b, false);
    EXPECT_GT(strict.inlierFraction, 0.3);
    EXPECT_LT(strict.inlierFraction, 0.7);
    EXPECT_LT(strict.rms, cross.rms);
}

// A far wall as a sparse scan sees it: horizontal rings 0.37 m apart (each dense along it), 8 m from the scanner. At
// 5 cm voxels no 3-voxel sphere holds more than its own ring (a line, no plane), nor did the fallback at twice that
// (0.30 m); the widest sphere the normals take (8 voxels, 0.40 m) holds the rings beside it. Without it such walls,
// where the office's stations meet through doors at 300,000 points, kept no samples and the rooms they tie settled
// 70–120 mm off in the plan.
TEST(Register, SparseRingsOfAFarWallKeepTheirSamples) {
    host::PointCloud c;
    c.source = "far_wall.ply";
    c.scannerOrigins = {glm::dvec3(0, 0, 1.5)};
    for (int ring = 0; ring < 8; ++ring)
        for (int i = 0; i < 600; ++i)
            c.positions.push_back(glm::vec3(-3.0f + 0.01f * float(i), 8.0f, 0.37f * float(ring)));
    c.station.assign(c.positions.size(), 0);
    host::Context ctx;
    auto s = host::sampleScan(ctx, {}, c);
    ASSERT_TRUE(s.ok()) << s.error().message;
    // 8 rings × 120 voxels along them; the two end rings see a neighbour on one side only, still a plane.
    EXPECT_GE(s->points.size(), size_t(0.9 * 8 * 120));
    for (const auto& n : s->normals) EXPECT_LT(n.y, -0.99f) << "the wall's normal faces the scanner";
}

TEST(Register, ResidualOfAFloorIsNoWall) {
    const auto a = noisyPlane(false, 0.001, 0, 3);
    const host::IcpTarget target(a, std::vector<glm::vec3>(a.size()));
    const auto r = host::overlapResidual({}, target, noisyPlane(false, 0.001, 0, 4), false);
    EXPECT_GT(r.overlapPoints, 0u);
    EXPECT_EQ(r.wallPoints, 0u);
    // The query point's own noise; the target's averages out in its plane (1 mm × sqrt(1 + 1/k)).
    EXPECT_NEAR(r.rms, 0.001, 0.0002);
}

namespace {

/// A pose in the levelled frame: a turn of `yawDeg` about +Z, then a shift.
glm::dmat4 yawPose(double yawDeg, const glm::dvec3& t) {
    const double a = yawDeg * M_PI / 180, c = std::cos(a), s = std::sin(a);
    glm::dmat4 m(1.0);
    m[0][0] = c, m[0][1] = s, m[1][0] = -s, m[1][1] = c;
    m[3] = glm::dvec4(t, 1.0);
    return m;
}

double shiftAt(const glm::dmat4& a, const glm::dmat4& b, const glm::dvec3& p) {
    return glm::length(glm::dvec3(a * glm::dvec4(p, 1.0)) - glm::dvec3(b * glm::dvec4(p, 1.0)));
}

} // namespace

// Five stations, every pair an edge measured to 1 mm and 0.01°; edge 1–2 also holds the office's 2 m alias, scored
// above its true pose (it fits better, as station 2 did against the growing map), and edge 0–3 holds only an alias.
// The loops through the other stations reject both aliases; every station is recovered within 1 cm and 0.1°.
TEST(PoseGraph, LoopCheckRejectsATwoMetreAlias) {
    const std::vector<glm::dmat4> truth = {yawPose(0, {0, 0, 0}), yawPose(4, {4, 0.2, 0}), yawPose(-7, {6, 3, 0.01}),
                                           yawPose(9, {2, 5, -0.02}), yawPose(2, {-3, 4, 0})};
    const std::vector<glm::dvec3> pivots = {{1, 1, 1}, {5, 1, 1}, {6, 4, 1}, {2, 6, 1}, {-3, 5, 1}};
    std::mt19937_64 rng(7);
    std::normal_distribution<double> noise(0, 1);
    auto measured = [&](size_t a, size_t b) {
        const glm::dmat4 rel = glm::inverse(truth[a]) * truth[b];
        const glm::dmat4 err = yawPose(0.01 * noise(rng), glm::dvec3(noise(rng), noise(rng), noise(rng)) * 0.001);
        return rel * err;
    };
    const glm::dmat4 alias = yawPose(0, {2, 0, 0});
    std::vector<host::PoseGraphEdge> edges;
    for (size_t a = 0; a < truth.size(); ++a)
        for (size_t b = a + 1; b < truth.size(); ++b) {
            host::PoseGraphEdge e{a, b, {}};
            const glm::dmat4 rel = measured(a, b);
            if (a == 1 && b == 2) {
                e.candidates.push_back({rel * alias, 1.9});
                e.candidates.push_back({rel, 1.5});
            } else if (a == 0 && b == 3) {
                e.candidates.push_back({rel * alias, 1.9});
            } else {
                e.candidates.push_back({rel, 1.2});
            }
            edges.push_back(e);
        }
    const host::PoseGraphConfig cfg;
    const auto sol = host::solvePoseGraph(cfg, pivots, edges);
    for (size_t e = 0; e < edges.size(); ++e) {
        if (edges[e].a == 1 && edges[e].b == 2) {
            EXPECT_EQ(sol.chosen[e], 1) << "the alias of edge 1-2 must give way to its true pose";
            EXPECT_EQ(sol.support[e][0], 0u);
            EXPECT_EQ(sol.support[e][1], 3u);
        } else if (edges[e].a == 0 && edges[e].b == 3) {
            EXPECT_EQ(sol.chosen[e], -1) << "edge 0-3 holds only an alias: no candidate closes its loops";
        } else {
            EXPECT_EQ(sol.chosen[e], 0);
        }
    }
    for (size_t k = 0; k < truth.size(); ++k) {
        ASSERT_TRUE(sol.posed[k]) << k;
        EXPECT_LT(shiftAt(sol.poses[k], truth[k], pivots[k]), 0.01) << k;
        EXPECT_LT(host::reg::rotationAngleDeg(glm::dmat3(glm::inverse(sol.poses[k]) * truth[k])), 0.1) << k;
    }
    EXPECT_LT(sol.worstEdgeShift, 0.01);
}

// A station whose only edge is an alias that its loops reject is left unposed (no chain of agreeing edges reaches
// it), never placed on the alias.
TEST(PoseGraph, StationWithNoConsistentEdgeIsNotPosed) {
    const std::vector<glm::dvec3> pivots = {{0, 0, 1}, {4, 0, 1}, {2, 3, 1}};
    const glm::dmat4 r01 = yawPose(0, {4, 0, 0}), r02 = yawPose(0, {2, 3, 0});
    // Edge 1-2 disagrees with 0-1 and 0-2 by 2 m; with a triangle's three edges none has support, so the best
    // scored two are taken and the third, the alias, is rejected.
    std::vector<host::PoseGraphEdge> edges = {
        {0, 1, {{r01, 1.5}}}, {0, 2, {{r02, 1.4}}}, {1, 2, {{glm::inverse(r01) * r02 * yawPose(0, {2, 0, 0}), 1.0}}}};
    const auto sol = host::solvePoseGraph(host::PoseGraphConfig{}, pivots, edges);
    EXPECT_EQ(sol.chosen[0], 0);
    EXPECT_EQ(sol.chosen[1], 0);
    EXPECT_EQ(sol.chosen[2], -1);
    const std::vector<host::PoseGraphEdge> lone = {{1, 2, {{r02, 1.0}}}};
    const auto none = host::solvePoseGraph(host::PoseGraphConfig{}, pivots, lone);
    EXPECT_TRUE(none.posed[0]);
    EXPECT_FALSE(none.posed[1]);
    EXPECT_FALSE(none.posed[2]);
}

namespace {

/// The office's stations, each moved off its place by a rigid perturbation of up to 10° of yaw, 2° of tilt and 1 m
/// (seed 20, as tools/bench_register), each its own cloud in that perturbed frame (its approximate pose applied);
/// `truth[s]` maps station s's perturbed coordinates back to the scene's.
struct PerturbedStations {
    std::vector<host::PointCloud> clouds;
    std::vector<glm::dmat4> truth;
    std::vector<glm::dvec3> scanners; ///< true scanner positions
};

PerturbedStations perturbedOffice(size_t points, uint64_t seed = 20, double scale = 1) {
    host::Context ctx;
    auto scene = scenes::loadPreset(ctx, "office-small");
    EXPECT_TRUE(scene.ok()) << scene.error().message;
    scenes::ScanConfig sc;
    sc.targetPoints = points;
    auto scan = scenes::scanScene(ctx, sc, *scene);
    EXPECT_TRUE(scan.ok()) << scan.error().message;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1), u01(0, 1);
    PerturbedStations out;
    for (size_t s = 0; s < scan->stations.size(); ++s) {
        const glm::dvec3 station = scan->cloud.origin + scan->stations[s].position;
        const double yaw = scale * 10 * u(rng) * M_PI / 180, tilt = scale * 2 * u01(rng) * M_PI / 180,
                     axis = M_PI * u(rng);
        const glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
        const glm::dvec3 shift = scale * dir * u01(rng);
        glm::dmat4 m = glm::translate(glm::dmat4(1.0), station + shift);
        m = glm::rotate(m, tilt, glm::dvec3(std::cos(axis), std::sin(axis), 0));
        m = glm::rotate(m, yaw, glm::dvec3(0, 0, 1));
        m = glm::translate(m, -station);
        host::PointCloud c;
        c.source = "station_" + std::to_string(s);
        const glm::dvec3 moved = host::reg::apply(m, station);
        c.origin = glm::round(moved);
        c.scannerOrigins = {moved};
        for (size_t i = scan->stationBegin[s]; i < scan->stationBegin[s + 1]; ++i)
            c.positions.push_back(
                glm::vec3(host::reg::apply(m, scan->cloud.origin + glm::dvec3(scan->cloud.positions[i])) - c.origin));
        c.station.assign(c.positions.size(), 0);
        out.clouds.push_back(std::move(c));
        out.truth.push_back(glm::inverse(m));
        out.scanners.push_back(station);
    }
    return out;
}

/// The one motion of the whole set, which is no station's error: the one that fits the registered scanners best (plan
/// Procrustes and the mean height); nullopt when none is registered.
std::optional<glm::dmat4> setMotion(const host::Registration& reg, const PerturbedStations& office) {
    std::vector<glm::dvec3> at, truth;
    for (size_t s = 0; s < reg.scans.size(); ++s)
        if (reg.scans[s].registered)
            at.push_back(host::reg::apply(reg.scans[s].pose * glm::inverse(office.truth[s]), office.scanners[s])),
                truth.push_back(office.scanners[s]);
    if (at.empty()) return std::nullopt;
    return host::reg::bestPlanMotion(at, truth);
}

/// The office's perturbed stations at `points` registered with approximate poses: every station posed lies within 1 cm
/// and 0.1° of the truth (up to the one motion of the whole set), the closed store is not posed where it is wrong, and
/// at least `minPosed` are posed. Every refused one says why.
void expectOfficeRecovered(size_t points, size_t minPosed, uint64_t seed = 20) {
    const auto office = perturbedOffice(points, seed);
    host::RegisterConfig cfg;
    cfg.approximatePoses = true;
    host::Context ctx;
    auto reg = host::registerScans(ctx, cfg, office.clouds);
    ASSERT_TRUE(reg.ok()) << reg.error().message;
    const auto motion = setMotion(*reg, office);
    ASSERT_TRUE(motion) << reg->failures();
    const glm::dmat4 frame = *motion;
    size_t registered = 0;
    for (size_t s = 0; s < reg->scans.size(); ++s) {
        const auto& p = reg->scans[s];
        if (!p.registered) {
            EXPECT_FALSE(p.reason.empty()) << p.source;
            continue;
        }
        ++registered;
        const glm::dmat4 e = frame * p.pose * glm::inverse(office.truth[s]);
        const glm::dvec3 scanner = office.scanners[s];
        EXPECT_LT(host::reg::rotationAngleDeg(glm::dmat3(e)), 0.1) << p.source;
        EXPECT_LT(glm::length(host::reg::apply(e, scanner) - scanner), 0.01) << p.source;
    }
    EXPECT_GE(registered, minPosed) << reg->failures();
}

} // namespace

// The acceptance: stations whose poses are off by up to 10° of yaw, 2° of tilt and 1 m are recovered within
// 1 cm and 0.1° (relative to each other: the common frame is the one the approximate poses agree on). Growing the map
// from the reference, station 2 landed 2.000 m off (the office repeats every 2 m) and the stations after it followed;
// the stations refined together from their placements land where the truth is. Every station that sees another
// through a door or an opening is posed (13 of 15: the closed store sees none, room B's station sees the others on
// 9 % of its samples).
TEST(Register, ApproximatePosesOfTheOfficeAreRecovered) {
    expectOfficeRecovered(1200000, 13);
}

// At half that density (40,000 points per station) a nearest-neighbour ICP of the heights at a 2 m reach laid
// stations 7 and 11–14 a storey off (their floors on tabletops and stair treads): 13 was posed 3 m off, its walls on
// the rooms below, and is refused by the free-space check; the other four by the 2 m bound, so 9 of 15 were right.
// With the heights agreed on the floors' own planes (agreeHeights) every station but the closed store is posed, and
// right.
TEST(Register, ApproximatePosesAtLowDensityAreRightOrRefused) {
    expectOfficeRecovered(600000, 14);
}

// The same density on the second seed's perturbations: the mezzanine's stations (12, 13) and the upper landing's (14)
// lay 11–15 mm off with each yaw refined alone against the others (0.03–0.04° over the 15 m to the west rooms: the
// far stations carry the chain's yaw errors). With every yaw and shift solved together once more at the end distance
// (RegisterConfig::jointYaw) all but the closed store are posed, within 1 cm.
TEST(Register, ApproximatePosesAtLowDensityOnASecondSeedAreWithinOneCentimetre) {
    expectOfficeRecovered(600000, 14, 21);
}

// At a quarter of that density (20,000 points per station) the heights agree on the floors, but stations 0 and 4
// (room A and the corridor's west end) fit each other 0.12 m off the others in the plan, which meet them only on
// walls seen at grazing range; without the check that the posed scans hold together both are posed 0.12 m off,
// unflagged (the free-space check's 0.2 m margin does not see it). With it they are refused, saying with which they
// were posed, and every station posed is right. Then only 4 of 15 were posed (6, 7, 11, 14): the far walls that tie
// the rooms together, seen through doors with their rings 10–15 cm apart, kept too few samples with a normal, and
// rooms settled 70–120 mm off in the plan. With those voxels fitted on the widest sphere the normals take, the
// corridor's station 5 and the mezzanine's 12 and 13 are posed too, and right.
TEST(Register, ApproximatePosesAtQuarterDensityAreRightOrRefused) {
    expectOfficeRecovered(300000, 7);
}

// At the same density, every station given its true pose: a right agreement leaves each where it is. The floors'
// heights split the office by 1 m there: room C and the corridor meet only in plan cells across the wall with the
// window, their height histogram has two equal peaks (−1.00 and +0.98 m: floor against sill and lintel) and none at
// 0, and their pair is the only one between the west rooms and the rest, so no loop dropped it; stations 0, 2, 3 and
// 4 went 0.67 m down and the others 0.33 m up. Then the plan sweeps at 0.45–1.0 m moved room D and the mezzanine
// 1.3–2.1 m up and down (a floor sample pairs with a tabletop or a tread at that reach), and the closed store, turned
// alone against the others, climbed 2.8 m. Now an ambiguous pair says nothing, the heights stay the floors' beyond
// the heights' own reach, and a scan turned alone keeps its height: every station is held at its true height, posed or
// refused. Every station posed is right to 1 cm and 0.1°, and at least 9 are posed (below).
TEST(Register, TruePosesAtQuarterDensityKeepEveryStationsHeight) {
    const auto office = perturbedOffice(300000, 20, 0.0);
    host::RegisterConfig cfg;
    cfg.approximatePoses = true;
    host::Context ctx;
    auto reg = host::registerScans(ctx, cfg, office.clouds);
    ASSERT_TRUE(reg.ok()) << reg.error().message;
    const auto motion = setMotion(*reg, office);
    ASSERT_TRUE(motion) << reg->failures();
    const glm::dmat4 frame = *motion;
    size_t registered = 0;
    for (size_t s = 0; s < reg->scans.size(); ++s) {
        const glm::dvec3 held = host::reg::apply(frame * reg->scans[s].heldPose, office.scanners[s]);
        EXPECT_LT(std::fabs(held.z - office.scanners[s].z), 0.01)
            << reg->scans[s].source << (reg->scans[s].registered ? " posed" : " refused: " + reg->scans[s].reason);
        if (!reg->scans[s].registered) continue;
        ++registered;
        const glm::dmat4 e = frame * reg->scans[s].pose * glm::inverse(office.truth[s]);
        EXPECT_LT(host::reg::rotationAngleDeg(glm::dmat3(e)), 0.1) << reg->scans[s].source;
        EXPECT_LT(glm::length(host::reg::apply(e, office.scanners[s]) - office.scanners[s]), 0.01)
            << reg->scans[s].source;
    }
    // The plan too, once the far walls keep their samples: the west rooms and the corridor (0, 2, 3, 4, 5) are posed
    // with the east ones (6, 7, 11, 14). Station 5, right to 5 mm, was refused by the free-space check at 10.3 %
    // conflict with station 4, whose range image held only its voxels with a normal: it looked along the corridor's
    // wall at a grazing angle, kept no sample there, and so "saw through" station 5's samples on it. With every
    // return in the range image it is not, and with 5 the two halves hold together.
    EXPECT_GE(registered, 9u) << reg->failures();
}

// The free-space check on the office's stations at 300,000 points (20,000 per station), each at its true pose: none
// conflicts. One of them laid 2 m off (the office's repeat) stands where the other stations saw empty space: it is
// refused, and the station that saw through it is named; the others stay trusted. Without the check such a pose
// passes whenever its walls fit the neighbouring room.
TEST(Register, FreeSpaceRefusesAStationLaidOnTheRoomBeside) {
    host::Context ctx;
    auto scene = scenes::loadPreset(ctx, "office-small");
    ASSERT_TRUE(scene.ok()) << scene.error().message;
    scenes::ScanConfig sc;
    sc.targetPoints = 300000;
    auto scan = scenes::scanScene(ctx, sc, *scene);
    ASSERT_TRUE(scan.ok()) << scan.error().message;
    std::vector<host::FreeSpaceScan> truth;
    for (size_t s = 0; s < scan->stations.size(); ++s) {
        host::PointCloud c;
        c.source = "station_" + std::to_string(s);
        c.origin = scan->cloud.origin;
        c.scannerOrigins = {scan->cloud.origin + scan->stations[s].position};
        for (size_t i = scan->stationBegin[s]; i < scan->stationBegin[s + 1]; ++i)
            c.positions.push_back(scan->cloud.positions[i]);
        auto sample = host::sampleScan(ctx, {}, c);
        ASSERT_TRUE(sample.ok()) << sample.error().message;
        host::FreeSpaceScan f;
        for (const auto& p : sample->points) f.points.push_back(p + sample->origin);
        f.scanner = c.scannerOrigins[0];
        f.hasScanner = true;
        truth.push_back(std::move(f));
    }
    const host::FreeSpaceConfig cfg;
    const auto right = host::checkFreeSpace(cfg, truth);
    for (size_t s = 0; s < right.size(); ++s) {
        EXPECT_FALSE(right[s].refused) << s << ": " << right[s].conflicts << " conflicts, " << right[s].conflict;
        EXPECT_LT(right[s].conflict, cfg.maxConflict) << s;
    }
    for (const glm::dvec3 off : {glm::dvec3(2, 0, 0), glm::dvec3(-2, 0, 0), glm::dvec3(0, 2, 0)}) {
        for (size_t wrong : {size_t(2), size_t(9)}) {
            auto moved = truth;
            for (auto& p : moved[wrong].points) p += off;
            moved[wrong].scanner += off;
            const auto v = host::checkFreeSpace(cfg, moved);
            EXPECT_TRUE(v[wrong].refused) << "station " << wrong << " moved by " << off.x << ", " << off.y << ", "
                                          << off.z << ": conflict " << v[wrong].conflict;
            EXPECT_GE(v[wrong].worstOther, 0);
            for (size_t s = 0; s < v.size(); ++s)
                if (s != wrong) {
                    EXPECT_FALSE(v[s].refused) << s << " is right; " << wrong << " is the wrong one";
                }
        }
    }
}

namespace {

/// The cloud as a scanner that squeezes its beams toward its horizon sees it: every point's elevation angle about the
/// scanner multiplied by `factor`, its range and azimuth kept.
host::PointCloud squeezeElevations(const host::PointCloud& c, double factor) {
    host::PointCloud out = c;
    const glm::dvec3 eye = c.scannerOrigins[0];
    for (auto& q : out.positions) {
        const glm::dvec3 d = c.origin + glm::dvec3(q) - eye;
        const double r = std::hypot(d.x, d.y), range = glm::length(d), e = std::atan2(d.z, r) * factor;
        if (r <= 0) continue;
        const glm::dvec3 p =
            eye + glm::dvec3(d.x / r * range * std::cos(e), d.y / r * range * std::cos(e), range * std::sin(e));
        q = glm::vec3(p - c.origin);
    }
    return out;
}

} // namespace

// A scan whose geometry is off by its scanner's own error is no misregistration, and the residual on the overlap
// cannot tell the two apart. PCL's two room scans, registered, leave 12.1 mm RMS on their walls against noise floors
// of 5.6–5.8 mm, and every rigid fit tried leaves as much; each scan's ceiling falls 90 mm from above its scanner to
// 2.5 m away, and with both scans' elevations stretched by 5 % about their scanners the same pose leaves 9.2 mm
// (register.md, "The PCL pair's residual"). Here the same on room C's two stations of the office, given their true
// poses: squeezed by 5 % toward each scanner's horizon they are still posed within 1 cm and 0.1° of each other, while
// their residual on the overlap rises from their noise to beyond 1 cm.
TEST(Register, AScannersElevationErrorRaisesTheResidualNotThePoseError) {
    const auto office = perturbedOffice(1200000, 20, 0.0);
    std::vector<double> rms;
    for (double factor : {1.0, 0.95}) {
        std::vector<host::PointCloud> pair;
        for (size_t s : {size_t(2), size_t(3)}) pair.push_back(squeezeElevations(office.clouds[s], factor));
        host::RegisterConfig cfg;
        cfg.approximatePoses = true;
        host::Context ctx;
        auto reg = host::registerScans(ctx, cfg, pair);
        ASSERT_TRUE(reg.ok()) << reg.error().message;
        ASSERT_TRUE(reg->scans[0].registered && reg->scans[1].registered) << reg->failures();
        const glm::dmat4 rel = glm::inverse(reg->scans[0].pose) * reg->scans[1].pose;
        const glm::dvec3 scanner = office.scanners[3];
        EXPECT_LT(host::reg::rotationAngleDeg(glm::dmat3(rel)), 0.1) << factor;
        EXPECT_LT(glm::length(host::reg::apply(rel, scanner) - scanner), 0.01) << factor;
        rms.push_back(reg->scans[1].residual.rms);
    }
    // 2.1 mm as scanned, 12.7 mm squeezed (1,200,000 points, the noise floor 2.7 mm); posed 0.3 and 8.2 mm off.
    EXPECT_LT(rms[0], 0.004);
    EXPECT_GT(rms[1], rms[0] + 0.006);
}
