// Benchmark: the default 7-million-point office scene generated in memory. Reports rays/s and points/s for
// 16-wide packets (the default), 8-wide packets and single rays (rtcIntersect1, the baseline), with all threads
// and with one, and the PLY encoding time. Run: build/bin/bench_scene [--points N] [--repeat R]
#include "scenes/scenes.h"

#include "io/ply_writer.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

namespace {

struct Run {
    double seconds = 0;
    uint64_t rays = 0, points = 0;
};

Run scanOnce(const scenes::BuiltScene& scene, int packet, int threads, size_t points, int repeat) {
    Run best;
    best.seconds = 1e30;
    for (int r = 0; r < repeat; ++r) {
        host::Context ctx;
        scenes::ScanConfig cfg;
        cfg.packetWidth = packet;
        cfg.threads = threads;
        cfg.targetPoints = points;
        const double t0 = host::nowSeconds();
        auto scan = scenes::scanScene(ctx, cfg, scene);
        const double t = host::nowSeconds() - t0;
        if (!scan) {
            std::fprintf(stderr, "bench_scene: %s\n", scan.error().message.c_str());
            std::exit(1);
        }
        if (t < best.seconds) best = {t, scan->stats.rays, scan->stats.points};
    }
    return best;
}

} // namespace

int main(int argc, char** argv) {
    size_t points = 0;
    int repeat = 2;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--points")) points = size_t(std::atoll(argv[i + 1]));
        if (!std::strcmp(argv[i], "--repeat")) repeat = std::max(1, std::atoi(argv[i + 1]));
    }
    host::Context ctx;
    const double t0 = host::nowSeconds();
    auto scene = scenes::loadPreset(ctx, "office");
    if (!scene) {
        std::fprintf(stderr, "bench_scene: %s\n", scene.error().message.c_str());
        return 1;
    }
    const double tBuild = host::nowSeconds() - t0;
    const unsigned hw = std::thread::hardware_concurrency();
    std::printf("bench_scene: office preset, %zu triangles, %zu stations, %u hardware threads (scene build %.4f s)\n",
                scene->mesh.triangleCount(), scene->stations.size(), hw, tBuild);
    std::printf("%-28s %8s %10s %10s %9s %9s %7s\n", "variant", "seconds", "rays", "points", "Mrays/s", "Mpts/s",
                "speedup");
    struct Variant {
        const char* name;
        int packet, threads;
    };
    const Variant variants[] = {{"rtcIntersect1, 1 thread", 1, 1},
                                {"rtcIntersect1, all threads", 1, 0},
                                {"rtcIntersect8, all threads", 8, 0},
                                {"rtcIntersect16, 1 thread", 16, 1},
                                {"rtcIntersect16, all threads", 16, 0}};
    double base = 0;
    Run full{};
    for (const auto& v : variants) {
        const Run r = scanOnce(*scene, v.packet, v.threads, points, repeat);
        if (base == 0) base = r.seconds;
        if (v.packet == 16 && v.threads == 0) full = r;
        std::printf("%-28s %8.3f %10llu %10llu %9.2f %9.2f %6.2fx\n", v.name, r.seconds, (unsigned long long)r.rays,
                    (unsigned long long)r.points, double(r.rays) / r.seconds / 1e6, double(r.points) / r.seconds / 1e6,
                    base / r.seconds);
    }
    // The whole job as `walkscan scene office` does it, without the disk: scan and encode the PLY.
    host::Context c2;
    const double t1 = host::nowSeconds();
    auto scan = scenes::scanScene(c2, {}, *scene);
    const double tScan = host::nowSeconds() - t1;
    auto bytes = host::encodePly(scan->cloud);
    const double tEncode = host::nowSeconds() - t1 - tScan;
    std::printf("default office scene: %llu points; scan %.3f s + PLY encoding %.3f s (%.0f MB) = %.3f s "
                "(target <= 10 s)\n",
                (unsigned long long)scan->stats.points, tScan, tEncode, double(bytes->size()) / 1e6, tScan + tEncode);
    (void)full;
    return 0;
}
