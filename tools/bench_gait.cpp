// Benchmark: reading, retargeting and analysing a gait clip. Target: a 10 s clip read and analysed in ≤ 20 ms.
// Baselines in the same run: reading alone (the ratio says what the DHM and the analysis add) and the C3D trial.
//
// usage: bench_gait [--data DIR] [--repeat N]
//   DIR defaults to the shared data folder; clips missing there are skipped. A 10 s clip of the built-in gait at
//   120 Hz is always measured (written to a temporary BVH first, so reading is real file parsing).
#include "dhm/retarget.h"
#include "gait/database.h"
#include "gait/export.h"
#include "gait/gait.h"
#include "io/bvh_reader.h"
#include "io/bvh_writer.h"
#include "io/c3d_reader.h"

#include "walkscan/version.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {

double quartileMs(int repeat, const std::function<void()>& fn) {
    std::vector<double> t;
    for (int i = 0; i < repeat; ++i) {
        const double a = host::nowSeconds();
        fn();
        t.push_back((host::nowSeconds() - a) * 1000.0);
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 4]; // lower quartile: the machine is shared, so contention only ever adds time
}

struct Row {
    std::string name;
    double seconds = 0; // clip duration
    size_t frames = 0;
    double readMs = 0, retargetMs = 0, analyseMs = 0;
};

bool measure(const fs::path& path, int repeat, Row& row) {
    host::Context ctx;
    auto clip = host::readClip(path);
    if (!clip) {
        std::fprintf(stderr, "bench_gait: %s\n", clip.error().message.c_str());
        return false;
    }
    row.frames = clip->frameCount;
    row.seconds = clip->duration();
    row.readMs = quartileMs(repeat, [&] { auto c = host::readClip(path); });
    auto rt = host::retargetClip(ctx, {}, *clip);
    if (!rt) {
        std::fprintf(stderr, "bench_gait: %s\n", rt.error().message.c_str());
        return false;
    }
    row.retargetMs = quartileMs(repeat, [&] { auto r = host::retargetClip(ctx, {}, *clip); });
    row.analyseMs =
        quartileMs(repeat, [&] { auto g = host::analyseGait(ctx, {}, rt->motion, rt->landmarks.floorHeight); });
    return true;
}

} // namespace

int main(int argc, char** argv) {
    fs::path data = WALKSCAN_DATA_DIR_DEFAULT;
    int repeat = 15;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--data") && i + 1 < argc)
            data = argv[++i];
        else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc)
            repeat = std::max(1, std::atoi(argv[++i]));
        else {
            std::fprintf(stderr, "usage: bench_gait [--data DIR] [--repeat N]\n");
            return 2;
        }
    }
    // 1. A 10 s clip of the built-in gait, 120 Hz, as a BVH file (the CMU frame rate).
    host::DefaultGaitConfig cfg;
    cfg.frameRate = 120;
    cfg.cycles = 10.0 / (120.0 / cfg.cadence);
    const fs::path tmp = fs::temp_directory_path() / "walkscan-bench-gait-10s.bvh";
    if (auto s = host::writeBvh(tmp, host::dhmMotionToClip(host::defaultGaitMotion(cfg))); !s) {
        std::fprintf(stderr, "bench_gait: %s\n", s.error().message.c_str());
        return 1;
    }
    std::vector<std::pair<std::string, fs::path>> clips = {
        {"built-in gait, 10 s BVH @120 Hz", tmp},
        {"Bandai normal_001 BVH @30 Hz", data / "mocap/bandai/dataset-2_walk_normal_001.bvh"},
        {"Bandai elderly_002 BVH @30 Hz", data / "mocap/bandai/dataset-2_walk_elderly_002.bvh"},
        {"CMU 07_01 BVH @120 Hz", data / "mocap/cmu/07_01.bvh"},
        {"C3D HC002D @100 Hz, 235 points", data / "gaitlab/biomechzoo/HC002D_straight.c3d"},
    };
    std::printf("bench_gait: read + retarget + analyse, lower quartile of %d runs, one thread, %u hardware threads\n\n",
                repeat, std::thread::hardware_concurrency());
    std::printf("%-34s %7s %7s %8s %9s %9s %9s %10s %12s\n", "clip", "s", "frames", "read_ms", "retarget", "analyse",
                "total_ms", "per_10s_ms", "total/read");
    for (const auto& [name, path] : clips) {
        if (!fs::exists(path)) {
            std::printf("%-34s skipped (not found: %s)\n", name.c_str(), path.string().c_str());
            continue;
        }
        Row r;
        r.name = name;
        if (!measure(path, repeat, r)) continue;
        const double total = r.readMs + r.retargetMs + r.analyseMs;
        std::printf("%-34s %7.2f %7zu %8.2f %9.2f %9.2f %9.2f %10.2f %12.2f\n", name.c_str(), r.seconds, r.frames,
                    r.readMs, r.retargetMs, r.analyseMs, total, r.seconds > 0 ? total * 10.0 / r.seconds : 0.0,
                    total / r.readMs);
    }
    std::printf("\ntarget: a 10 s clip read and analysed (read + retarget + analyse) in <= 20 ms\n");
    fs::remove(tmp);
    return 0;
}
