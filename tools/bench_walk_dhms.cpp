// bench_walk --dhms N: many digital humans at once. N DHMs of mixed subjects (the built-in gait and the shared
// Bandai clips) and ability profiles (adult, elderly, wheelchair) walk the office's routes (its start/goal pairs
// with known answers, both ways), all cores synthesising, and the benchmark says how many DHMs that keeps walking in
// real time.
//
// What "in real time" means here: a DHM walks in real time when its motion is synthesised at least as fast as it
// plays, 30 frames of 30 Hz play-out per second of wall time. The synthesiser makes 100 frames per step (about
// 180 Hz at the built-in cadence); they are counted as the motion's duration times 30, the frames a 30 Hz
// player shows. N DHMs walk at once in real time when together they get at least 30·N such frames per second, so
// the figure is N_realtime = (30 Hz frames synthesised per wall second) / 30 = motion seconds per wall second.
// A DHM needs its next step before its current one has played (a step covers about 0.55 s): the per-step times
// (mean, p95, max) say how far under that each step stays.
//
// Each walk is synthesiseWalk as the walk stage calls it (on the model's walk-point grid, built once and shared by
// every walk on the model, as the walk stage shares it; then the steps, then the walk metrics); its cost beyond its
// steps is reported as the per-walk setup. The routes are planned once per (pair, direction, profile) and the grid
// built once before the clock starts: both are shared, built data (the grid's build time is printed).
#include "bench_walk_dhms.h"

#include "pipeline/pipeline.h"
#include "scenes/scenes.h"
#include "walkscan/version.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

using namespace host;

namespace {

namespace fs = std::filesystem;

double threadCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
double wallSeconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
Context quietContext() {
    return Context(
        [](LogLevel level, std::string_view msg) {
            if (level == LogLevel::Warning) std::fprintf(stderr, "  warning: %.*s\n", int(msg.size()), msg.data());
        },
        {});
}
// A walk's own context: its warnings (a walk that stops says why) are not printed a thousand times; the walk's
// stop reason is kept instead.
Context silentContext() {
    return Context([](LogLevel, std::string_view) {}, {});
}

// One route a DHM can take: a pair of the scene, one way, planned for one profile.
struct BenchRoute {
    std::string name;
    std::string profile;
    bool stairStepTo = false;
    std::shared_ptr<const RouteResult> route;
};

// What one DHM's walk left (its motion is dropped at once: a thousand walks' frames would not fit in memory).
struct DhmRun {
    bool ok = false, reached = false;
    std::string error, stopReason;
    std::string who;          ///< subject, route and profile
    double motionSeconds = 0; ///< duration of the synthesised motion
    size_t frames = 0;        ///< frames as synthesised (100 per step)
    double cpuSeconds = 0;    ///< thread CPU seconds of the whole synthesiseWalk call
    std::vector<double> stepSeconds;
};

struct Percentiles {
    double mean = 0, median = 0, p95 = 0, max = 0;
};
Percentiles percentiles(std::vector<double> v) {
    Percentiles p;
    if (v.empty()) return p;
    std::sort(v.begin(), v.end());
    double sum = 0;
    for (double x : v) sum += x;
    p.mean = sum / double(v.size());
    p.median = v[v.size() / 2];
    p.p95 = v[std::min(v.size() - 1, v.size() * 95 / 100)];
    p.max = v.back();
    return p;
}

double loadAverage() {
    std::ifstream f("/proc/loadavg");
    double l = -1;
    f >> l;
    return l;
}

// 1. The model: a model folder, or the scene scanned and modelled here (the CPU reference, as on a machine
// without a GPU).
Result<BuiltModel> benchModel(Context& ctx, const DhmsOptions& o, const scenes::BuiltScene& scene) {
    if (!o.modelDir.empty()) return loadModelFolder(o.modelDir);
    auto scan = scenes::scanScene(ctx, scenes::ScanConfig{}, scene);
    if (!scan) return scan.error();
    PipelineConfig cfg;
    cfg.model.device = Device::Cpu;
    auto built = runModelStage(ctx, cfg, scan->cloud);
    if (!built) return built.error();
    if (!built->graph)
        return Error::runtime("the " + scene.name + " model has no graph: " +
                              (built->graphError ? built->graphError->message : std::string("unknown reason")));
    return built;
}

// 2. The routes: each reachable pair both ways, for each profile; the ones a profile cannot take are left out.
std::vector<BenchRoute> benchRoutes(Context& ctx, const BuiltModel& model, const scenes::BuiltScene& scene,
                                    const std::vector<std::string>& profiles, size_t& unreachable) {
    std::vector<BenchRoute> routes;
    RoutePlanner planner(*model.model, *model.graph);
    for (const auto& pair : scene.truth.pairs) {
        if (!pair.reachable) continue;
        for (int way = 0; way < 2; ++way)
            for (const auto& profile : profiles) {
                const glm::dvec3 from = way ? pair.goal : pair.start, to = way ? pair.start : pair.goal;
                auto q = makeRouteQuery(from, to, profile, "shortest");
                if (!q) continue;
                auto r = planner.plan(ctx, RouteConfig{}, *q);
                if (!r || !r->reachable) {
                    ++unreachable;
                    continue;
                }
                routes.push_back({pair.name + (way ? " (back)" : ""), profile, q->profile.stairStepTo,
                                  std::make_shared<RouteResult>(std::move(*r))});
            }
    }
    return routes;
}

// 3. The subjects: the built-in gait and the shared clips that are there and analyse.
std::vector<std::shared_ptr<const SubjectGait>> benchSubjects(Context& ctx) {
    std::vector<std::string> ids = {"builtin"};
    const fs::path bandai = fs::path(WALKSCAN_DATA_DIR_DEFAULT) / "mocap/bandai";
    for (const char* clip :
         {"dataset-2_walk_normal_001.bvh", "dataset-2_walk_elderly_001.bvh", "dataset-2_walk_feminine_001.bvh",
          "dataset-2_walk_masculine_001.bvh", "dataset-2_walk_youthful_001.bvh", "dataset-2_walk_active_001.bvh"}) {
        if (fs::exists(bandai / clip))
            ids.push_back((bandai / clip).string());
        else
            std::printf("  subject %s: not found under %s, left out\n", clip, bandai.string().c_str());
    }
    std::vector<std::shared_ptr<const SubjectGait>> subjects;
    for (const auto& id : ids) {
        auto s = loadSubject(ctx, id, std::nullopt);
        if (s)
            subjects.push_back(*s);
        else
            std::printf("  subject %s: %s, left out\n", id.c_str(), s.error().message.c_str());
    }
    return subjects;
}

// One DHM's walk, as the walk stage makes it (pipeline/walk_stage.cpp): the subject's own stride, step-to stairs
// for a profile that takes them so.
DhmRun walkOne(const WalkPointGrid& walkPoints, const BenchRoute& route, const SubjectGait& subject) {
    Context ctx = silentContext();
    WalkConfig cfg;
    if (route.stairStepTo) cfg.stairPattern = StairPattern::StepTo;
    DhmRun run;
    const double t0 = threadCpuSeconds();
    auto w = synthesiseWalk(ctx, cfg, walkPoints, route.route->trajectory, subject.gait, subject.gait.motion.body);
    run.cpuSeconds = threadCpuSeconds() - t0;
    if (!w) {
        run.error = w.error().message;
        return run;
    }
    run.ok = true;
    run.reached = w->reachedGoal;
    run.stopReason = w->stopReason;
    run.frames = w->motion.frames.size();
    run.motionSeconds = double(run.frames) * w->motion.frameTime;
    for (const auto& s : w->steps) run.stepSeconds.push_back(s.computeSeconds);
    return run;
}

} // namespace

int benchDhms(const DhmsOptions& o) {
    Context ctx = quietContext();
    std::printf("bench_walk --dhms %d (walkscan %s)\n", o.dhms, WALKSCAN_VERSION);
    auto scene = scenes::loadPreset(ctx, o.scene);
    if (!scene) {
        std::fprintf(stderr, "bench_walk: %s\n", scene.error().message.c_str());
        return 2;
    }
    const double m0 = wallSeconds();
    auto model = benchModel(ctx, o, *scene);
    if (!model) {
        std::fprintf(stderr, "bench_walk: %s\n", model.error().message.c_str());
        return model.error().code == ErrorCode::BadInput ? 2 : 1;
    }
    if (!model->graph) {
        std::fprintf(stderr, "bench_walk: %s has no navigation graph (graph.bin)\n", o.modelDir.string().c_str());
        return 2;
    }
    size_t walkPoints = 0;
    for (auto f : model->model->isWalk) walkPoints += f != 0;
    std::printf("  model: %s, %zu points, %zu walk points (%s in %.1f s)\n",
                o.modelDir.empty() ? ("scene " + o.scene).c_str() : o.modelDir.string().c_str(),
                model->model->points.size(), walkPoints, o.modelDir.empty() ? "scanned and modelled" : "loaded",
                wallSeconds() - m0);

    const std::vector<std::string> profiles = {"adult", "elderly", "wheelchair"};
    size_t unreachable = 0;
    const double r0 = wallSeconds();
    const auto routes = benchRoutes(ctx, *model, *scene, profiles, unreachable);
    std::printf("  routes: %zu (the scene's reachable pairs both ways x %zu profiles; %zu a profile cannot take, left "
                "out), planned in %.2f s\n",
                routes.size(), profiles.size(), unreachable, wallSeconds() - r0);
    const auto subjects = benchSubjects(ctx);
    std::printf("  subjects: %zu (", subjects.size());
    for (size_t i = 0; i < subjects.size(); ++i) std::printf("%s%s", i ? ", " : "", subjects[i]->subject.id.c_str());
    std::printf(")\n");
    if (routes.empty() || subjects.empty()) {
        std::fprintf(stderr, "bench_walk: no route or no subject to walk\n");
        return 1;
    }

    // The model's walk-point grid, built once and shared by every walk (BuiltModel::walkPointGrid).
    const double g0 = threadCpuSeconds();
    const auto walkGrid = model->walkPointGrid();
    if (!walkGrid) {
        std::fprintf(stderr, "bench_walk: %s\n", walkGrid.error().message.c_str());
        return 1;
    }
    std::printf("  walk-point grid: %zu walk points, built once in %.1f ms CPU and shared by every walk\n",
                (*walkGrid)->size(), 1e3 * (threadCpuSeconds() - g0));

    // 4. The DHMs: DHM i takes subject i mod S and route (i / S + i) mod R, so every subject meets every route and
    // profile; `threads` workers take the next DHM as they finish one.
    const unsigned threads = o.threads > 0 ? unsigned(o.threads) : std::max(1u, std::thread::hardware_concurrency());
    const size_t n = size_t(o.dhms);
    std::vector<DhmRun> runs(n);
    std::atomic<size_t> next{0};
    std::vector<double> threadCpu(threads, 0.0);
    auto worker = [&](unsigned t) {
        const double c0 = threadCpuSeconds();
        for (size_t i; (i = next.fetch_add(1)) < n;) {
            const BenchRoute& route = routes[(i / subjects.size() + i) % routes.size()];
            runs[i] = walkOne(**walkGrid, route, *subjects[i % subjects.size()]);
            runs[i].who = subjects[i % subjects.size()]->subject.id + " on " + route.name + " (" + route.profile + ")";
        }
        threadCpu[t] = threadCpuSeconds() - c0;
    };
    const double load0 = loadAverage();
    const double w0 = wallSeconds();
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker, t);
    worker(0);
    for (auto& t : pool) t.join();
    const double wall = wallSeconds() - w0;

    // 5. The figures.
    size_t ok = 0, reached = 0, frames = 0;
    double motion = 0, walkCpu = 0, stepCpu = 0, cpu = 0;
    std::vector<double> steps;
    std::string firstError, firstStop;
    std::map<std::string, int> stops; // walks that stopped before the goal, by subject, route and profile
    for (const auto& r : runs) {
        if (!r.ok) {
            if (firstError.empty()) firstError = r.error;
            continue;
        }
        if (!r.reached && firstStop.empty()) firstStop = r.who + ": " + r.stopReason;
        if (!r.reached) ++stops[r.who];
        ++ok;
        reached += r.reached;
        frames += r.frames;
        motion += r.motionSeconds;
        walkCpu += r.cpuSeconds;
        for (double s : r.stepSeconds) stepCpu += s;
        steps.insert(steps.end(), r.stepSeconds.begin(), r.stepSeconds.end());
    }
    for (double c : threadCpu) cpu += c;
    const Percentiles p = percentiles(steps);
    const double frames30 = motion * 30;
    const double realtimeWall = motion / wall;
    const double realtimeCpu = walkCpu > 0 ? motion / walkCpu * threads : 0;
    std::printf("  %zu DHMs on %u threads (%u hardware threads; load average %.2f before): %zu walked, %zu reached "
                "the goal, %zu failed%s%s\n",
                n, threads, std::thread::hardware_concurrency(), load0, ok, reached, n - ok,
                firstError.empty() ? "" : " (first: ", firstError.empty() ? "" : (firstError + ")").c_str());
    if (!firstStop.empty()) {
        std::printf("  walks that stopped before the goal, by subject, route and profile:");
        for (const auto& [who, count] : stops) std::printf(" %s x%d;", who.c_str(), count);
        std::printf("\n  the first: %s\n", firstStop.c_str());
    }
    std::printf(
        "  motion: %.0f s (%.1f s per DHM), %zu steps, %zu frames synthesised (%.0f Hz), %.0f frames at 30 Hz\n",
        motion, ok ? motion / double(ok) : 0.0, steps.size(), frames, motion > 0 ? double(frames) / motion : 0.0,
        frames30);
    std::printf(
        "  wall %.2f s, CPU %.2f s (%.2f cores busy); per walk: %.1f ms CPU, of it %.1f ms setup (the floor line, "
        "the terrain profile, the metrics) and %.1f ms steps\n",
        wall, cpu, cpu / wall, ok ? 1e3 * walkCpu / double(ok) : 0.0, ok ? 1e3 * (walkCpu - stepCpu) / double(ok) : 0.0,
        ok ? 1e3 * stepCpu / double(ok) : 0.0);
    std::printf("  per step: mean %.3f ms, median %.3f ms, p95 %.3f ms, max %.3f ms CPU (a step covers %.2f s of "
                "motion)\n",
                p.mean * 1e3, p.median * 1e3, p.p95 * 1e3, p.max * 1e3,
                steps.empty() ? 0.0 : motion / double(steps.size()));
    std::printf("  30 Hz frames per second: %.0f by wall time\n", frames30 / wall);
    std::printf("  DHMs walking at once in real time at 30 Hz (N_realtime = frames per second / 30): %.0f by wall time "
                "on this machine as loaded; %.0f on %u otherwise idle cores (from the walks' own CPU time)\n",
                realtimeWall, realtimeCpu, threads);
    std::printf("  goal >= 1000 on 2 cores: %s (wall), %s (CPU)\n", realtimeWall >= 1000 ? "met" : "NOT met",
                realtimeCpu >= 1000 ? "met" : "NOT met");
    return ok > 0 ? 0 : 1;
}
