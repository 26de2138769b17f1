// Free space as the trajectory optimiser sees it: the packed indices of GraphFreeSpace against the definitions
// computed by brute force over every node and walk point, on a building from analytic geometry with two storeys.
#include "nav_graph.h"
#include "synthetic_model.h"

#include "navgraph/navgraph.h"
#include "route/free_space.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace host;

namespace {

struct TwoStoreys {
    testsupport::SyntheticModel geo{0.05};
    EnvironmentModel model;
    NavGraph graph;
    TwoStoreys() {
        for (int s = 0; s < 2; ++s) {
            const double z = 3.0 * s, H = z + 2.5;
            geo.floor(0, 0, 8, 5, z, s);
            geo.solid(-0.2, -0.2, 8.2, 0, z, H);
            geo.solid(-0.2, 5, 8.2, 5.2, z, H);
            geo.solid(-0.2, 0, 0, 5, z, H);
            geo.solid(8, 0, 8.2, 5, z, H);
            geo.solid(4, 0, 4.2, 2 + s, z, H); // a wall with a gap, in a different place on each storey
            geo.solid(2, 3.5, 2.6, 4.1, z, z + 1.0);
        }
        geo.bump(5, 0, 5.1, 5, 0, 0.03);
        model = geo.build();
        graph = testsupport::buildGraphOrFail(model);
    }
};

const TwoStoreys& building() {
    static const TwoStoreys b;
    return b;
}

// The definitions (free_space.h), evaluated over everything.
double bruteClearance(const NavGraph& g, const glm::dvec3& p) {
    double best = 0;
    for (const NavNode& n : g.nodes) {
        if (std::abs(double(n.position.z) - p.z) > g.config.stepHeight + 0.05) continue;
        best = std::max(best, double(n.radius) - std::hypot(p.x - double(n.position.x), p.y - double(n.position.y)));
    }
    return best;
}

std::optional<double> bruteFloor(const EnvironmentModel& m, const NavGraph& g, const glm::dvec3& p, double cell) {
    std::vector<float> zs;
    for (size_t i = 0; i < m.points.size(); ++i) {
        if (!m.isWalk[i]) continue;
        const glm::dvec3 w(m.points[i]);
        if (std::hypot(w.x - p.x, w.y - p.y) > cell || std::abs(w.z - p.z) > g.config.stepHeight + 0.05) continue;
        zs.push_back(m.points[i].z);
    }
    if (zs.empty()) return std::nullopt;
    std::nth_element(zs.begin(), zs.begin() + long(zs.size() / 2), zs.end());
    return double(zs[zs.size() / 2]);
}

} // namespace

TEST(GraphFreeSpace, LookupsMatchTheirDefinitionsEverywhere) {
    const auto& b = building();
    ASSERT_FALSE(b.graph.nodes.empty());
    const GraphFreeSpace space(b.graph, b.model);
    const double cell = 2 * b.model.voxelSize;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> ux(-1, 9), uy(-1, 6), level(0, 1);
    int inside = 0, floors = 0;
    for (int i = 0; i < 600; ++i) {
        // Points on either storey, a few centimetres off the floor as the band's points are, and some far off.
        const double z = (level(rng) < 0.5 ? 0.0 : 3.0) + (i % 7 == 0 ? 1.0 : 0.02);
        const glm::dvec3 p(ux(rng), uy(rng), z);
        const double c = space.clearance(p);
        // Single-precision node data: agreement to a micrometre.
        EXPECT_NEAR(c, bruteClearance(b.graph, p), 1e-6) << p.x << "," << p.y << "," << p.z;
        inside += c > 0;
        glm::dvec3 dir;
        EXPECT_DOUBLE_EQ(space.clearanceAscent(p, dir), c);
        if (c > 0.02 && glm::length(dir) > 0) {
            // The ascent direction gains clearance at the full rate over a 1 mm step (the bound is a max of cones).
            EXPECT_NEAR(glm::length(dir), 1.0, 1e-9);
            EXPECT_GE(space.clearance(p + 0.001 * dir), c + 0.001 - 1e-6);
        }
        const auto f = space.floorHeight(p), bf = bruteFloor(b.model, b.graph, p, cell);
        ASSERT_EQ(f.has_value(), bf.has_value()) << p.x << "," << p.y << "," << p.z;
        if (f) {
            EXPECT_DOUBLE_EQ(*f, *bf);
            ++floors;
        }
    }
    EXPECT_GT(inside, 200) << "most samples fall inside the free space";
    EXPECT_GT(floors, 200);
}

TEST(GraphFreeSpace, NearestWalkPointIsTheNearestWithinReach) {
    const auto& b = building();
    const GraphFreeSpace space(b.graph, b.model);
    for (glm::dvec3 p : {glm::dvec3{1, 1, 0.3}, {7.9, 4.9, 3.2}, {4.1, 1, 0}, {-0.3, 2, 0}, {20, 2, 0}}) {
        const auto w = space.nearestWalkPoint(p, 0.5);
        double best = 0.25; // 0.5²
        std::optional<glm::dvec3> want;
        for (size_t i = 0; i < b.model.points.size(); ++i) {
            if (!b.model.isWalk[i]) continue;
            const glm::dvec3 d = glm::dvec3(b.model.points[i]) - p;
            if (glm::dot(d, d) <= best) best = glm::dot(d, d), want = glm::dvec3(b.model.points[i]);
        }
        ASSERT_EQ(w.has_value(), want.has_value()) << p.x << "," << p.y;
        if (w) {
            EXPECT_NEAR(glm::length(*w - p), std::sqrt(best), 1e-9);
        }
    }
    EXPECT_FALSE(space.nearestWalkPoint({NAN, 1, 0}, 0.5).has_value());
    EXPECT_EQ(space.clearance({NAN, 1, 0}), 0.0);
    EXPECT_EQ(space.clearance({1e300, 1, 0}), 0.0) << "far away, no overflow";
}
