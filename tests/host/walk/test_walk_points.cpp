// The walk-point grid, the footprint search (A6) and the clamped splines of the
// micro level.
#include "walk/spline.h"
#include "walk/walk_points.h"

#include <glm/vec2.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

using namespace host;

namespace {

// A floor at z = 0 with a 2 cm high strip of walk points across x ∈ [x0, x0 +
// width) (a door threshold).
EnvironmentModel floorWithThreshold(double x0, double width) {
    EnvironmentModel m = flatWalkPlane(-1, 6, -2, 2, 0.0, 0.02);
    for (auto& p : m.points)
        if (p.x >= float(x0) - 1e-4f && p.x < float(x0 + width) - 1e-4f) p.z = 0.02f;
    return m;
}

} // namespace

TEST(WalkPointGrid, RejectsModelsWithoutWalkPointsOrWithMismatchedArrays) {
    EnvironmentModel m = flatWalkPlane(0, 1, 0, 1, 0, 0.1);
    for (auto& w : m.isWalk) w = 0;
    auto g = WalkPointGrid::build(m);
    ASSERT_FALSE(g);
    EXPECT_EQ(g.error().code, ErrorCode::BadInput);
    EXPECT_NE(g.error().message.find("no walk-surface points"), std::string::npos);

    EnvironmentModel bad = flatWalkPlane(0, 1, 0, 1, 0, 0.1);
    bad.isWalk.pop_back();
    EXPECT_FALSE(WalkPointGrid::build(bad));
    EXPECT_FALSE(WalkPointGrid::build(flatWalkPlane(0, 1, 0, 1, 0, 0.1),
                                      5.0)); // cell size out of range
}

// A strip visits exactly the points inside its rectangle, in any direction and at any size (from thinner than a
// cell to longer than the grid), against a test of every point; strips over the grid's edge clip to it.
TEST(WalkPointGrid, AStripVisitsExactlyThePointsInItsRectangle) {
    EnvironmentModel m = flatWalkPlane(-1, 3, -2, 1, 0.0, 0.013);
    for (size_t i = 0; i < m.points.size(); ++i) m.points[i].z = float(0.001 * double(i % 7)); // heights to filter
    auto g = WalkPointGrid::build(m, 0.05);
    ASSERT_TRUE(g.ok()) << g.error().message;
    std::vector<glm::vec3> pts;
    for (size_t i = 0; i < g->size(); ++i) pts.push_back(g->point(uint32_t(i)));
    int cases = 0;
    for (double angle = 0; angle < 2 * M_PI; angle += 0.37)
        for (double halfAlong : {0.004, 0.015, 0.2})
            for (double halfAcross : {0.02, 0.5, 3.0})
                for (const glm::dvec2 c : {glm::dvec2(0.51, -0.33), glm::dvec2(-0.98, 0.9), glm::dvec2(2.7, -1.6)}) {
                    const double fx = std::cos(angle), fy = std::sin(angle);
                    size_t expected = 0;
                    for (const auto& p : pts) {
                        const double dx = double(p.x) - c.x, dy = double(p.y) - c.y;
                        expected += std::abs(dx * fx + dy * fy) <= halfAlong &&
                                    std::abs(dy * fx - dx * fy) <= halfAcross && p.z >= 0.002f && p.z <= 0.005f;
                    }
                    std::vector<uint32_t> seen;
                    g->forEachInStrip(c.x, c.y, fx, fy, halfAlong, halfAcross, 0.002, 0.005,
                                      [&](uint32_t k) { seen.push_back(k); });
                    std::sort(seen.begin(), seen.end());
                    EXPECT_EQ(std::adjacent_find(seen.begin(), seen.end()), seen.end()) << "a point visited twice";
                    EXPECT_EQ(seen.size(), expected)
                        << angle << " " << halfAlong << " " << halfAcross << " at " << c.x << "," << c.y;
                    cases += expected > 0;
                }
    EXPECT_GT(cases, 100); // most strips hold points
}

TEST(WalkPointQuery, FootprintOnFlatGroundIsTheCylinderCentre) {
    const auto m = flatWalkPlane(-2, 2, -2, 2, 0.3, 0.02);
    auto g = WalkPointGrid::build(m);
    ASSERT_TRUE(g);
    WalkPointQuery q(*g);
    const auto f = q.searchFootprint({0.5, 0.1, 0.3}, {1, 0, 0}, 0.25, FootprintSearchConfig{});
    ASSERT_TRUE(f);
    // A uniform grid's points in a disc have their centroid at the centre to
    // within a fraction of the spacing.
    EXPECT_NEAR(f->centroid.x, 0.5, 0.005);
    EXPECT_NEAR(f->centroid.y, 0.1, 0.005);
    EXPECT_NEAR(f->centroid.z, 0.3, 1e-6);
    EXPECT_EQ(f->subsets, 1);
    EXPECT_TRUE(f->flat);
    EXPECT_EQ(f->shift, 0.0);
    // The cylinder (radius 10 cm) holds about π r² / spacing² points.
    EXPECT_NEAR(double(f->pointsInCylinder), 3.14159 * 0.01 / 0.0004, 10.0);
}

TEST(WalkPointQuery, ThresholdAndFloorAreSeparateSubsetsAndTheSoleLandsFlat) {
    const auto m = floorWithThreshold(2.0, 0.08);
    auto g = WalkPointGrid::build(m);
    ASSERT_TRUE(g);
    WalkPointQuery q(*g);
    FootprintSearchConfig cfg;
    // Centred on the strip's edge: floor and strip top both lie in the cylinder.
    const auto f = q.searchFootprint({2.0, 0.0, 0.0}, {1, 0, 0}, 0.25, cfg);
    ASSERT_TRUE(f);
    EXPECT_GE(f->subsets, 1);
    EXPECT_TRUE(f->flat);
    // The sole (heel at x_f, 25 cm forward) rests on one height: it does not
    // straddle the strip.
    const double heel = f->centroid.x;
    const bool onFloorBefore = heel + 0.25 < 2.0, onStrip = heel >= 2.0 && heel + 0.25 < 2.08;
    const bool onFloorAfter = heel >= 2.08;
    EXPECT_TRUE(onFloorBefore || onStrip || onFloorAfter)
        << "heel at x = " << heel << " z " << f->centroid.z << " shift " << f->shift;
    // The 2 cm strip and the floor never merge into one subset (gap >
    // clusterGap).
    const auto straddle = q.searchFootprint({2.04, 0.0, 0.0}, {0, 1, 0}, 0.01, cfg);
    ASSERT_TRUE(straddle);
    EXPECT_EQ(straddle->subsets, 2);
    EXPECT_TRUE(std::abs(straddle->centroid.z) < 1e-6 || std::abs(straddle->centroid.z - 0.02) < 1e-6);
}

// A 15 mm threshold whose edge rows read halfway up (voxel centroids across its edges): floor, edges and top chain
// into one height subset, its centroid between floor and top and within the flat tolerance of both. A sole that
// counts as flat spans no more than that tolerance in height, so it does not stand half on the top and half on the
// floor (the 7 M office's door B threshold: a heel 5.7 mm below the top, the toe on the floor beyond).
TEST(WalkPointQuery, ASoleThatCountsAsFlatDoesNotStraddleAThresholdsEdge) {
    EnvironmentModel m = flatWalkPlane(-1, 6, -2, 2, 0.0, 0.02);
    for (auto& p : m.points) {
        if (p.x > 1.99f && p.x < 2.01f) p.z = 0.0075f;
        if (p.x > 2.01f && p.x < 2.13f) p.z = 0.015f;
        if (p.x > 2.13f && p.x < 2.15f) p.z = 0.0075f;
    }
    auto g = WalkPointGrid::build(m);
    ASSERT_TRUE(g);
    WalkPointQuery q(*g);
    const FootprintSearchConfig cfg;
    int flat = 0;
    for (double x = 1.7; x <= 2.2 + 1e-9; x += 0.02) {
        const auto f = q.searchFootprint({x, 0.0, 0.015}, {1, 0, 0}, 0.25, cfg);
        ASSERT_TRUE(f);
        if (!f->flat) continue;
        ++flat;
        double lo = 1e9, hi = -1e9;
        for (int i = 0; i < 5; ++i) {
            const auto h = q.surfaceHeight(f->centroid + glm::dvec3(0.25 * i / 4.0, 0, 0), 0.01, 0.25, 0.25);
            ASSERT_TRUE(h);
            lo = std::min(lo, *h), hi = std::max(hi, *h);
        }
        EXPECT_LE(hi - lo, cfg.flatTolerance + 1e-9)
            << "centre x " << x << ": heel at x " << f->centroid.x << " z " << f->centroid.z << ", shift " << f->shift;
    }
    EXPECT_GT(flat, 0);
}

// Where no centre lets the sole rest flat, the search takes the nearest one whose sole stands level, a sample over a
// hole aside, not the step's own centre's chain across a threshold: office-small at 2 M points, door D's 1 cm
// threshold (its edge rows halfway up) and beyond it the blind disc under a scanner, whose rim counts against every
// sole that reaches it. The step's own centre put the heel on the chain 3 mm up, the sole 8 mm under the threshold.
TEST(WalkPointQuery, WithNoFlatPlaceTheSoleStandsLevelBesideAHoleRatherThanAcrossAThreshold) {
    EnvironmentModel m = flatWalkPlane(-1, 6, -2, 2, 0.0, 0.02);
    std::vector<glm::vec3> kept;
    for (auto p : m.points) {
        if (p.x > 1.99f && p.x < 2.01f) p.z = 0.005f;
        if (p.x > 2.01f && p.x < 2.13f) p.z = 0.01f;
        if (p.x > 2.13f && p.x < 2.15f) p.z = 0.005f;
        if (p.x > 2.40f && p.x < 3.0f) continue; // the hole
        kept.push_back(p);
    }
    m.points = kept;
    m.isWalk.assign(kept.size(), 1);
    m.normals.assign(kept.size(), glm::vec3(0, 0, 1));
    m.voxels.assign(kept.size(), glm::ivec3(0));
    m.surfaceId.assign(kept.size(), 0);
    auto g = WalkPointGrid::build(m);
    ASSERT_TRUE(g);
    WalkPointQuery q(*g);
    FootprintSearchConfig cfg;
    cfg.maxShifts = 2; // heels 2.02-2.18 m: on the threshold, or beyond it with the toe over the hole
    const auto f = q.searchFootprint({2.10, 0.0, 0.0}, {1, 0, 0}, 0.25, cfg);
    ASSERT_TRUE(f);
    EXPECT_FALSE(f->flat);
    EXPECT_NEAR(f->shift, 0.08, 1e-9);
    double lo = f->centroid.z, hi = f->centroid.z;
    int over = 0;
    for (int i = 0; i < 5; ++i) {
        const auto h = q.surfaceHeight(f->centroid + glm::dvec3(0.25 * i / 4.0, 0, 0), 0.025, 0.25, 0.25);
        if (!h) {
            ++over;
            continue;
        }
        lo = std::min(lo, *h), hi = std::max(hi, *h);
    }
    EXPECT_GE(over, 1) << "the toe over the hole";
    EXPECT_LE(hi - lo, cfg.flatTolerance) << "heel at x " << f->centroid.x << " z " << f->centroid.z;
}

TEST(WalkPointQuery, LocalSurfaceHeightIsThePlaneUnderThePointOnASlopeAndTheHighestPointOnALevelFloorOrAStep) {
    // A 1:6 ramp rising along x, walk points 2 cm apart.
    EnvironmentModel ramp = flatWalkPlane(0, 2, -1, 1, 0.0, 0.02);
    for (auto& p : ramp.points) p.z = p.x / 6.0f;
    auto g = WalkPointGrid::build(ramp);
    ASSERT_TRUE(g);
    WalkPointQuery q(*g);
    const glm::dvec3 p(1.011, 0.013, 1.011 / 6.0);
    const auto top = q.surfaceHeight(p, 0.03, 0.3, 0.15), local = q.localSurfaceHeight(p, 0.03, 0.3, 0.15);
    ASSERT_TRUE(top && local);
    EXPECT_NEAR(*local, p.z, 0.0005);
    EXPECT_GT(*top - p.z, 0.003);                                     // the highest point within 3 cm lies up the slope
    EXPECT_FALSE(q.localSurfaceHeight({3.5, 0, 0}, 0.03, 0.3, 0.15)); // no walk point near

    // A level floor and a 2 cm threshold: the highest point, as surfaceHeight gives it.
    auto fg = WalkPointGrid::build(floorWithThreshold(1.0, 0.1));
    ASSERT_TRUE(fg);
    WalkPointQuery fq(*fg);
    for (const glm::dvec3 at : {glm::dvec3(0.5, 0.01, 0), glm::dvec3(0.99, 0.01, 0), glm::dvec3(1.05, 0.01, 0.02)})
        EXPECT_DOUBLE_EQ(*fq.localSurfaceHeight(at, 0.03, 0.3, 0.15), *fq.surfaceHeight(at, 0.03, 0.3, 0.15));
}

TEST(WalkPointQuery, LocalSurfaceHeightOnATiltedPatchOfALevelFloorIsTheHighestPoint) {
    // A level floor whose points within 12 cm of (0.5, 0.5) lie on a plane tilted 5.7° (scan noise can tilt a patch
    // so): the 10 cm plane fits the patch, but the plane over twice that disc is near level, so the patch is no slope.
    EnvironmentModel m = flatWalkPlane(0, 1, 0, 1, 0.0, 0.02);
    for (auto& p : m.points)
        if (std::hypot(p.x - 0.5f, p.y - 0.5f) < 0.12f) p.z = 0.1f * (p.x - 0.5f);
    auto g = WalkPointGrid::build(m);
    ASSERT_TRUE(g);
    WalkPointQuery q(*g);
    const glm::dvec3 p(0.505, 0.505, 0);
    const auto top = q.surfaceHeight(p, 0.03, 0.3, 0.15), local = q.localSurfaceHeight(p, 0.03, 0.3, 0.15);
    ASSERT_TRUE(top && local);
    EXPECT_GT(*top, 0.0015); // the patch's plane under p reads 0.5 mm, 1.5 mm under the highest point
    EXPECT_DOUBLE_EQ(*local, *top);
}

TEST(WalkPointGrid, AWalkVoxelAtTheFootOfAWallStandsAtTheFloorsLevelBesideIt) {
    // 10 cm voxels: a floor (layer 0, centroids at z 0) and a wall rising from column x = 5 (non-walk voxels in
    // layers 1-5). The walk voxels at the wall's foot hold the floor and the wall's bottom: their centroids lie 4 cm
    // up, with a floor normal. A post of one voxel at (10, 2) rises from a walk voxel whose neighbours lie 25 cm
    // lower (another surface, not the floor under it): that one keeps its height.
    constexpr double h = 0.1;
    EnvironmentModel m;
    m.voxelSize = h;
    auto add = [&](glm::ivec3 v, double z, bool walk) {
        m.points.emplace_back(float((v.x + 0.5) * h), float((v.y + 0.5) * h), float(z));
        m.voxels.push_back(v);
        m.normals.emplace_back(walk ? glm::vec3(0, 0, 1) : glm::vec3(1, 0, 0));
        m.isWalk.push_back(walk);
        m.surfaceId.push_back(walk ? 0 : -1);
    };
    for (int j = 0; j < 5; ++j)
        for (int i = 0; i < 12; ++i) {
            if (i == 10 && j == 2) continue;
            add({i, j, 0}, i == 5 ? 0.04 : 0.0005 * ((i + j) % 3), true);
        }
    for (int j = 0; j < 5; ++j)
        for (int k = 1; k <= 5; ++k) add({5, j, k}, (k + 0.5) * h, false);
    add({10, 2, 2}, 0.25, true); // the post's top-of-base voxel: nothing at its height beside it
    add({10, 2, 3}, 0.35, false);
    // A tread 12 cm up over columns x 8-9 at y 0, a non-walk voxel on both (the next riser, a wall). The floor voxel
    // under its front (8, 0, 0) holds the first riser's foot, 3 cm up, within a voxel of the tread, but a walk voxel
    // lies on it: it is no floor beside the tread's back, which stays at the tread's 12 cm.
    m.points[size_t(8)].z = 0.03f; // the floor voxel (8, 0, 0)
    add({8, 0, 1}, 0.12, true);
    add({9, 0, 1}, 0.12, true);
    add({8, 0, 2}, 0.25, false);
    add({9, 0, 2}, 0.25, false);
    auto g = WalkPointGrid::build(m);
    ASSERT_TRUE(g);
    WalkPointQuery q(*g);
    // At the wall's foot: the highest floor voxel beside it (1 mm), not the mixed centroid's 4 cm.
    const auto foot = q.surfaceHeight({0.55, 0.25, 0.0}, 0.03, 0.3, 0.15);
    ASSERT_TRUE(foot);
    EXPECT_NEAR(*foot, 0.001, 1e-6);
    // A floor voxel with nothing above it keeps its own height.
    EXPECT_NEAR(*q.surfaceHeight({0.35, 0.25, 0.0}, 0.03, 0.3, 0.15), 0.0005 * ((3 + 2) % 3), 1e-6);
    // The post's voxel: no walk voxel within a voxel below it beside it.
    EXPECT_NEAR(*q.surfaceHeight({1.05, 0.25, 0.25}, 0.03, 0.1, 0.1), 0.25, 1e-6);
    EXPECT_NEAR(*q.surfaceHeight({0.95, 0.05, 0.12}, 0.03, 0.05, 0.05), 0.12, 1e-6);
    // Without voxel coordinates (a synthetic cloud) the heights stay as the points give them.
    m.voxels.clear();
    auto g2 = WalkPointGrid::build(m);
    ASSERT_TRUE(g2);
    EXPECT_NEAR(*WalkPointQuery(*g2).surfaceHeight({0.55, 0.25, 0.0}, 0.03, 0.3, 0.15), 0.04, 1e-6);
}

TEST(WalkPointQuery, NoWalkPointsInReachIsNoFootprint) {
    const auto m = flatWalkPlane(0, 1, 0, 1, 0, 0.02);
    auto g = WalkPointGrid::build(m);
    ASSERT_TRUE(g);
    WalkPointQuery q(*g);
    EXPECT_FALSE(q.searchFootprint({3, 3, 0}, {1, 0, 0}, 0.25, FootprintSearchConfig{}));
    EXPECT_FALSE(q.surfaceHeight({3, 3, 0}, 0.05, 0.3, 0.3));
    // A point 1 m above the floor is outside the search's height window.
    EXPECT_FALSE(q.searchFootprint({0.5, 0.5, 1.0}, {1, 0, 0}, 0.25, FootprintSearchConfig{}));
}

TEST(ClampedSpline, ReproducesACubicWithItsEndSlopes) {
    auto f = [](double t) { return 1 - 2 * t + 0.5 * t * t + 3 * t * t * t; };
    auto df = [](double t) { return -2 + t + 9 * t * t; };
    const double t[] = {0, 0.4, 0.5, 0.6, 1};
    double y[5];
    for (int i = 0; i < 5; ++i) y[i] = f(t[i]);
    const ClampedSpline s(t, y, 5, df(0), df(1));
    for (double x = 0; x <= 1.0; x += 0.05) {
        EXPECT_NEAR(s.value(x), f(x), 1e-12);
        EXPECT_NEAR(s.slope(x), df(x), 1e-11);
    }
}

TEST(CubicFit, SlopeOfACubicIsExact) {
    auto f = [](double x) { return 2 + 0.3 * x - 4 * x * x + 7 * x * x * x; };
    double y[6];
    const double h = 0.01;
    for (int i = 0; i < 6; ++i) y[i] = f(double(i - 5) * h);
    EXPECT_NEAR(cubicFitSlopeAtEnd(y, 6, h), 0.3, 1e-9);
    for (int i = 0; i < 6; ++i) y[i] = f(double(i) * h);
    EXPECT_NEAR(cubicFitSlopeAtStart(y, 6, h), 0.3, 1e-9);
}
