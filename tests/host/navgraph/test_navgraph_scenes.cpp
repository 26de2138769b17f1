// The navigation graph on the built-in scenes, through the whole pipeline (simulated scan → model on the CPU → graph),
// against the scenes' truth.
#include "model/model_build.h"
#include "navgraph/navgraph.h"
#include "scenes/scenes.h"

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <vector>

namespace {

struct Pipeline {
    scenes::BuiltScene scene;
    host::EnvironmentModel model;
    host::NavGraph graph;
    double voxel = 0;
};

/// Scans a preset with about `points` points, builds the model at `voxel` on the CPU and the graph; once per preset.
const Pipeline& pipeline(const std::string& preset, size_t points, double voxel) {
    static std::map<std::string, std::unique_ptr<Pipeline>> cache;
    auto& p = cache[preset];
    if (p) return *p;
    p = std::make_unique<Pipeline>();
    host::Context ctx;
    auto scene = scenes::loadPreset(ctx, preset);
    if (!scene) ADD_FAILURE() << scene.error().message;
    p->scene = std::move(*scene);
    scenes::ScanConfig scfg;
    scfg.targetPoints = points;
    auto scan = scenes::scanScene(ctx, scfg, p->scene);
    if (!scan) ADD_FAILURE() << scan.error().message;
    host::ModelConfig mcfg;
    mcfg.grid.voxelSize = voxel;
    mcfg.device = host::Device::Cpu;
    auto built = host::buildEnvironmentModel(ctx, mcfg, scan->cloud);
    if (!built) ADD_FAILURE() << built.error().message;
    p->model = std::move(built->model);
    p->voxel = voxel;
    auto g = host::buildNavGraph(ctx, {}, p->model);
    if (!g)
        ADD_FAILURE() << g.error().message;
    else
        p->graph = std::move(*g);
    std::cout << preset << ": " << p->model.size() << " voxels, " << p->graph.nodes.size() << " nodes, "
              << p->graph.edges.size() << " edges, " << p->graph.barriers.size() << " barriers, "
              << p->graph.componentCount << " components\n";
    return *p;
}

glm::dvec3 local(const Pipeline& p, glm::dvec3 world) {
    return world - p.model.origin;
}

/// A point well inside a truth surface (the centre of its largest patch).
glm::dvec3 surfaceCentre(const scenes::TruthSurface& s) {
    const scenes::Patch* best = &s.patches.front();
    for (const auto& q : s.patches)
        if (q.rect.area() > best->rect.area()) best = &q;
    const glm::dvec2 c{0.5 * (best->rect.x0 + best->rect.x1), 0.5 * (best->rect.y0 + best->rect.y1)};
    return {c.x, c.y, best->heightAt(c)};
}

int32_t componentAt(const Pipeline& p, glm::dvec3 world) {
    host::NodeLocator loc(p.graph);
    const int32_t i = loc.nearest(glm::vec3(local(p, world)), 0.3f, 1.0f);
    return i < 0 ? -1 : p.graph.nodes[size_t(i)].component;
}

void checkBuilding(const Pipeline& p) {
    const auto& t = p.scene.truth;
    const auto& g = p.graph;
    // Every room, corridor, landing and the mezzanine lie in one component.
    int32_t main = -1;
    for (const auto& s : t.surfaces) {
        if (!s.walkable || (s.kind != "room" && s.kind != "corridor" && s.kind != "mezzanine")) continue;
        const int32_t c = componentAt(p, surfaceCentre(s));
        EXPECT_GE(c, 0) << s.name << ": no node";
        if (main < 0) main = c;
        EXPECT_EQ(c, main) << s.name << " is not connected to the rest";
    }
    // No edge passes through a wall.
    for (const auto& e : g.edges) {
        const glm::dvec3 a = glm::dvec3(g.nodes[e.a].position) + p.model.origin;
        const glm::dvec3 b = glm::dvec3(g.nodes[e.b].position) + p.model.origin;
        const scenes::Solid* hit = t.segmentHitsSolid(a + glm::dvec3(0, 0, 0.5), b + glm::dvec3(0, 0, 0.5));
        EXPECT_TRUE(hit == nullptr || hit->cls != scenes::SurfaceClass::Wall)
            << "edge through " << (hit ? hit->name : "") << " from " << a.x << "," << a.y << "," << a.z;
    }
    // Narrow passages are flagged, with their width to within a voxel (plus the scanner's noise).
    for (const auto& d : t.narrowPassages(g.config.minPassageWidth)) {
        bool found = false;
        for (const auto& b : g.barriers) {
            if (b.kind != host::BarrierKind::NarrowPassage) continue;
            if (glm::length(glm::dvec2(local(p, d.centre)) - glm::dvec2(b.position)) > 0.6) continue;
            found = true;
            EXPECT_NEAR(b.value, d.width, p.voxel + 0.01) << d.name;
        }
        EXPECT_TRUE(found) << d.name << " (" << d.width << " m) is not flagged";
    }
    // Door thresholds: reported, height within 5 mm.
    for (const auto& d : t.doors) {
        if (d.threshold < 0.01) continue;
        bool found = false;
        for (const auto& b : g.barriers) {
            if (b.kind != host::BarrierKind::SmallBarrier) continue;
            if (glm::length(glm::dvec2(local(p, d.centre)) - glm::dvec2(b.position)) > 0.5) continue;
            found = true;
            EXPECT_NEAR(b.value, d.threshold, 0.005) << d.name;
        }
        EXPECT_TRUE(found) << d.name << ": threshold of " << d.threshold << " m not reported";
    }
    // Radii: within one voxel of the true distance to the nearest obstacle, for 95 % of the nodes (the scan's
    // shadows behind furniture leave holes the truth does not know).
    size_t good = 0;
    for (const auto& n : g.nodes) {
        const double truth = t.distanceToNearestObstacle(glm::dvec3(n.position) + p.model.origin, 0.2, 1.8);
        good += std::abs(double(n.radius) - truth) <= p.voxel || double(n.radius) < truth;
    }
    EXPECT_GE(double(good), 0.95 * double(g.nodes.size()));
}

TEST(NavGraphScenes, NarrowPresetAgainstItsTruth) {
    checkBuilding(pipeline("narrow", 600000, 0.05));
}

TEST(NavGraphScenes, OfficeAgainstItsTruth) {
    // 3 million points: at half that the coarse preset's far corners are too sparse for 5 cm voxels (door D's 1 cm
    // threshold is lost and the upper flight breaks up).
    const auto& p = pipeline("office-small", 3000000, 0.05);
    checkBuilding(p);
    // The storeys connect only through the stairs: without stair edges the mezzanine is cut off.
    const auto& t = p.scene.truth;
    const scenes::TruthSurface *ground = nullptr, *upper = nullptr;
    for (const auto& s : t.surfaces) {
        if (s.kind == "corridor" && s.storey == 0 && !ground) ground = &s;
        if (s.kind == "mezzanine") upper = &s;
    }
    ASSERT_TRUE(ground && upper);
    host::NodeLocator loc(p.graph);
    const int32_t a = loc.nearest(glm::vec3(local(p, surfaceCentre(*ground))), 0.3f, 1.0f);
    const int32_t b = loc.nearest(glm::vec3(local(p, surfaceCentre(*upper))), 0.3f, 1.0f);
    ASSERT_GE(a, 0);
    ASSERT_GE(b, 0);
    EXPECT_EQ(p.graph.nodes[size_t(a)].component, p.graph.nodes[size_t(b)].component);
    std::vector<uint8_t> seen(p.graph.nodes.size(), 0);
    std::vector<uint32_t> stack{uint32_t(a)};
    seen[size_t(a)] = 1;
    while (!stack.empty()) {
        const uint32_t i = stack.back();
        stack.pop_back();
        for (uint32_t k = p.graph.adjStart[i]; k < p.graph.adjStart[i + 1]; ++k) {
            if (p.graph.edges[p.graph.adjEdges[k]].isStair) continue;
            const uint32_t j = p.graph.other(p.graph.adjEdges[k], i);
            if (!seen[j]) seen[j] = 1, stack.push_back(j);
        }
    }
    EXPECT_FALSE(seen[size_t(b)]) << "the mezzanine is reachable without stairs";
}

// One scan gives one graph wherever its local origin lies. office-small's scan in the scene's own frame (local origin
// 0, 0, 0: the demo's, in memory) and moved to the frame its written file is read in (the bounds' centre rounded to
// 1 m: 14, 7, 3) has the same voxels (its 1/7 m voxel divides 1 m), yet its graph had 638 nodes / 1,357 edges against
// 735 / 1,689: the clearance sweep compared float distances on local coordinates, where ties between obstacle points
// at equal distances fell by rounding, and the edges decided cylinders that just touch on float positions.
TEST(NavGraphScenes, TheGraphDoesNotDependOnWhereTheLocalOriginLies) {
    host::Context ctx;
    auto scene = scenes::loadPreset(ctx, "office-small");
    ASSERT_TRUE(scene) << scene.error().message;
    auto scan = scenes::scanScene(ctx, scenes::ScanConfig{}, *scene);
    ASSERT_TRUE(scan) << scan.error().message;
    host::PointCloud moved = scan->cloud;
    const glm::dvec3 o{14.0, 7.0, 3.0};
    for (auto& q : moved.positions) q = glm::vec3(moved.origin + glm::dvec3(q) - o);
    moved.origin = o;
    host::ModelConfig mcfg;
    mcfg.device = host::Device::Cpu;
    std::vector<host::NavGraph> graphs;
    for (const host::PointCloud* cloud : {&scan->cloud, &moved}) {
        auto built = host::buildEnvironmentModel(ctx, mcfg, *cloud);
        ASSERT_TRUE(built) << built.error().message;
        auto g = host::buildNavGraph(ctx, {}, built->model);
        ASSERT_TRUE(g) << g.error().message;
        std::cout << "local origin " << g->origin.x << ", " << g->origin.y << ", " << g->origin.z << ": "
                  << built->model.size() << " voxels, " << g->nodes.size() << " nodes, " << g->edges.size()
                  << " edges, " << g->barriers.size() << " barriers\n";
        graphs.push_back(std::move(*g));
    }
    const host::NavGraph &a = graphs[0], &b = graphs[1];
    ASSERT_EQ(a.nodes.size(), b.nodes.size());
    EXPECT_EQ(a.edges.size(), b.edges.size());
    EXPECT_EQ(a.barriers.size(), b.barriers.size());
    size_t moved5mm = 0, radius1mm = 0;
    for (size_t i = 0; i < a.nodes.size(); ++i) {
        const glm::dvec3 wa = a.origin + glm::dvec3(a.nodes[i].position),
                         wb = b.origin + glm::dvec3(b.nodes[i].position);
        moved5mm += glm::length(wa - wb) > 0.005;
        radius1mm += std::abs(a.nodes[i].radius - b.nodes[i].radius) > 0.001f;
    }
    EXPECT_EQ(moved5mm, 0u) << "nodes more than 5 mm apart in world coordinates";
    EXPECT_EQ(radius1mm, 0u) << "node radii more than 1 mm apart";
}

} // namespace
