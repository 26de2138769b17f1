// bench_graph: time buildNavGraph on a large synthetic office (two stacked storeys of rooms along corridors, doors
// with thresholds), with all cores and, as the baseline in the same run, with one thread.
//
//   bench_graph [--voxel M] [--rooms N] [--repeat K]
//
// Defaults give about 7 million points (the size of the default scene). Prints the per-step times of the best run.
#include "synthetic_office.h"

#include "navgraph/navgraph.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

namespace {

struct Run {
    double total = 1e30;
    double cpu = 0; // process CPU seconds of the best run (all threads)
    std::vector<host::StageTiming> steps;
    size_t nodes = 0, edges = 0, barriers = 0;
};

Run timeBuild(const host::EnvironmentModel& m, int repeat) {
    Run best;
    for (int k = 0; k < repeat; ++k) {
        host::Context ctx;
        const double t0 = host::nowSeconds();
        const std::clock_t c0 = std::clock();
        auto g = host::buildNavGraph(ctx, host::NavGraphConfig{}, m);
        const double t = host::nowSeconds() - t0;
        const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
        if (!g) {
            std::fprintf(stderr, "bench_graph: %s\n", g.error().message.c_str());
            std::exit(1);
        }
        if (t < best.total) {
            best.total = t;
            best.cpu = cpu;
            best.steps = g->buildTimings;
            best.nodes = g->nodes.size();
            best.edges = g->edges.size();
            best.barriers = g->barriers.size();
        }
    }
    return best;
}

} // namespace

int main(int argc, char** argv) {
    double voxel = 0.03;
    int rooms = 7, repeat = 3;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--voxel"))
            voxel = std::atof(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--rooms"))
            rooms = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--repeat"))
            repeat = std::atoi(argv[i + 1]);
    }
    const double tg = host::nowSeconds();
    const host::EnvironmentModel model = testsupport::syntheticOffice(voxel, rooms).build();
    size_t walk = 0;
    for (auto w : model.isWalk) walk += w;
    std::printf("synthetic office: %d rooms per side x 2 sides x 2 storeys, voxel %.3f m: %zu points (%zu walk), "
                "generated in %.2f s\n",
                rooms, voxel, model.size(), walk, host::nowSeconds() - tg);
    const int cores = tbb::info::default_concurrency();
    timeBuild(model, 1); // warm-up: thread pool, page faults
    Run all, one;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, size_t(cores));
        all = timeBuild(model, repeat);
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        one = timeBuild(model, repeat);
    }
    std::printf("graph: %zu nodes, %zu edges, %zu barriers\n", all.nodes, all.edges, all.barriers);
    std::printf("%-14s %10s %10s\n", "step", std::to_string(cores).append(" thr [s]").c_str(), "1 thr [s]");
    for (size_t i = 0; i < all.steps.size(); ++i)
        std::printf("%-14s %10.4f %10.4f\n", all.steps[i].stage.c_str(), all.steps[i].seconds,
                    i < one.steps.size() ? one.steps[i].seconds : 0.0);
    std::printf("%-14s %10.4f %10.4f\n", "total", all.total, one.total);
    std::printf("%-14s %10.4f %10.4f\n", "total CPU", all.cpu, one.cpu);
    std::printf("speed-up %d threads vs 1 thread: %.2fx (best of %d runs each, after one warm-up)\n", cores,
                one.total / all.total, repeat);
    // Other work on a shared machine inflates the wall-clock figures; the load says how much there was.
    if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
        double load = 0;
        if (std::fscanf(f, "%lf", &load) == 1)
            std::printf("load average during the run: %.2f on %d cores\n", load, cores);
        std::fclose(f);
    }
    return 0;
}
