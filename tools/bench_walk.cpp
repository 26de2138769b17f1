// Benchmark of the micro level: one step (100 frames: footprint search, CCD
// target posture, splines, IK) on one core, steps per second, and how many DHMs
// could walk at once in real time. Baseline in the same run: the bare cost of
// posing a step's 100 frames (forward kinematics) plus its footprint search,
// the floor under any step synthesis. Times are CPU seconds of the benchmark's
// thread (the walk's own per-step figures), so other load on a shared machine
// does not count; the machine the figures were taken on is a 2-core VM.
//
//   bench_walk [REFERENCE_CLIP] [--steps N] [--no-twist] [--only stairs|ramps]
//     (--no-twist: the flat stance foot holds its yaw; --only: that terrain's walks alone, for a profiler)
//   bench_walk --dhms N [--model DIR] [--scene NAME] [--threads T]   (many DHMs at once: bench_walk_dhms.cpp)
// Default reference: ../shared/data/mocap/bandai/dataset-2_walk_normal_001.bvh
// (Bandai Namco Research Motion Dataset).
#include "bench_walk_dhms.h"

#include "walk/validate.h"
#include "walk/walk.h"

#include "walkscan/version.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

using namespace host;

namespace {
double threadCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Walk points every 2 cm over a surface z(x) across y ∈ [-0.9, 0.9], x ∈ [x0, x1].
EnvironmentModel surfaceModel(double x0, double x1, double (*z)(double)) {
    EnvironmentModel m;
    m.voxelSize = 0.02;
    for (double x = x0; x <= x1; x += 0.02)
        for (double y = -0.9; y <= 0.9; y += 0.02) m.points.emplace_back(float(x), float(y), float(z(x)));
    m.normals.assign(m.points.size(), glm::vec3(0, 0, 1));
    m.isWalk.assign(m.points.size(), 1);
    m.surfaceId.assign(m.points.size(), 0);
    return m;
}
// A flight of 12 risers of 0.16 m and treads of 0.28 m from x = 3, landings either side; a 1:12 ramp of 6 m from x = 3.
double stairZ(double x) {
    return x < 3 ? 0.0 : 0.16 * std::min(12.0, 1.0 + std::floor((x - 3) / 0.28));
}
double rampZ(double x) {
    return std::clamp((x - 3) / 12.0, 0.0, 0.5);
}
Trajectory over(double from, double to, double (*z)(double)) {
    Trajectory t;
    const double d = to > from ? 0.1 : -0.1;
    for (double x = from; (to - x) * d >= -1e-9; x += d) {
        t.floor.emplace_back(x, 0.0, z(x));
        t.points.emplace_back(x, 0.0, z(x) + 0.95);
    }
    t.length = std::abs(to - from);
    return t;
}
struct ModeTimes {
    std::vector<double> s;
    void add(double v) { s.push_back(v); }
    void print(const char* name, double levelMean) {
        if (s.empty()) return;
        std::sort(s.begin(), s.end());
        double sum = 0;
        for (double v : s) sum += v;
        const double mean = sum / double(s.size());
        std::printf("  %-12s %5zu steps: mean %.3f ms, median %.3f ms, p95 %.3f ms; / level step %.2f\n", name,
                    s.size(), mean * 1e3, s[s.size() / 2] * 1e3, s[s.size() * 95 / 100] * 1e3, mean / levelMean);
    }
};
} // namespace

int main(int argc, char** argv) {
    std::filesystem::path clip =
        std::filesystem::path(WALKSCAN_DATA_DIR_DEFAULT) / "mocap/bandai/dataset-2_walk_normal_001.bvh";
    int targetSteps = 2000;
    DhmsOptions dhms;
    bool many = false;
    WalkConfig cfg;
    std::string only; // "stairs" or "ramps": that terrain's walks alone (no level walk, no baseline)
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--steps") && i + 1 < argc)
            targetSteps = std::max(10, std::atoi(argv[++i]));
        else if (!std::strcmp(argv[i], "--no-twist"))
            cfg.stanceFootTwist = false;
        else if (!std::strcmp(argv[i], "--only") && i + 1 < argc) {
            only = argv[++i];
            if (only != "stairs" && only != "ramps") {
                std::fprintf(stderr, "bench_walk: --only takes stairs or ramps\n");
                return 2;
            }
        } else if (!std::strcmp(argv[i], "--dhms") && i + 1 < argc) {
            many = true;
            dhms.dhms = std::atoi(argv[++i]);
        } else if (!std::strcmp(argv[i], "--model") && i + 1 < argc)
            dhms.modelDir = argv[++i];
        else if (!std::strcmp(argv[i], "--scene") && i + 1 < argc)
            dhms.scene = argv[++i];
        else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc)
            dhms.threads = std::atoi(argv[++i]);
        else if (argv[i][0] == '-') {
            std::fprintf(stderr, "bench_walk: unknown option %s (or its value is missing)\n", argv[i]);
            return 2;
        } else
            clip = argv[i];
    }
    if (many) {
        if (dhms.dhms < 1 || dhms.threads < 0) {
            std::fprintf(stderr, "bench_walk: --dhms needs a count >= 1 and --threads one >= 0\n");
            return 2;
        }
        return benchDhms(dhms);
    }
    if (!std::filesystem::exists(clip)) {
        std::fprintf(stderr,
                     "bench_walk: reference clip %s not found (pass one as the "
                     "first argument)\n",
                     clip.string().c_str());
        return 2;
    }
    Context ctx;
    auto ref = gaitFromClipFile(ctx, clip);
    if (!ref) {
        std::fprintf(stderr, "bench_walk: %s\n", ref.error().message.c_str());
        return 2;
    }
    // The level walk's mean step: the unit of the modes' ratios (NaN with --only).
    double mean = std::numeric_limits<double>::quiet_NaN();
    double sink = 0;
    if (only.empty()) {
        // A 30 m straight walk over a flat plane of walk points every 2 cm (about
        // 300k points).
        const double length = 30;
        const EnvironmentModel plane = flatWalkPlane(-2, length + 2, -2, 2, 0.0, 0.02);
        Trajectory path;
        for (double x = 0; x <= length + 1e-9; x += 0.1) path.points.emplace_back(x, 0.0, 0.9);
        path.length = length;

        // Synthesis: repeat walks until targetSteps steps are done; per-step times
        // from the walk itself.
        std::vector<double> stepSeconds;
        double cpu = 0;
        int walks = 0;
        size_t frames = 0;
        while (int(stepSeconds.size()) < targetSteps) {
            const double t0 = threadCpuSeconds();
            auto w = synthesiseWalk(ctx, cfg, plane, path, *ref, ref->motion.body);
            cpu += threadCpuSeconds() - t0;
            if (!w) {
                std::fprintf(stderr, "bench_walk: %s\n", w.error().message.c_str());
                return 1;
            }
            for (const auto& s : w->steps) stepSeconds.push_back(s.computeSeconds);
            frames += w->motion.frames.size();
            ++walks;
        }
        std::sort(stepSeconds.begin(), stepSeconds.end());
        double sum = 0;
        for (double s : stepSeconds) sum += s;
        mean = sum / double(stepSeconds.size());
        const double median = stepSeconds[stepSeconds.size() / 2];
        const double p95 = stepSeconds[stepSeconds.size() * 95 / 100];

        // Baseline: 100 forward kinematics and one footprint search per step.
        auto grid = WalkPointGrid::build(plane);
        WalkPointQuery query(*grid);
        const int baseSteps = std::max(200, targetSteps / 4);
        const double b0 = threadCpuSeconds();
        for (int k = 0; k < baseSteps; ++k) {
            for (int f = 0; f < 100; ++f) {
                DhmPosture q = ref->postureAtPhase(Side::Left, f / 100.0);
                q[0] = 0.01 * k;
                sink += dhmForwardKinematics(ref->motion.body, q).position[size_t(DhmPoint::ToeTipL)].z;
            }
            const auto fp =
                query.searchFootprint({0.5 + 0.01 * (k % 1000), 0.1, 0.0}, {1, 0, 0}, 0.22, FootprintSearchConfig{});
            sink += fp ? fp->centroid.x : 0.0;
        }
        const double base = (threadCpuSeconds() - b0) / baseSteps;

        const double stepTime = 60.0 / ref->cadence; // seconds of motion one step covers
        std::printf("bench_walk (walkscan %s), reference %s, %s stance foot, 1 core\n", WALKSCAN_VERSION,
                    clip.filename().string().c_str(), cfg.stanceFootTwist ? "twisting" : "held");
        std::printf(
            "  walks: %d x %.0f m, %zu steps, %zu frames, %.3f s CPU (with the walk-point grid and the metrics)\n",
            walks, length, stepSeconds.size(), frames, cpu);
        std::printf("  one step (100 frames): mean %.3f ms, median %.3f ms, p95 %.3f "
                    "ms  (target <= 0.5 ms; paper 271 ms)\n",
                    mean * 1e3, median * 1e3, p95 * 1e3);
        std::printf("  steps per second: %.0f\n", 1.0 / mean);
        std::printf("  baseline (100 FK + one footprint search): %.3f ms per step; "
                    "synthesis / baseline = %.1f\n",
                    base * 1e3, mean / base);
        std::printf("  real time: a step covers %.3f s of motion (%.0f frames at 30 "
                    "Hz); DHMs walking at once in real time on one core: %.0f\n",
                    stepTime, stepTime * 30, stepTime / mean);
    }
    // Stairs and ramps: a 12-riser flight and a 1:12 ramp walked up and down, per-step time by mode.
    {
        const EnvironmentModel stairs = surfaceModel(-1, 12, stairZ), ramp = surfaceModel(-1, 14, rampZ);
        std::map<StepMode, ModeTimes> byMode;
        for (int rep = 0; rep < std::max(1, targetSteps / 200); ++rep)
            for (int k = 0; k < 2; ++k)
                for (bool up : {true, false}) {
                    if (!only.empty() && (k == 0) != (only == "stairs")) continue;
                    const EnvironmentModel* model = k == 0 ? &stairs : &ramp;
                    double (*z)(double) = k == 0 ? stairZ : rampZ;
                    const double to = k == 0 ? 9.0 : 11.0;
                    auto w = synthesiseWalk(ctx, cfg, *model, up ? over(0.5, to, z) : over(to, 0.5, z), *ref,
                                            ref->motion.body);
                    if (!w) {
                        std::fprintf(stderr, "bench_walk: %s\n", w.error().message.c_str());
                        return 1;
                    }
                    for (const auto& s : w->steps) byMode[s.mode].add(s.computeSeconds);
                }
        std::printf("  by mode (a 12-riser flight of 0.16 m x 0.28 m and a 1:12 ramp, up and down; target <= 1 ms "
                    "per stair step):\n");
        for (auto& [mode, t] : byMode) t.print(stepModeName(mode), mean);
    }
    return sink == 12345.678 ? 3 : 0;
}
