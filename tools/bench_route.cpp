// bench_route: route queries (snap, candidates, choice, trajectory) on the navigation graph of a large synthetic
// office. Baseline in the same run: the candidates from the method's bounded depth-first search alone.
// Besides the times it reports what the trajectories keep, so that a faster optimiser cannot quietly get worse: the
// clearance promised, the true distance to the office's walls against it, and the curvature.
//
//   bench_route [--rooms N] [--voxel M] [--queries Q]
#include "synthetic_office.h"

#include "navgraph/navgraph.h"
#include "route/route.h"
#include "route/search_graph.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>

namespace {
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[v.size() / 2];
}

/// Horizontal distance from a floor point to the nearest true wall of its storey (solids between the walkable step
/// height and the body height above the floor: door lintels overhead do not count).
double distanceToWalls(const testsupport::SyntheticModel& geo, const glm::dvec3& p) {
    double d = 1e9;
    for (const auto& s : geo.solids())
        if (s.z0 < p.z + 1.8 && s.z1 > p.z + 0.2) d = std::min(d, s.distanceXY(p.x, p.y));
    return d;
}

struct Quality {
    double worstMargin = 1e9; ///< min over points of (true wall distance − promised), m
    size_t broken = 0;        ///< points more than one voxel closer to a true wall than promised
    double promisedSum = 0;
    size_t points = 0;
    double maxCurvature = 0; ///< 1/m
    double maxJump = 0;      ///< 1/m, largest change of curvature between neighbouring samples
    double length = 0;       ///< m, summed

    void add(const testsupport::SyntheticModel& geo, const host::Trajectory& t, double voxel) {
        for (size_t i = 0; i < t.floor.size(); ++i) {
            const double margin = distanceToWalls(geo, t.floor[i]) - t.promised[i];
            worstMargin = std::min(worstMargin, margin);
            broken += margin + voxel < 0;
            promisedSum += t.promised[i];
            maxCurvature = std::max(maxCurvature, std::abs(t.curvature[i]));
            if (i) maxJump = std::max(maxJump, std::abs(t.curvature[i] - t.curvature[i - 1]));
        }
        points += t.floor.size();
        length += t.length;
    }
};
} // namespace

int main(int argc, char** argv) {
    int rooms = 40, queries = 200;
    double voxel = 0.05;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--rooms"))
            rooms = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--voxel"))
            voxel = std::atof(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--queries"))
            queries = std::atoi(argv[i + 1]);
    }
    host::Context ctx;
    auto geo = testsupport::syntheticOffice(voxel, rooms);
    host::EnvironmentModel model = geo.build();
    auto graph = host::buildNavGraph(ctx, host::NavGraphConfig{}, model);
    if (!graph) {
        std::fprintf(stderr, "bench_route: %s\n", graph.error().message.c_str());
        return 1;
    }
    std::printf("bench_route: %d rooms per side, %zu points, graph %zu nodes, %zu edges\n", rooms, model.points.size(),
                graph->nodes.size(), graph->edges.size());
    host::RoutePlanner planner(model, *graph);
    host::RouteConfig cfg;
    const double W = rooms * 6.0;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> ux(0.5, W - 0.5), room(0, 1);
    // Queries from the corridor to a room on the same storey: a real building-scale route each time.
    auto pick = [&](bool corridor) {
        const double x = ux(rng);
        if (corridor) return glm::dvec3(x, 6.0, 0);
        const double rx = std::floor(x / 6.0) * 6.0 + 3.0;
        return glm::dvec3(rx, room(rng) < 0.5 ? 2.5 : 9.5, 0);
    };
    std::vector<double> total, snap, cand, choice, traj, dfsOnly;
    size_t failures = 0;
    Quality quality;
    for (int q = 0; q < queries + 5; ++q) {
        host::RouteQuery query{pick(true), pick(false), *host::loadProfile("adult"),
                               *host::parsePreference("shortest")};
        const double t0 = host::nowSeconds();
        auto r = planner.plan(ctx, cfg, query);
        const double t1 = host::nowSeconds();
        if (!r || !r->reachable) {
            ++failures;
            continue;
        }
        if (q < 5) continue; // warm-up
        total.push_back(t1 - t0);
        for (const auto& t : r->timings) {
            if (t.stage == "snap") snap.push_back(t.seconds);
            if (t.stage == "candidates") cand.push_back(t.seconds);
            if (t.stage == "choice") choice.push_back(t.seconds);
            if (t.stage == "trajectory") traj.push_back(t.seconds);
        }
        quality.add(geo, r->trajectory, voxel);
        // Baseline: the method's bounded DFS alone (1.5 × the shortest, up to 8 paths).
        host::RouteConfig dfs = cfg;
        dfs.kShortest = 1;
        dfs.dfsMaxPaths = 8;
        const double d0 = host::nowSeconds();
        auto rd = planner.plan(ctx, dfs, query);
        dfsOnly.push_back(host::nowSeconds() - d0);
        (void)rd;
    }
    std::printf("queries: %zu timed (median), %zu failed, %.0f trajectory points on average\n", total.size(), failures,
                total.empty() ? 0.0 : double(quality.points) / double(total.size()));
    std::printf("  snap        %8.3f ms\n  candidates  %8.3f ms\n  choice      %8.3f ms\n  trajectory  %8.3f ms\n"
                "  total       %8.3f ms  (target <= 1 ms)\n",
                1e3 * median(snap), 1e3 * median(cand), 1e3 * median(choice), 1e3 * median(traj), 1e3 * median(total));
    std::printf("baseline, k = 1 plus bounded DFS: %.3f ms; ratio full / baseline = %.2f\n", 1e3 * median(dfsOnly),
                median(total) / std::max(1e-12, median(dfsOnly)));
    std::printf("trajectories: %.1f m long on average, promised clearance %.3f m on average; true walls: worst margin "
                "%+.3f m, %zu points more than a voxel inside the promise; curvature max %.2f 1/m, max step %.3f 1/m\n",
                total.empty() ? 0.0 : quality.length / double(total.size()),
                quality.points ? quality.promisedSum / double(quality.points) : 0.0, quality.worstMargin,
                quality.broken, quality.maxCurvature, quality.maxJump);
    return failures == 0 ? 0 : 1;
}
