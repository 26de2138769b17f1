// Real floors: the voxel follows the scan's own point spacing, gaps in a level floor are bridged, unseen floor makes
// no narrow passage, and a scan snapped to a 5 cm lattice (as occupancy maps export them) still gives one floor per
// room and routes every reachable truth pair.
#include "../../support/builtin_gait.h"
#include "../../support/synthetic_model.h"

#include "core/context.h"
#include "grid/point_spacing.h"
#include "grid/sparse_grid.h"
#include "model/model_build.h"
#include "navgraph/navgraph.h"
#include "route/route.h"
#include "scenes/scenes.h"
#include "walk/walk.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <random>

using namespace host;

namespace {

/// Points on a regular grid of `pitch` over [x0, x1) × [y0, y1) at height z, cell centres.
void addFloor(PointCloud& c, double x0, double y0, double x1, double y1, double z, double pitch) {
    for (double y = y0 + 0.5 * pitch; y < y1; y += pitch)
        for (double x = x0 + 0.5 * pitch; x < x1; x += pitch) c.positions.emplace_back(float(x), float(y), float(z));
}

ModelConfig cpuModel(double voxel) {
    ModelConfig mc;
    mc.device = Device::Cpu;
    mc.grid.voxelSize = voxel;
    return mc;
}

} // namespace

// A lattice gives its pitch; a dense grid its own, finer spacing. Exact to float rounding of the coordinates.
TEST(PointSpacing, ALatticeGivesItsPitch) {
    Context ctx;
    for (double pitch : {0.01, 0.05, 0.12}) {
        PointCloud c;
        addFloor(c, 0, 0, 3, 3, 0, pitch);
        addFloor(c, 0, 0, 3, 3, 2.5, pitch); // a ceiling: more than one surface changes nothing
        auto s = estimatePointSpacing(ctx, c);
        ASSERT_TRUE(s.ok()) << s.error().message;
        EXPECT_NEAR(s->nearest, pitch, 1e-5) << pitch;
        // 0.25 m cells hold whole rows of a pitch that divides them: exact; 0.12 m puts 2 or 3 rows in a cell.
        if (pitch < 0.1) {
            EXPECT_NEAR(s->coverage, pitch, 1e-5) << pitch;
        }
        EXPECT_NEAR(s->spacing(), pitch, 0.3 * pitch) << pitch;
    }
    // Scan lines 2 cm apart along, 20 cm across (a far floor): the nearest neighbours see the 2 cm, the coverage the
    // sparse floor (0.25 m / √(12.5 × 1.25 points)), and the model goes by the coverage.
    PointCloud lines;
    for (double y = 0.1; y < 4; y += 0.2)
        for (double x = 0.01; x < 4; x += 0.02) lines.positions.emplace_back(float(x), float(y), 0.f);
    auto l = estimatePointSpacing(ctx, lines);
    ASSERT_TRUE(l.ok());
    EXPECT_NEAR(l->nearest, 0.02, 1e-5);
    EXPECT_GT(l->coverage, 0.05);
    EXPECT_LT(l->coverage, 0.08);
    PointCloud empty;
    EXPECT_FALSE(estimatePointSpacing(ctx, empty).ok());
}

// The hash-table counts and the cell filter give the figures of the definitions (grid/sparse_grid.h), to the bit:
// the coverage median over every occupied cell's count, the nearest-neighbour median by brute force over all points;
// and the estimator fed in chunks gives the same as the whole cloud at once.
TEST(PointSpacing, HashCountsGiveTheDefinitionsFigures) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    std::normal_distribution<float> noise(0.f, 0.003f);
    PointCloud c; // a floor, a wall and a far sparse patch, at three densities, with range noise and duplicates
    for (int i = 0; i < 30000; ++i) c.positions.emplace_back(6 * u(rng), 4 * u(rng), noise(rng));
    for (int i = 0; i < 20000; ++i) c.positions.emplace_back(6 * u(rng), 4.f + noise(rng), 2.5f * u(rng));
    for (int i = 0; i < 3000; ++i) c.positions.emplace_back(20 + 8 * u(rng), -10 + 8 * u(rng), 1 + noise(rng));
    for (int i = 0; i < 200; ++i) c.positions.push_back(c.positions[size_t(i) * 97]);
    const size_t n = c.size(), samples = 700;

    std::map<std::array<int64_t, 3>, uint64_t> cells;
    for (const auto& p : c.positions)
        ++cells[{int64_t(std::floor(double(p.x) * 4 + 0.37)), int64_t(std::floor(double(p.y) * 4 + 0.37)),
                 int64_t(std::floor(double(p.z) * 4 + 0.37))}];
    std::vector<float> cover;
    for (const auto& [cell, count] : cells) cover.push_back(float(0.25 / std::sqrt(double(count))));
    std::nth_element(cover.begin(), cover.begin() + ptrdiff_t(cover.size() / 2), cover.end());
    std::vector<float> nearest;
    for (size_t k = 0; k < samples; ++k) {
        const glm::vec3 q = c.positions[(k * n + n / (2 * samples)) / samples];
        float best = std::numeric_limits<float>::infinity();
        for (const auto& p : c.positions)
            if (const float d = glm::length(p - q); d > 1e-6f && d < best) best = d;
        nearest.push_back(best);
    }
    std::nth_element(nearest.begin(), nearest.begin() + ptrdiff_t(samples / 2), nearest.end());

    Context ctx;
    auto whole = estimatePointSpacing(ctx, c, samples);
    ASSERT_TRUE(whole.ok()) << whole.error().message;
    EXPECT_EQ(whole->coverage, double(cover[cover.size() / 2]));
    EXPECT_EQ(whole->nearest, double(nearest[samples / 2]));

    PointSpacingEstimator est(n, samples);
    const size_t chunk = 7777;
    for (size_t i = 0; i < n; i += chunk) est.addCoverage(c.positions.data() + i, std::min(chunk, n - i));
    while (est.beginPass()) {
        for (size_t i = n; i > 0;) { // in another order than the cloud's: the passes allow any
            const size_t at = i > chunk ? i - chunk : 0;
            est.addNearest(c.positions.data() + at, i - at);
            i = at;
        }
        est.endPass();
    }
    EXPECT_EQ(est.result().coverage, whole->coverage);
    EXPECT_EQ(est.result().nearest, whole->nearest);
}

// Cell counts through many growths, with keys that differ only in their high bits (a row of cells along x): the
// counts of a std::map.
TEST(PointSpacing, CellCountsCountEveryKey) {
    CellCounts counts;
    std::map<uint64_t, uint64_t> ref;
    std::mt19937_64 rng(3);
    for (int i = 0; i < 200000; ++i) {
        const uint64_t key = i % 2 ? uint64_t(i % 5000) << 42 : rng() % 30000;
        const uint64_t add = 1 + uint64_t(i % 3);
        counts.add(key, add);
        ref[key] += add;
    }
    std::map<uint64_t, uint64_t> got;
    counts.forEach([&](uint64_t key, uint64_t count) { got[key] += count; });
    EXPECT_EQ(counts.size(), ref.size());
    EXPECT_EQ(got, ref);
}

// The model takes the larger of 1/√density and the spacing, unless --voxel is given, and records which.
TEST(PointSpacing, TheModelTakesTheCoarserVoxelAndSaysSo) {
    Context ctx;
    PointCloud lattice;
    addFloor(lattice, 0, 0, 4, 4, 0.025, 0.05);
    auto m = buildEnvironmentModel(ctx, cpuModel(0), lattice);
    ASSERT_TRUE(m.ok()) << m.error().message;
    EXPECT_NEAR(m->model.voxelSize, 0.05, 1e-12);
    EXPECT_EQ(m->model.voxelFrom, "spacing");
    EXPECT_NEAR(m->model.pointSpacing, 0.05, 1e-5);
    // One point per voxel, every voxel of the floor occupied: one walk surface.
    EXPECT_EQ(m->model.surfaces.size(), 1u);

    auto given = buildEnvironmentModel(ctx, cpuModel(0.03), lattice);
    ASSERT_TRUE(given.ok());
    EXPECT_NEAR(given->model.voxelSize, 0.03, 1e-12);
    EXPECT_EQ(given->model.voxelFrom, "voxel");

    PointCloud dense;
    addFloor(dense, 0, 0, 2, 2, 0, 0.01);
    auto d = buildEnvironmentModel(ctx, cpuModel(0), dense);
    ASSERT_TRUE(d.ok());
    EXPECT_NEAR(d->model.voxelSize, 1 / std::sqrt(1000.0), 1e-12);
    EXPECT_EQ(d->model.voxelFrom, "density");
    EXPECT_NEAR(d->model.pointSpacing, 0.01, 1e-5);
}

// A flight scanned as sparsely as office-small's (45 points on a 28 cm × 1.5 m tread, 10 cm apart on
// average, 20 on each riser) at a voxel from such a scan's spacing (1/7 m, two voxels per tread): the normals'
// spheres (3 voxels, 43 cm) see one 30° slope and no tread is a walk point by its normal; the level test gives most
// treads walk points at their own height, facing up. A 30° slope and a wall sampled alike get none, and a ceiling
// (facing down) none either.
TEST(LevelTreads, TreadsOfASparseFlightAtACoarseVoxelAreWalkPoints) {
    Context ctx;
    PointCloud c;
    addFloor(c, -1, 0, 1, 1.5, 0, 0.1);
    const int steps = 10;
    const double riser = 0.16, tread = 0.28;
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 1; k <= steps; ++k) { // 45 points on each tread (10 cm apart on average), 20 on each riser
        const double x0 = 1 + tread * (k - 1), z = riser * k;
        for (int i = 0; i < 45; ++i)
            c.positions.emplace_back(float(x0 + tread * u(rng)), float(1.5 * u(rng)), float(z));
        for (int i = 0; i < 20; ++i)
            c.positions.emplace_back(float(x0), float(1.5 * u(rng)), float(z - riser * u(rng)));
    }
    const double top = 1 + tread * steps;
    addFloor(c, top, 0, top + 2, 1.5, riser * steps, 0.1);
    // A 30° slope beside it (lines across it 10 cm apart), a wall and a ceiling over the lower floor.
    for (double x = 0.05; x < 3; x += 0.1)
        for (double y = 0.05; y < 1.5; y += 0.1)
            c.positions.emplace_back(float(x), float(y + 3), float(x * std::tan(M_PI / 6)));
    for (double x = 0.05; x < 3; x += 0.1)
        for (double z = 0.05; z < 2; z += 0.1) c.positions.emplace_back(float(x), 6.f, float(z));
    addFloor(c, -1, 0, 0.9, 1.5, 2.6, 0.1);

    auto treadsWithWalk = [&](const ModelBuild& mb, int& slopeWalk, int& ceilingWalk, int& up) {
        const EnvironmentModel& m = mb.model;
        std::vector<int> perTread(steps + 1, 0);
        slopeWalk = ceilingWalk = up = 0;
        for (size_t i = 0; i < m.size(); ++i) {
            if (!m.isWalk[i]) continue;
            const glm::dvec3 p = glm::dvec3(m.points[i]) + m.origin;
            if (p.y > 2.9) ++slopeWalk; // the slope (y 3-4.5) or the wall (y 6)
            if (p.z > 2.5 && p.x < 1) ++ceilingWalk;
            if (p.x > 1 && p.x < top && p.y < 1.5) {
                const int k = int(std::lround(p.z / riser));
                // A walk point at its tread's height (within the level band), facing up.
                if (k >= 1 && k <= steps && std::abs(p.z - riser * k) < 0.03 && m.normals[i].z > 0.99f) {
                    ++perTread[size_t(k)];
                    ++up;
                }
            }
        }
        return int(std::count_if(perTread.begin() + 1, perTread.end(), [](int n) { return n > 0; }));
    };
    ModelConfig mc = cpuModel(1.0 / 7);
    mc.treads.enabled = false;
    auto before = buildEnvironmentModel(ctx, mc, c);
    ASSERT_TRUE(before.ok()) << before.error().message;
    int slopeWalk = 0, ceilingWalk = 0, up = 0;
    EXPECT_LE(treadsWithWalk(*before, slopeWalk, ceilingWalk, up), 2);
    mc.treads.enabled = true;
    auto after = buildEnvironmentModel(ctx, mc, c);
    ASSERT_TRUE(after.ok()) << after.error().message;
    EXPECT_GE(treadsWithWalk(*after, slopeWalk, ceilingWalk, up), 8) << up << " walk points on the treads";
    EXPECT_EQ(slopeWalk, 0);
    EXPECT_EQ(ceilingWalk, 0);
    // At the density's 3.16 cm voxel the stage is off (the normals resolve treads there): the model as before.
    ModelConfig fine = cpuModel(1 / std::sqrt(1000.0));
    auto on = buildEnvironmentModel(ctx, fine, c);
    fine.treads.enabled = false;
    auto off = buildEnvironmentModel(ctx, fine, c);
    ASSERT_TRUE(on.ok() && off.ok());
    EXPECT_EQ(on->model.isWalk, off->model.isWalk);
    EXPECT_EQ(on->model.normals, off->model.normals);
}

// A 0.25 m gap across a level floor is bridged; a 0.5 m one is not; nor is a 0.25 m gap with a 10 cm step across it
// (the walkable step tolerance of the surfaces is one voxel, 5 cm) or with a wall standing in it.
TEST(GapBridging, LevelGapsUpToThirtyCentimetresAreBridged) {
    Context ctx;
    auto surfacesWith = [&](double gap, double farZ, bool wall) {
        PointCloud c;
        addFloor(c, 0, 0, 2, 2, 0, 0.01);
        addFloor(c, 2 + gap, 0, 4 + gap, 2, farZ, 0.01);
        if (wall) // a low wall of 0.4 m whose foot the scan did not see, in the middle of the gap
            for (double y = 0.005; y < 2; y += 0.01)
                for (double z = 0.15; z < 0.4; z += 0.01) c.positions.emplace_back(float(2 + gap / 2), float(y), z);
        auto m = buildEnvironmentModel(ctx, cpuModel(0.05), c);
        EXPECT_TRUE(m.ok()) << m.error().message;
        return m.ok() ? m->model.surfaces.size() : size_t(0);
    };
    EXPECT_EQ(surfacesWith(0.25, 0, false), 1u);
    EXPECT_EQ(surfacesWith(0.5, 0, false), 2u);
    EXPECT_EQ(surfacesWith(0.25, 0.10, false), 2u);
    EXPECT_EQ(surfacesWith(0.25, 0, true), 2u);
    // A 1.2 m gap is bridged under a scanner station (its blind spot), not elsewhere.
    for (bool station : {true, false}) {
        PointCloud c;
        addFloor(c, 0, 0, 2, 2, 0, 0.01);
        addFloor(c, 3.2, 0, 5, 2, 0, 0.01);
        if (station) c.scannerOrigins.emplace_back(2.6, 1.0, 1.6);
        auto m = buildEnvironmentModel(ctx, cpuModel(0.05), c);
        ASSERT_TRUE(m.ok()) << m.error().message;
        EXPECT_EQ(m->model.surfaces.size(), station ? 1u : 2u) << (station ? "under a station" : "no station");
    }
    SurfacesConfig off;
    off.maxGap = 0;
    off.blindRadius = 0;
    ModelConfig mc = cpuModel(0.05);
    mc.surfaces = off;
    PointCloud c;
    addFloor(c, 0, 0, 2, 2, 0, 0.01);
    addFloor(c, 2.25, 0, 4, 2, 0, 0.01);
    auto m = buildEnvironmentModel(ctx, mc, c);
    ASSERT_TRUE(m.ok());
    EXPECT_EQ(m->model.surfaces.size(), 2u) << "maxGap = 0 turns the bridging off";
}

// Across a 0.25 m gap, a thin level bar (one voxel high, across the whole gap's length) stands from two voxels to the
// clear height (0.5 m, 10 voxels of 5 cm) above the floor: the search across the gap stops there, at each height in
// turn (every place in a brick's column of eight voxels, the ends of the column's run in each brick included); a bar
// above the clear height does not stop it.
TEST(GapBridging, AnythingUpToTheClearHeightInTheGapEndsTheBridge) {
    Context ctx;
    for (int j = 2; j <= 12; ++j) {
        PointCloud c;
        addFloor(c, 0, 0, 2, 2, 0.02, 0.01);
        addFloor(c, 2.25, 0, 4.25, 2, 0.02, 0.01);
        for (double y = 0.005; y < 2; y += 0.01) // in the gap's third column, [2.10, 2.15) m
            for (double x = 2.11; x < 2.145; x += 0.01)
                c.positions.emplace_back(float(x), float(y), float(0.02 + 0.05 * j));
        auto m = buildEnvironmentModel(ctx, cpuModel(0.05), c);
        ASSERT_TRUE(m.ok()) << m.error().message;
        const EnvironmentModel& model = m->model;
        auto surfaceNear = [&](glm::vec3 p) {
            size_t best = 0;
            for (size_t i = 1; i < model.points.size(); ++i)
                if (glm::length(model.points[i] - p) < glm::length(model.points[best] - p)) best = i;
            return model.surfaceId[best];
        };
        const glm::vec3 local = -glm::vec3(model.origin);
        const int32_t a = surfaceNear(local + glm::vec3(1.0f, 1.0f, 0.02f));
        const int32_t b = surfaceNear(local + glm::vec3(3.2f, 1.0f, 0.02f));
        ASSERT_GE(a, 0) << "bar " << j << " voxels up";
        ASSERT_GE(b, 0) << "bar " << j << " voxels up";
        EXPECT_EQ(a == b, j > 10) << "bar " << j << " voxels up";
    }
}

// A corridor 2 m wide between walls whose floor the scan saw only in a 0.4 m strip over 1 m of its length (the rest
// unseen, too wide to fill): no obstacle point lies within 0.8 m of the strip, so there is no narrow passage and the
// edges across it are as wide as the corridor.
TEST(PhantomPassage, AGapInTheFloorPointsIsNoNarrowPassage) {
    testsupport::SyntheticModel g(0.05);
    g.floor(0, 0, 3.5, 2, 0, 1);
    g.floor(3.5, 0.8, 4.5, 1.2, 0, 1);
    g.floor(4.5, 0, 8, 2, 0, 1);
    g.solid(-0.2, -0.2, 8.2, 0, 0, 2.5);
    g.solid(-0.2, 2, 8.2, 2.2, 0, 2.5);
    g.solid(-0.2, 0, 0, 2, 0, 2.5);
    g.solid(8, 0, 8.2, 2, 0, 2.5);
    const EnvironmentModel model = g.build();
    Context ctx;
    auto graph = buildNavGraph(ctx, NavGraphConfig{}, model);
    ASSERT_TRUE(graph.ok()) << graph.error().message;
    for (const auto& b : graph->barriers)
        EXPECT_NE(b.kind, BarrierKind::NarrowPassage)
            << "a passage " << b.value << " m wide at (" << b.position.x << ", " << b.position.y << ")";
    NodeLocator loc(*graph);
    const int32_t a = loc.nearest({1, 1, 0}), b = loc.nearest({7, 1, 0});
    ASSERT_GE(a, 0);
    ASSERT_GE(b, 0);
    EXPECT_EQ(graph->nodes[size_t(a)].component, graph->nodes[size_t(b)].component);
    for (const auto& e : graph->edges) {
        const auto& p = graph->nodes[e.a].position;
        const auto& q = graph->nodes[e.b].position;
        if (std::min(p.x, q.x) < 4 && std::max(p.x, q.x) > 4) { // across the strip: the walls are 0.8 m away
            EXPECT_GE(e.minWidth(), 1.5f) << "edge at x " << p.x << ".." << q.x;
        }
    }
    // The node radii still keep to the seen floor: nothing stands on the unseen part.
    for (const auto& n : graph->nodes)
        if (n.position.x > 3.6f && n.position.x < 4.4f) {
            EXPECT_LE(n.radius, 0.25f);
        }
}

// A landing at the top of a flight, 1.6 m wide between walls, with a scanner 1.5 m above it: its blind spot (1 m round)
// spans the landing from wall to wall, and the floor there shows only in the strips at the walls' feet, whose points
// have no upright normal (the corner). Along x the blind spot has the flight on one side, so only the strips
// enclose it: the landing is filled, the graph crosses it, and a node there has the walls' clearance.
TEST(BlindSpot, AFloorSeenOnlyAtTheWallsFeetIsFilledUnderTheScanner) {
    testsupport::SyntheticModel g(0.05);
    for (int k = 0; k < 4; ++k) { // a flight up to the landing: treads 0.28 m, risers 0.16 m
        const double x1 = 1.2 - 0.28 * k, z = 1.0 - 0.16 * (k + 1);
        g.floor(x1 - 0.28, 0, x1, 1.6, z, 1 + k);
        g.riserAcrossY(0, 1.6, x1, z, z + 0.16, false);
    }
    g.floor(1.2, 0, 4, 1.6, 1.0, 10); // the landing
    g.solid(-0.2, -0.2, 4.2, 0, 0, 3);
    g.solid(-0.2, 1.6, 4.2, 1.8, 0, 3);
    g.solid(4, 0, 4.2, 1.6, 0, 3);
    EnvironmentModel full = g.build();
    const glm::vec3 station(2.0f, 0.8f, 2.5f);
    EnvironmentModel model = full;
    model.points.clear(), model.normals.clear(), model.isWalk.clear(), model.surfaceId.clear();
    for (size_t i = 0; i < full.points.size(); ++i) {
        const glm::vec3 p = full.points[i];
        const float r = std::hypot(p.x - station.x, p.y - station.y);
        if (r < 1.0f && std::abs(p.z - 1.0f) < 0.03f && full.isWalk[i]) {
            if (p.y > 0.05f && p.y < 1.55f) continue; // unseen
            model.points.push_back(p);                // the wall's foot: the floor, with the corner's tilted normal
            model.normals.push_back(glm::normalize(glm::vec3(0, p.y < 0.8f ? 1 : -1, 1)));
            model.isWalk.push_back(0);
            model.surfaceId.push_back(-1);
            continue;
        }
        model.points.push_back(p), model.normals.push_back(full.normals[i]);
        model.isWalk.push_back(full.isWalk[i]), model.surfaceId.push_back(full.surfaceId[i]);
    }
    model.scannerOrigins.push_back(glm::dvec3(station));
    Context ctx;
    auto graph = buildNavGraph(ctx, NavGraphConfig{}, model);
    ASSERT_TRUE(graph.ok()) << graph.error().message;
    NodeLocator loc(*graph);
    const int32_t a = loc.nearest({0.8, 0.8, 0.68}), b = loc.nearest({3.6, 0.8, 1.0});
    ASSERT_GE(a, 0);
    ASSERT_GE(b, 0);
    EXPECT_EQ(graph->nodes[size_t(a)].component, graph->nodes[size_t(b)].component) << "the landing is crossed";
    float best = 0;
    for (const auto& n : graph->nodes)
        if (std::hypot(n.position.x - 2.0f, n.position.y - 0.8f) < 0.3f && std::abs(n.position.z - 1.0f) < 0.05f)
            best = std::max(best, n.radius);
    EXPECT_GE(best, 0.5f) << "the node under the scanner keeps the walls' clearance (0.8 m)";
}

// The narrow preset snapped to a 5 cm lattice (one point per occupied cell, no normals): the model picks 5 cm voxels
// from the spacing, each room's floor is one walk surface and every adult truth pair gets the truth's answer. (What the
// normals cost per voxel there against the raw scan is measured in the log, not asserted: timings are no test.)
TEST(Lattice, TheNarrowPresetOnAFiveCentimetreLattice) {
    Context ctx;
    auto scene = scenes::loadPreset(ctx, "narrow");
    ASSERT_TRUE(scene.ok()) << scene.error().message;
    scenes::ScanConfig sc;
    sc.targetPoints = 600000; // dense enough that every floor cell of 5 cm holds a point, as an occupancy map's
    auto scan = scenes::scanScene(ctx, sc, *scene);
    ASSERT_TRUE(scan.ok()) << scan.error().message;
    auto lattice = scenes::snapToLattice(scan->cloud, 0.05);
    ASSERT_TRUE(lattice.ok()) << lattice.error().message;
    EXPECT_TRUE(lattice->normals.empty() && lattice->intensity.empty());
    EXPECT_EQ(lattice->station.size(), lattice->size());
    EXPECT_EQ(lattice->scannerOrigins.size(), scan->cloud.scannerOrigins.size());
    EXPECT_LT(lattice->size(), scan->cloud.size() / 3);

    Context latticeCtx;
    ModelConfig mc;
    mc.device = Device::Cpu;
    auto built = buildEnvironmentModel(latticeCtx, mc, *lattice);
    ASSERT_TRUE(built.ok()) << built.error().message;
    const EnvironmentModel& m = built->model;
    EXPECT_EQ(m.voxelFrom, "spacing");
    EXPECT_NEAR(m.voxelSize, 0.05, 1e-9);

    // One floor surface per room: ≥ 95 % of the walk points on a truth room lie in one model surface.
    std::map<int, std::map<int32_t, size_t>> perRoom;
    for (size_t i = 0; i < m.size(); ++i) {
        if (!m.isWalk[i]) continue;
        const scenes::TruthSurface* t = scene->truth.surfaceAt(m.origin + glm::dvec3(m.points[i]), 0.06);
        if (t && t->kind == "room" && t->area > 2) ++perRoom[t->id][m.surfaceId[i]];
    }
    EXPECT_FALSE(perRoom.empty());
    for (const auto& [room, counts] : perRoom) {
        size_t total = 0, best = 0;
        for (const auto& [sid, n] : counts) {
            total += n;
            if (sid >= 0) best = std::max(best, n);
        }
        EXPECT_GE(double(best), 0.95 * double(total)) << scene->truth.surface(room)->name;
    }

    auto graph = buildNavGraph(ctx, NavGraphConfig{}, m);
    ASSERT_TRUE(graph.ok()) << graph.error().message;
    RoutePlanner planner(m, *graph);
    for (const auto& pair : scene->truth.pairs) {
        RouteQuery q{pair.start, pair.goal, *loadProfile("adult"), *parsePreference("shortest")};
        auto r = planner.plan(ctx, RouteConfig{}, q);
        ASSERT_TRUE(r.ok()) << pair.name << ": " << r.error().message;
        EXPECT_EQ(r->reachable, pair.reachable) << pair.name << ": " << r->reason;
    }
}

namespace {

/// A floor 3 m × 1.2 m at z = 0 and a flight of five 16 cm risers and 30 cm treads up from x = 3 m to a landing at
/// 0.80 m, scanned densely (about 25 points per 5 cm cell) with 3 mm of range noise along each surface's normal.
PointCloud floorAndFlight(uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    std::normal_distribution<float> noise(0.f, 0.003f);
    PointCloud c;
    auto area = [&](float x0, float x1, float z0, float z1, bool level) {
        const float extent = level ? (x1 - x0) * 1.2f : (z1 - z0) * 1.2f;
        for (int i = 0, n = int(extent * 10000); i < n; ++i) {
            const float y = 1.2f * u(rng);
            if (level)
                c.positions.emplace_back(x0 + (x1 - x0) * u(rng), y, z0 + noise(rng));
            else
                c.positions.emplace_back(x0 + noise(rng), y, z0 + (z1 - z0) * u(rng));
        }
    };
    area(0.f, 3.f, 0.f, 0.f, true);
    for (int k = 1; k <= 5; ++k) {
        const float x = 3.f + 0.3f * float(k - 1), z = 0.16f * float(k);
        area(x, x, z - 0.16f, z, false);                   // riser
        area(x, k == 5 ? x + 0.8f : x + 0.3f, z, z, true); // tread (the last one a landing)
    }
    return c;
}

} // namespace

// On a lattice whose cell boundaries pass through the floor (z = 0) and the landing (0.80 m), each of them fills the
// cells on both sides and its centroids take two heights 5 cm apart. The floor is the boundary: every walk point of
// the floor and of the landing lies on it (to float rounding, 0.1 mm), the treads that lie inside one layer keep their
// cell's centre (within half a pitch of the truth), the flight stays one walk-connected component, and the raw scan
// is no lattice (its points stay where the centroids put them).
TEST(Lattice, AFloorOnACellBoundaryIsOneLevelSurface) {
    Context ctx;
    const PointCloud raw = floorAndFlight(7);
    auto lattice = scenes::snapToLattice(raw, 0.05);
    ASSERT_TRUE(lattice.ok()) << lattice.error().message;
    auto built = buildEnvironmentModel(ctx, cpuModel(0.05), *lattice);
    ASSERT_TRUE(built.ok()) << built.error().message;
    const EnvironmentModel& m = built->model;
    EXPECT_NEAR(m.latticePitch, 0.05, 1e-9);

    size_t floorWalk = 0, floorOff = 0, landingWalk = 0, landingOff = 0, treadWalk = 0, treadOff = 0;
    for (size_t i = 0; i < m.size(); ++i) {
        if (!m.isWalk[i]) continue;
        const glm::dvec3 p = m.origin + glm::dvec3(m.points[i]);
        if (p.y < 0.1 || p.y > 1.1) continue; // the flight's open sides
        if (p.x > 0.1 && p.x < 2.9 && p.z < 0.1) {
            ++floorWalk;
            floorOff += std::abs(p.z) > 1e-4;
        } else if (p.x > 4.3 && p.x < 4.9 && p.z > 0.7) {
            ++landingWalk;
            landingOff += std::abs(p.z - 0.8) > 1e-4;
        } else if (p.x > 3.05 && p.x < 4.15 && std::fmod(p.x - 3.0, 0.3) > 0.05 && std::fmod(p.x - 3.0, 0.3) < 0.25) {
            ++treadWalk;
            const double truth = 0.16 * std::ceil((p.x - 3.0) / 0.3);
            treadOff += std::abs(p.z - truth) > 0.025 + 1e-4;
        }
    }
    EXPECT_GT(floorWalk, 1000u);
    EXPECT_LE(double(floorOff), 0.01 * double(floorWalk)) << "floor walk points off z = 0";
    EXPECT_GT(landingWalk, 200u);
    EXPECT_LE(double(landingOff), 0.02 * double(landingWalk)) << "landing walk points off z = 0.80 m";
    EXPECT_GT(treadWalk, 100u);
    EXPECT_EQ(treadOff, 0u) << "tread walk points more than half a pitch off their tread";

    auto graph = buildNavGraph(ctx, NavGraphConfig{}, m);
    ASSERT_TRUE(graph.ok()) << graph.error().message;
    NodeLocator locator(*graph);
    const int32_t a = locator.nearest(glm::vec3(glm::dvec3(1.0, 0.6, 0.0) - m.origin));
    const int32_t b = locator.nearest(glm::vec3(glm::dvec3(4.6, 0.6, 0.8) - m.origin));
    ASSERT_GE(a, 0);
    ASSERT_GE(b, 0);
    EXPECT_EQ(graph->nodes[size_t(a)].component, graph->nodes[size_t(b)].component) << "the flight connects";

    auto rawBuilt = buildEnvironmentModel(ctx, cpuModel(0.05), raw);
    ASSERT_TRUE(rawBuilt.ok()) << rawBuilt.error().message;
    EXPECT_EQ(rawBuilt->model.latticePitch, 0.0) << "a raw scan is no lattice";
}

namespace {

/// The office's flight (16 cm risers, 28 cm treads) from a floor at z = 0 at x = 3 m: eight risers up to a landing
/// at 1.28 m, scanned densely with 3 mm of range noise. On a 5 cm lattice only the risers at x = 3.00 and 4.40 m lie on
/// cell boundaries, and only the floor and the tread at 0.80 m.
PointCloud officeFlight(uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    std::normal_distribution<float> noise(0.f, 0.003f);
    PointCloud c;
    auto area = [&](float x0, float x1, float z0, float z1, bool level) {
        const float extent = level ? (x1 - x0) * 1.2f : (z1 - z0) * 1.2f;
        for (int i = 0, n = int(extent * 10000); i < n; ++i) {
            const float y = 1.2f * u(rng);
            if (level)
                c.positions.emplace_back(x0 + (x1 - x0) * u(rng), y, z0 + noise(rng));
            else
                c.positions.emplace_back(x0 + noise(rng), y, z0 + (z1 - z0) * u(rng));
        }
    };
    area(0.f, 3.f, 0.f, 0.f, true);
    for (int k = 1; k <= 8; ++k) {
        const float x = 3.f + 0.28f * float(k - 1), z = 0.16f * float(k);
        area(x, x, z - 0.16f, z, false);
        area(x, k == 8 ? x + 0.8f : x + 0.28f, z, z, true);
    }
    return c;
}

} // namespace

// The office's flight on a 5 cm lattice: a tread is one level surface, so all its walk points lie at one height (to
// float rounding), within half a pitch of the truth, over the whole tread and the cell beyond each of its edges (the
// lattice moves an edge by up to half a cell). Each column's cells alone put the tread at 0.96 m, behind the riser on
// the boundary at x = 4.40 m, at three heights 25 mm apart (the riser's cells beside it taken for level): a foot on it
// rested on one and went 25 mm into the next.
TEST(Lattice, EachTreadOfAFlightIsOneHeight) {
    Context ctx;
    auto lattice = scenes::snapToLattice(officeFlight(11), 0.05);
    ASSERT_TRUE(lattice.ok()) << lattice.error().message;
    auto built = buildEnvironmentModel(ctx, cpuModel(0.05), *lattice);
    ASSERT_TRUE(built.ok()) << built.error().message;
    const EnvironmentModel& m = built->model;
    ASSERT_NEAR(m.latticePitch, 0.05, 1e-9);

    for (int k = 0; k <= 8; ++k) {
        const double truth = 0.16 * k;
        const double x0 = k == 0 ? 0.2 : 3.0 + 0.28 * (k - 1), x1 = k == 0 ? 3.0 : k == 8 ? x0 + 0.75 : x0 + 0.28;
        double lo = 1e9, hi = -1e9;
        size_t n = 0;
        for (size_t i = 0; i < m.size(); ++i) {
            if (!m.isWalk[i]) continue;
            const glm::dvec3 p = m.origin + glm::dvec3(m.points[i]);
            if (p.y < 0.1 || p.y > 1.1 || p.x < x0 - 0.05 || p.x > x1 + 0.05 || std::abs(p.z - truth) > 0.06) continue;
            lo = std::min(lo, p.z);
            hi = std::max(hi, p.z);
            ++n;
        }
        EXPECT_GT(n, 50u) << "tread at " << truth;
        EXPECT_LE(hi - lo, 1e-4) << "tread at " << truth << " m: walk points from " << lo << " to " << hi;
        EXPECT_LE(std::max(hi - truth, truth - lo), 0.025 + 1e-4) << "tread at " << truth;
    }
}

// The office's flight on a 5 cm lattice walked up and down with the built-in gait along y = 0.6 m: both walks reach
// their goal within the contact bounds against the walk points (penetration and float ≤ 5 mm, slip ≤ 1 mm) with one
// footprint per tread. With each column's cells alone the tread at 0.96 m read as three heights and a foot went
// 25 mm into it.
TEST(Lattice, TheOfficeFlightIsWalkedWithinTheContactBounds) {
    Context ctx;
    auto lattice = scenes::snapToLattice(officeFlight(11), 0.05);
    ASSERT_TRUE(lattice.ok()) << lattice.error().message;
    auto built = buildEnvironmentModel(ctx, cpuModel(0.05), *lattice);
    ASSERT_TRUE(built.ok()) << built.error().message;
    const EnvironmentModel& m = built->model;
    auto groundAt = [](double x) { return x < 3.0 ? 0.0 : 0.16 * std::min(8, 1 + int(std::floor((x - 3.0) / 0.28))); };
    for (const bool up : {true, false}) {
        const double x0 = up ? 0.8 : 5.5, x1 = up ? 5.5 : 0.8, dir = up ? 1 : -1;
        Trajectory t;
        for (double x = x0; dir * (x1 - x) >= -1e-9; x += 0.1 * dir) {
            const glm::dvec3 f = glm::dvec3(x, 0.6, groundAt(x)) - m.origin;
            t.floor.push_back(f);
            t.points.push_back(f + glm::dvec3(0, 0, 0.95));
        }
        t.length = std::abs(x1 - x0);
        const auto& ref = testsupport::builtinGait();
        auto w = synthesiseWalk(ctx, WalkConfig{}, m, t, ref, ref.motion.body);
        ASSERT_TRUE(w) << w.error().message;
        const char* way = up ? "up" : "down";
        EXPECT_TRUE(w->reachedGoal) << way << ": " << w->stopReason;
        EXPECT_LE(w->metrics.penetrationMm, 5.0) << way;
        EXPECT_LE(w->metrics.floatMm, 5.0) << way;
        EXPECT_LE(w->metrics.footSlipMm, 1.0) << way;
        std::map<int, int> onTread; // footprints per tread, by the middle of the sole
        for (const auto& f : w->footprints) {
            const double x = f.heel.x + m.origin.x + 0.1 * std::cos(f.yaw);
            if (f.step >= 0 && x > 3.0 && x < 4.96) ++onTread[1 + int(std::floor((x - 3.0) / 0.28))];
        }
        for (int k = 1; k <= 7; ++k) EXPECT_EQ(onTread[k], 1) << way << ": tread " << k;
    }
}
