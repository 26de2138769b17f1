#include "route/search_graph.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <random>

using namespace host;

namespace {

// A random undirected graph with positive weights; both arcs of an edge share its id.
SearchGraph randomGraph(uint32_t n, double edgeProbability, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<Arc> arcs;
    uint32_t id = 0;
    for (uint32_t a = 0; a < n; ++a)
        for (uint32_t b = a + 1; b < n; ++b)
            if (u(rng) < edgeProbability) {
                const double w = 0.5 + u(rng) * 3;
                arcs.push_back({a, b, w, id});
                arcs.push_back({b, a, w, id});
                ++id;
            }
    return buildSearchGraph(n, arcs);
}

// Every loopless path s→t by exhaustive recursion: the ground truth the searches must agree with.
std::vector<GraphPath> allSimplePaths(const SearchGraph& g, uint32_t s, uint32_t t) {
    std::vector<GraphPath> out;
    std::vector<uint8_t> on(g.nodeCount(), 0);
    GraphPath cur;
    std::function<void(uint32_t, double)> rec = [&](uint32_t v, double w) {
        cur.nodes.push_back(v);
        on[v] = 1;
        if (v == t) {
            GraphPath p = cur;
            p.weight = w;
            out.push_back(p);
        } else {
            for (uint32_t a = g.offsets[v]; a < g.offsets[v + 1]; ++a) {
                if (on[g.targets[a]]) continue;
                cur.arcs.push_back(a);
                rec(g.targets[a], w + g.weights[a]);
                cur.arcs.pop_back();
            }
        }
        on[v] = 0;
        cur.nodes.pop_back();
    };
    rec(s, 0);
    std::sort(out.begin(), out.end(), [](auto& a, auto& b) { return a.weight < b.weight; });
    return out;
}

} // namespace

TEST(PathSearch, YenMatchesExhaustiveEnumeration) {
    for (unsigned seed = 1; seed <= 20; ++seed) {
        SearchGraph g = randomGraph(9, 0.4, seed);
        PathSearch search(g);
        auto truth = allSimplePaths(g, 0, 8);
        auto yen = search.kShortest(0, 8, 6);
        ASSERT_EQ(yen.size(), std::min<size_t>(6, truth.size())) << "seed " << seed;
        for (size_t i = 0; i < yen.size(); ++i) {
            EXPECT_NEAR(yen[i].weight, truth[i].weight, 1e-9) << "seed " << seed << " path " << i;
            for (size_t j = 0; j < i; ++j) EXPECT_NE(yen[i].nodes, yen[j].nodes) << "paths are distinct";
            std::vector<uint32_t> sorted = yen[i].nodes;
            std::sort(sorted.begin(), sorted.end());
            EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end()) << "loopless";
        }
    }
}

TEST(PathSearch, BoundedDepthFirstFindsEveryPathUnderTheBound) {
    for (unsigned seed = 1; seed <= 20; ++seed) {
        SearchGraph g = randomGraph(8, 0.45, seed);
        PathSearch search(g);
        auto truth = allSimplePaths(g, 0, 7);
        if (truth.empty()) continue;
        const double bound = truth.front().weight * 1.3;
        const size_t expected =
            static_cast<size_t>(std::count_if(truth.begin(), truth.end(), [&](auto& p) { return p.weight <= bound; }));
        auto dfs = search.boundedDepthFirst(0, 7, bound, 1000);
        EXPECT_EQ(dfs.size(), expected) << "seed " << seed;
        auto capped = search.boundedDepthFirst(0, 7, bound, 2);
        EXPECT_LE(capped.size(), 2u);
    }
}

TEST(PathSearch, UnreachableAndTrivialTargets) {
    // Two components: {0,1} and {2,3}.
    SearchGraph g = buildSearchGraph(4, {{0, 1, 1, 0}, {1, 0, 1, 0}, {2, 3, 1, 1}, {3, 2, 1, 1}});
    PathSearch search(g);
    EXPECT_FALSE(search.shortest(0, 3).has_value());
    EXPECT_TRUE(search.kShortest(0, 3, 5).empty());
    EXPECT_TRUE(search.boundedDepthFirst(0, 3, 100, 5).empty());
    auto self = search.shortest(2, 2);
    ASSERT_TRUE(self.has_value());
    EXPECT_EQ(self->nodes.size(), 1u);
    EXPECT_FALSE(search.shortest(0, 99).has_value()) << "out-of-range node";
}
