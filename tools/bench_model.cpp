// bench_model: the environment-model stages (grid, down-sampling, normals, classification, walk surfaces) on a large
// cloud, per stage, after one warm-up run, with the process's peak memory.
//   build/bin/bench_model [SCAN...] [--points N] [--voxel M | --density N] [--reps R] [--no-gpu] [--write-cloud F]
//                         [--lattice M] [--normals-only] [--steps-cpu]
// Runs the CPU reference (TBB) and, where a Vulkan device exists, the GPU kernels on the same cloud, and prints the
// per-stage medians of both and their ratios (GPU / CPU; < 1 means the GPU path is faster).
// Without SCAN it generates a building-like cloud of N points (default 7,000,000): a 4 × 4 grid of 5 × 4 m rooms,
// 2.7 m high, with floors, ceilings, walls, a table per room, and a station per room.
// --write-cloud F writes the cloud it times (PLY with scalar_station and the writer's scanner_origin comments, plus
// `comment bench voxel H`) for the
// Open3D and PCL baselines; tools/bench_model_compare runs all three on one cloud and prints the ratios.
// --lattice M snaps the cloud to an M-metre lattice first (one point per occupied cell, as occupancy maps export
// them), the sparse case where the normals cost most per voxel; --normals-only times stage "normals" alone, wall and
// CPU seconds, on one grid and one down-sampling; --steps-cpu times each model step alone, wall and CPU seconds.
#include "bench_clouds.h"
#include "cli.h"

#include "gpu/context.h"
#include "gpu/kernels/voxel_model.h"

#include "core/context.h"
#include "io/ply_writer.h"
#include "io/scan_reader.h"
#include "model/model_build.h"
#include "scenes/scenes.h"

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <random>
#include <thread>

namespace {

// CPU seconds (user + system) of all the process's threads so far: on a shared machine, where the wall clock waits
// for other work, the CPU time of a stage is the steadier measure of its cost.
double cpuSeconds() {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    return double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

// The system CPU seconds (the kernel's, mostly page faults and the zeroing of fresh pages) and the minor page faults.
double systemSeconds() {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    return double(ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_stime.tv_usec);
}

double pageFaults() {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    return double(ru.ru_minflt);
}

double peakRssGiB() {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    return double(ru.ru_maxrss) / (1024.0 * 1024.0); // ru_maxrss is in KiB on Linux
}

// The baseline in the same run: both forms of the normals, alternating, on one grid and one down-sampling (and the
// pipeline with steps 1-2 one voxel at a time); 0, or the exit code of the failure.
int benchReferenceNormals(const host::ModelConfig& cfg, const host::PointCloud& cloud, int reps) {
    host::Context ctx;
    auto grid = host::buildSparseGrid(ctx, cfg.grid, cloud);
    if (!grid) return cli::fail("bench_model", grid.error());
    auto down = host::downsampleVoxels(ctx, cfg.downsample, *grid, cloud);
    if (!down) return cli::fail("bench_model", down.error());
    std::vector<double> fastT, refT, fastCpu, refCpu, scalarT, scalarCpu;
    size_t differing = 0, scalarDiffering = 0;
    for (int rep = 0; rep <= reps; ++rep) {
        double t = host::nowSeconds(), u = cpuSeconds();
        auto ref = host::estimateNormalsReference(ctx, cfg.normals, *grid, *down, cloud.scannerOrigins);
        const double tr = host::nowSeconds() - t, ur = cpuSeconds() - u;
        t = host::nowSeconds();
        u = cpuSeconds();
        auto fast = host::estimateNormals(ctx, cfg.normals, *grid, *down, cloud.scannerOrigins);
        const double tf = host::nowSeconds() - t, uf = cpuSeconds() - u;
        // The pipeline with steps 1 and 2 one voxel at a time (its form without AVX2).
        const bool was = host::normals_detail::setVectorPath(false);
        t = host::nowSeconds();
        u = cpuSeconds();
        auto scalar = host::estimateNormals(ctx, cfg.normals, *grid, *down, cloud.scannerOrigins);
        const double ts = host::nowSeconds() - t, us = cpuSeconds() - u;
        host::normals_detail::setVectorPath(was);
        if (!ref || !fast || !scalar)
            return cli::fail("bench_model", !ref ? ref.error() : (!fast ? fast.error() : scalar.error()));
        differing = scalarDiffering = 0;
        for (size_t v = 0; v < ref->size(); ++v) {
            differing += std::memcmp(&(*ref)[v], &(*fast)[v], sizeof(glm::vec3)) != 0;
            scalarDiffering += std::memcmp(&(*ref)[v], &(*scalar)[v], sizeof(glm::vec3)) != 0;
        }
        if (rep == 0) continue;
        refT.push_back(tr);
        fastT.push_back(tf);
        scalarT.push_back(ts);
        refCpu.push_back(ur);
        fastCpu.push_back(uf);
        scalarCpu.push_back(us);
    }
    auto median = [](std::vector<double> v) {
        std::sort(v.begin(), v.end());
        return v[v.size() / 2];
    };
    const double r = median(refT), f = median(fastT), rc = median(refCpu), fc = median(fastCpu);
    std::printf("normals, alternating on one grid: reference %.3f s (%.3f CPU s), pipeline %.3f s (%.3f CPU s): "
                "%.2fx wall, %.2fx CPU; %zu of %zu normals differ\n",
                r, rc, f, fc, r / f, rc / fc, differing, grid->voxelCount());
    const double sc = median(scalarT), scc = median(scalarCpu);
    std::printf("normals, steps 1-2 %s against one voxel at a time: %.3f s (%.3f CPU s) against %.3f s (%.3f CPU s): "
                "%.2fx wall, %.2fx CPU; %zu of %zu normals of the latter differ from the reference\n",
                host::normals_detail::vectorPathEnabled() ? "eight voxels at a time (AVX2)" : "(no AVX2: scalar)", f,
                fc, sc, scc, sc / f, scc / fc, scalarDiffering, grid->voxelCount());
    return 0;
}

// Stage "normals" alone, repeated on one grid and one down-sampling: medians of the wall and CPU seconds; 0, or the
// exit code of the failure.
int benchNormalsOnly(const host::ModelConfig& cfg, const host::PointCloud& cloud, int reps) {
    host::Context ctx;
    auto grid = host::buildSparseGrid(ctx, cfg.grid, cloud);
    if (!grid) return cli::fail("bench_model", grid.error());
    auto down = host::downsampleVoxels(ctx, cfg.downsample, *grid, cloud);
    if (!down) return cli::fail("bench_model", down.error());
    std::vector<double> wall, cpu;
    size_t defined = 0;
    for (int rep = 0; rep <= reps; ++rep) {
        const double t = host::nowSeconds(), u = cpuSeconds();
        auto normals = host::estimateNormals(ctx, cfg.normals, *grid, *down, cloud.scannerOrigins);
        if (!normals) return cli::fail("bench_model", normals.error());
        if (rep == 0) {
            defined = size_t(std::count_if(normals->begin(), normals->end(),
                                           [](const glm::vec3& n) { return n != glm::vec3(0.f); }));
            continue; // warm-up
        }
        wall.push_back(host::nowSeconds() - t);
        cpu.push_back(cpuSeconds() - u);
    }
    std::sort(wall.begin(), wall.end());
    std::sort(cpu.begin(), cpu.end());
    const size_t nv = grid->voxelCount();
    // The least CPU time beside the median: on a machine shared with other work, the run that work disturbed least.
    std::printf("normals only: voxel %.4f m, %zu voxels, %zu normals, %s: median %.3f s wall, %.3f CPU s (%.0f CPU ns "
                "per voxel), least %.3f CPU s over %d runs\n",
                grid->voxelSize, nv, defined,
                host::normals_detail::vectorPathEnabled() ? "eight voxels at a time (AVX2)" : "one voxel at a time",
                wall[wall.size() / 2], cpu[cpu.size() / 2], 1e9 * cpu[cpu.size() / 2] / double(std::max<size_t>(nv, 1)),
                cpu.front(), reps);
    return 0;
}

// Each model step alone on the CPU reference, in the pipeline's order on one cloud (grid, down-sampling, normals,
// classification, walk surfaces; the model's other stages, level treads and lattice heights, are not model steps):
// medians of the wall and CPU seconds (user + system of all threads), the system seconds and the minor page faults per
// step; 0, or the exit code of the failure. On
// a shared machine the wall time of a parallel step follows the other work, its CPU seconds much less.
int benchStepsCpu(const host::ModelConfig& cfg, const host::PointCloud& cloud, int reps) {
    const char* names[] = {"grid", "downsample", "normals", "classify", "surfaces"};
    std::vector<double> wall[5], cpu[5], sys[5], faults[5];
    std::vector<glm::vec3> stations;
    for (const auto& o : cloud.scannerOrigins) stations.emplace_back(o - cloud.origin);
    size_t voxels = 0;
    double h = 0;
    for (int rep = 0; rep <= reps; ++rep) {
        host::Context ctx;
        double t = host::nowSeconds(), u = cpuSeconds(), k = systemSeconds(), f = pageFaults();
        double w[5], c[5], ks[5], fs[5];
        auto lap = [&](int i) {
            const double t1 = host::nowSeconds(), u1 = cpuSeconds(), k1 = systemSeconds(), f1 = pageFaults();
            w[i] = t1 - t;
            c[i] = u1 - u;
            ks[i] = k1 - k;
            fs[i] = f1 - f;
            t = t1;
            u = u1;
            k = k1;
            f = f1;
        };
        auto grid = host::buildSparseGrid(ctx, cfg.grid, cloud);
        if (!grid) return cli::fail("bench_model", grid.error());
        lap(0);
        auto down = host::downsampleVoxels(ctx, cfg.downsample, *grid, cloud);
        if (!down) return cli::fail("bench_model", down.error());
        lap(1);
        auto normals = host::estimateNormals(ctx, cfg.normals, *grid, *down, cloud.scannerOrigins);
        if (!normals) return cli::fail("bench_model", normals.error());
        lap(2);
        auto walk = host::classifyWalk(ctx, cfg.classify, *normals);
        if (!walk) return cli::fail("bench_model", walk.error());
        lap(3);
        auto surfaces = host::growWalkSurfaces(ctx, cfg.surfaces, *grid, down->centroids, *walk, stations);
        if (!surfaces) return cli::fail("bench_model", surfaces.error());
        lap(4);
        voxels = grid->voxelCount();
        h = grid->voxelSize;
        if (rep == 0) continue; // warm-up
        for (int i = 0; i < 5; ++i) {
            wall[i].push_back(w[i]);
            cpu[i].push_back(c[i]);
            sys[i].push_back(ks[i]);
            faults[i].push_back(fs[i]);
        }
    }
    auto median = [](std::vector<double> v) {
        std::sort(v.begin(), v.end());
        return v[v.size() / 2];
    };
    std::printf("model steps alone on the CPU: voxel %.4f m, %zu voxels, medians of %d runs\n", h, voxels, reps);
    std::printf("  %-12s %10s %10s %10s %10s\n", "step", "wall s", "CPU s", "system s", "faults");
    double stepsWall = 0, stepsCpu = 0, stepsSys = 0, stepsFaults = 0;
    for (int i = 0; i < 5; ++i) {
        std::printf("  %-12s %10.3f %10.3f %10.3f %10.0f\n", names[i], median(wall[i]), median(cpu[i]), median(sys[i]),
                    median(faults[i]));
        if (i > 0) {
            stepsWall += median(wall[i]);
            stepsCpu += median(cpu[i]);
            stepsSys += median(sys[i]);
            stepsFaults += median(faults[i]);
        }
    }
    std::printf("  %-12s %10.3f %10.3f %10.3f %10.0f\n", "model steps", stepsWall, stepsCpu, stepsSys, stepsFaults);
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    static const cli::CommandSpec SPEC{
        "bench_model",
        "[SCAN...] [--points N] [--voxel M | --density N] [--reps R]",
        "Time the environment-model stages on a large cloud (after one warm-up run).",
        "",
        {{"points", "N", "points of the generated cloud when no SCAN is given (default 7000000)"},
         {"voxel", "M", "voxel size in metres"},
         {"density", "N", "target density, points/m^2 (default 1000)"},
         {"reps", "R", "timed repetitions; the median per stage is printed (default 3)"},
         {"no-gpu", "", "only the CPU reference"},
         {"reference-normals", "",
          "also time the normals' straightforward form (estimateNormalsReference) against the pipeline's, alternating "
          "on the same grid, and count the normals that differ; also the pipeline with steps 1-2 one voxel at a time"},
         {"write-cloud", "F", "also write the timed cloud to F (PLY) for tools/bench_model_compare's baselines"},
         {"lattice", "M", "snap the cloud to an M-metre lattice first (one point per occupied cell)"},
         {"normals-only", "", "time only stage \"normals\" (wall and CPU seconds) on one grid and one down-sampling"},
         {"steps-cpu", "",
          "time each model step alone on the CPU (wall and CPU seconds), at the --voxel or --density voxel"}},
        0,
        SIZE_MAX};
    std::vector<std::string> args(argv + 1, argv + argc);
    int code = cli::EXIT_OK;
    auto parsed = cli::parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    auto points = parsed->number("points", 7e6);
    auto voxel = parsed->number("voxel", 0);
    auto density = parsed->number("density", 1000);
    auto reps = parsed->number("reps", 3);
    auto lattice = parsed->number("lattice", 0);
    for (auto* r : {&points, &voxel, &density, &reps, &lattice})
        if (!r->ok()) return cli::fail("bench_model", r->error());

    host::Context quiet;
    host::PointCloud cloud;
    const double t0 = host::nowSeconds();
    if (parsed->positional.empty()) {
        cloud = bench::generateBuilding(size_t(*points));
    } else {
        std::vector<host::ScanInput> scans;
        for (const auto& s : parsed->positional) scans.push_back({s, {}, {}});
        auto r = host::readScans(quiet, {}, scans);
        if (!r) return cli::fail("bench_model", r.error());
        cloud = std::move(r).value();
    }
    if (parsed->has("lattice")) {
        auto snapped = scenes::snapToLattice(cloud, *lattice);
        if (!snapped) return cli::fail("bench_model", snapped.error());
        cloud = std::move(snapped).value();
    }
    std::printf("bench_model: %zu points (%s), %u hardware threads, input in %.2f s\n", cloud.size(),
                cloud.source.c_str(), std::thread::hardware_concurrency(), host::nowSeconds() - t0);
    host::ModelConfig cfg;
    cfg.grid.voxelSize = *voxel;
    cfg.grid.density = *density;
    if (parsed->has("normals-only")) return benchNormalsOnly(cfg, cloud, int(*reps));
    if (parsed->has("steps-cpu")) return benchStepsCpu(cfg, cloud, int(*reps));

    using Medians = std::map<std::string, double>;
    auto runDevice = [&](host::ModelAccelerator* accel, Medians& med, std::string& device) -> int {
        std::map<std::string, std::vector<double>> perStage;
        size_t voxels = 0, walk = 0, surfaces = 0;
        double h = 0;
        cfg.device = accel ? host::Device::Gpu : host::Device::Cpu;
        for (int rep = 0; rep <= int(*reps); ++rep) {
            host::Context ctx;
            auto built = host::buildEnvironmentModel(ctx, cfg, cloud, accel);
            if (!built) return cli::fail("bench_model", built.error());
            voxels = built->model.size();
            walk = size_t(std::count(built->model.isWalk.begin(), built->model.isWalk.end(), 1));
            surfaces = built->model.surfaces.size();
            device = built->model.device;
            h = built->grid.voxelSize;
            if (rep == 0) continue; // warm-up (pays lavapipe's first-dispatch JIT)
            for (const auto& t : ctx.timings()) perStage[t.stage].push_back(t.seconds);
        }
        for (auto& [stage, v] : perStage) {
            std::sort(v.begin(), v.end());
            med[stage] = v[v.size() / 2];
        }
        med["model steps"] = med["downsample"] + med["normals"] + med["classify"] + med["surfaces"];
        med["total"] = med["grid"] + med["model steps"];
        std::printf("%s: voxel %.4f m: voxels %zu, walk points %zu, walk surfaces %zu\n", device.c_str(), h, voxels,
                    walk, surfaces);
        if (!accel && parsed->has("write-cloud")) {
            host::PlyWriteOptions opt;
            char line[128];
            std::snprintf(line, sizeof line, "bench voxel %.9g", h);
            opt.comments.push_back(line);
            if (auto w = host::writePly(*parsed->get("write-cloud"), cloud, opt); !w)
                return cli::fail("bench_model", w.error());
        }
        return 0;
    };
    Medians cpu, gpuMed;
    std::string cpuName, gpuName;
    if (int rc = runDevice(nullptr, cpu, cpuName)) return rc;
    if (parsed->has("reference-normals"))
        if (int rc = benchReferenceNormals(cfg, cloud, int(*reps))) return rc;
    std::unique_ptr<gpu::Context> vk;
    std::unique_ptr<gpu::VoxelModelKernels> kernels;
    if (!parsed->has("no-gpu")) {
        auto made = gpu::Context::create();
        if (made) {
            vk = std::move(made).value();
            auto k = gpu::VoxelModelKernels::create(*vk);
            if (k)
                kernels = std::move(k).value();
            else
                std::printf("no GPU kernels: %s\n", k.error().message.c_str());
        } else {
            std::printf("no Vulkan device: %s\n", made.error().message.c_str());
        }
    }
    if (kernels)
        if (int rc = runDevice(kernels.get(), gpuMed, gpuName)) return rc;
    std::printf("  %-12s %10s %10s %8s\n", "stage", "cpu s", kernels ? "gpu s" : "", kernels ? "gpu/cpu" : "");
    for (const char* s : {"grid", "downsample", "normals", "classify", "surfaces", "model steps", "total"}) {
        if (kernels)
            std::printf("  %-12s %10.3f %10.3f %8.2f\n", s, cpu[s], gpuMed[s], cpu[s] > 0 ? gpuMed[s] / cpu[s] : 0.0);
        else
            std::printf("  %-12s %10.3f\n", s, cpu[s]);
    }
    std::printf("  model steps = down-sampling + normals + classification + region growing (issue target on lavapipe: "
                "1.0 s for 7M points); grid and surfaces run on the CPU on both paths\n");
    std::printf("peak memory (max RSS) %.2f GiB (issue bound for 7M points: 2 GB)\n", peakRssGiB());
    return 0;
}
