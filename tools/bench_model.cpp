// bench_model: the environment-model stages (grid, down-sampling, normals, classification, walk surfaces) on a large
// cloud, per stage, after one warm-up run, with the process's peak memory.
//   build/bin/bench_model [SCAN...] [--points N] [--voxel M | --density N] [--reps R]
// Without SCAN it generates a building-like cloud of N points (default 7,000,000): a 4 × 4 grid of 5 × 4 m rooms,
// 2.7 m high, with floors, ceilings, walls, a table per room, and a station per room.
#include "cli.h"

#include "core/context.h"
#include "io/scan_reader.h"
#include "model/model_build.h"

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <random>
#include <thread>

namespace {

host::PointCloud generateBuilding(size_t n) {
    struct Rect { glm::dvec3 o, a, b; };
    std::vector<Rect> rects;
    std::vector<glm::dvec3> stations;
    const double W = 5, D = 4, H = 2.7;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            const glm::dvec3 o(i * W, j * D, 0);
            rects.push_back({o, {W, 0, 0}, {0, D, 0}});
            rects.push_back({o + glm::dvec3(0, 0, H), {W, 0, 0}, {0, D, 0}});
            rects.push_back({o, {W, 0, 0}, {0, 0, H}});
            rects.push_back({o, {0, D, 0}, {0, 0, H}});
            rects.push_back({o + glm::dvec3(1.5, 1.5, 0.75), {1.2, 0, 0}, {0, 0.8, 0}});
            stations.push_back(o + glm::dvec3(W / 2, D / 2, 1.5));
        }
    double total = 0;
    for (const auto& r : rects) total += glm::length(glm::cross(r.a, r.b));
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(0, 1);
    std::normal_distribution<double> noise(0, 0.003);
    host::PointCloud c;
    c.origin = {10, 8, 1};
    c.scannerOrigins = stations;
    c.positions.reserve(n);
    c.station.reserve(n);
    for (size_t k = 0; k < rects.size(); ++k) {
        const auto& r = rects[k];
        const size_t m = size_t(double(n) * glm::length(glm::cross(r.a, r.b)) / total);
        const glm::dvec3 nrm = glm::normalize(glm::cross(r.a, r.b));
        for (size_t i = 0; i < m; ++i) {
            const glm::dvec3 p = r.o + r.a * u(rng) + r.b * u(rng) + nrm * noise(rng);
            c.positions.emplace_back(glm::vec3(p - c.origin));
            c.station.push_back(uint16_t(k / 5));
        }
    }
    c.source = "generated building";
    return c;
}

double peakRssGiB() {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    return double(ru.ru_maxrss) / (1024.0 * 1024.0);  // ru_maxrss is in KiB on Linux
}

} // namespace

int main(int argc, char** argv) {
    static const cli::CommandSpec SPEC{
        "bench_model", "[SCAN...] [--points N] [--voxel M | --density N] [--reps R]",
        "Time the environment-model stages on a large cloud (after one warm-up run).", "",
        {{"points", "N", "points of the generated cloud when no SCAN is given (default 7000000)"},
         {"voxel", "M", "voxel size in metres"},
         {"density", "N", "target density, points/m^2 (default 1000)"},
         {"reps", "R", "timed repetitions; the median per stage is printed (default 3)"}},
        0, SIZE_MAX};
    std::vector<std::string> args(argv + 1, argv + argc);
    int code = cli::EXIT_OK;
    auto parsed = cli::parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    auto points = parsed->number("points", 7e6);
    auto voxel = parsed->number("voxel", 0);
    auto density = parsed->number("density", 1000);
    auto reps = parsed->number("reps", 3);
    for (auto* r : {&points, &voxel, &density, &reps})
        if (!r->ok()) return cli::fail("bench_model", r->error());

    host::Context quiet;
    host::PointCloud cloud;
    const double t0 = host::nowSeconds();
    if (parsed->positional.empty()) {
        cloud = generateBuilding(size_t(*points));
    } else {
        std::vector<host::ScanInput> scans;
        for (const auto& s : parsed->positional) scans.push_back({s, {}, {}});
        auto r = host::readScans(quiet, {}, scans);
        if (!r) return cli::fail("bench_model", r.error());
        cloud = std::move(r).value();
    }
    std::printf("bench_model: %zu points (%s), %u hardware threads, input in %.2f s\n", cloud.size(),
                cloud.source.c_str(), std::thread::hardware_concurrency(), host::nowSeconds() - t0);
    host::ModelConfig cfg;
    cfg.grid.voxelSize = *voxel;
    cfg.grid.density = *density;
    cfg.device = host::Device::Cpu;

    std::map<std::string, std::vector<double>> perStage;
    size_t voxels = 0, walk = 0, surfaces = 0;
    for (int rep = 0; rep <= int(*reps); ++rep) {
        host::Context ctx;
        auto built = host::buildEnvironmentModel(ctx, cfg, cloud);
        if (!built) return cli::fail("bench_model", built.error());
        voxels = built->model.size();
        walk = size_t(std::count(built->model.isWalk.begin(), built->model.isWalk.end(), 1));
        surfaces = built->model.surfaces.size();
        if (rep == 0) continue;  // warm-up
        double total = 0;
        for (const auto& t : ctx.timings()) {
            perStage[t.stage].push_back(t.seconds);
            total += t.seconds;
        }
        perStage["total"].push_back(total);
    }
    std::printf("voxels %zu, walk points %zu, walk surfaces %zu, device cpu (TBB)\n", voxels, walk, surfaces);
    std::printf("  %-12s %10s\n", "stage", "median s");
    for (const char* s : {"grid", "downsample", "normals", "classify", "surfaces", "total"}) {
        auto v = perStage[s];
        std::sort(v.begin(), v.end());
        std::printf("  %-12s %10.3f\n", s, v.empty() ? 0.0 : v[v.size() / 2]);
    }
    auto sumMedian = [&](std::initializer_list<const char*> names) {
        double s = 0;
        for (auto n : names) {
            auto v = perStage[n];
            std::sort(v.begin(), v.end());
            s += v.empty() ? 0.0 : v[v.size() / 2];
        }
        return s;
    };
    std::printf("  down-sampling + normals + classification + region growing: %.3f s (issue target on lavapipe: 1.0 s)\n",
                sumMedian({"downsample", "normals", "classify", "surfaces"}));
    std::printf("peak memory (max RSS) %.2f GiB (issue bound for 7M points: 2 GB)\n", peakRssGiB());
    return 0;
}
