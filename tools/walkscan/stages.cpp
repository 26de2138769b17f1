#include "stages.h"

#include "cli.h"
#include "versions.h"

#include "core/parse.h"

#include "gpu/context.h"
#include "gpu/kernels/voxel_model.h"

#include <cmath>
#include <cstdio>
#include <iostream>

namespace fs = std::filesystem;

namespace cli {

ModelDevice::ModelDevice() = default;
ModelDevice::~ModelDevice() {
    kernels.reset();
    vk.reset();
}
ModelDevice::ModelDevice(ModelDevice&&) noexcept = default;
ModelDevice& ModelDevice::operator=(ModelDevice&&) noexcept = default;

host::Result<ModelDevice> openModelDevice(host::Context& ctx, host::Device device) {
    ModelDevice out;
    if (device == host::Device::Cpu) return out;
    auto made = gpu::Context::create();
    if (!made) {
        if (device == host::Device::Gpu) return made.error().withContext("--device gpu");
        ctx.info("no GPU for the model stages (" + made.error().message + "); using the CPU reference");
        return out;
    }
    std::shared_ptr<gpu::Context> vk(std::move(made).value());
    auto k = gpu::modelKernelsFor(*vk, device, ctx);
    if (!k) return k.error().withContext("--device gpu");
    if (!*k) return out;
    out.vk = std::move(vk);
    out.kernels = std::move(k).value();
    out.name = out.kernels->deviceName();
    return out;
}

host::Result<host::RouteQuery> routeQueryFromArgs(const ParsedArgs& args) {
    if (!args.has("start") || !args.has("goal")) return host::Error::badInput("--start and --goal are required");
    auto start = host::parseVec3(*args.get("start"), "--start");
    if (!start) return start.error();
    auto goal = host::parseVec3(*args.get("goal"), "--goal");
    if (!goal) return goal.error();
    return host::makeRouteQuery(*start, *goal, args.getOr("profile", "adult"), args.getOr("prefer", "shortest"));
}

host::Result<std::optional<host::OutOfCoreConfig>> outOfCoreFromArgs(const ParsedArgs& args) {
    if (!args.has("max-memory") && !args.has("tile-bricks") && !args.has("temp-dir"))
        return std::optional<host::OutOfCoreConfig>();
    auto gb = args.number("max-memory", 4);
    auto tiles = args.number("tile-bricks", 0);
    if (!gb) return gb.error();
    if (!tiles) return tiles.error();
    if (!(*gb > 0)) return host::Error::badInput("--max-memory must be a positive number of GB");
    if (!(*tiles >= 0 && *tiles <= 4096 && *tiles == std::floor(*tiles)))
        return host::Error::badInput("--tile-bricks must be a whole number in [0, 4096]");
    keepLargeBlocks(false);
    host::OutOfCoreConfig ooc;
    ooc.maxMemory = *gb * 1e9;
    ooc.tileBricks = int(*tiles);
    ooc.tempDir = args.getOr("temp-dir", "");
    return std::optional<host::OutOfCoreConfig>(ooc);
}

int runMainJob(host::Context& ctx, const std::string& cmd, const host::PipelineConfig& cfg, host::MainJob job) {
    // 1. The model stage's device, unless a model folder is reused.
    ModelDevice device;
    if (!job.modelDir) {
        auto dev = openModelDevice(ctx, cfg.model.device);
        if (!dev) return fail(cmd, dev.error());
        device = std::move(*dev);
        job.accelerator = device.kernels.get();
        job.deviceName = device.name;
        job.extra["versions"] = libraryVersions();
    }
    // 2. The stages (host/pipeline).
    auto done = host::runMainJob(ctx, cfg, job);
    if (!done) return fail(cmd, done.error());
    // 3. What they made.
    const host::EnvironmentModel& m = *done->model.model;
    const host::NavGraph& g = *done->model.graph;
    std::cout << "model: " << m.points.size() << " points, " << m.surfaces.size()
              << " walk surfaces; graph: " << g.nodes.size() << " nodes, " << g.edges.size() << " edges, "
              << g.barriers.size() << " barriers (" << done->modelDir.string() << ")\n";
    for (const auto& w : done->walks)
        std::cout << "walk: " << w.walk.metrics.steps << " steps, " << w.walk.motion.frames.size() << " frames, "
                  << w.walk.metrics.pathLength << " m in " << w.walk.metrics.duration << " s"
                  << (w.walk.reachedGoal ? "" : " (goal not reached)") << "\n";
    std::cout << timingTable(ctx.timings(), cmd + " timings");
    const auto& steps = done->walks[0].walk.steps;
    if (!steps.empty()) {
        double sum = 0;
        for (const auto& s : steps) sum += s.computeSeconds;
        std::printf("micro level per step: %.3f ms (mean of %zu steps)\n", 1e3 * sum / double(steps.size()),
                    steps.size());
    }
    std::cout << "report: " << fs::absolute(job.out / "report.html").string() << "\n";
    return EXIT_OK;
}

} // namespace cli
