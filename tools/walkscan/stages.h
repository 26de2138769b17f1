#pragma once
// What the CLI adds to the pipeline (host/pipeline): the GPU device of the model stage, the route query from the
// command line, and the main job's presentation for `walkscan run` and `walkscan demo`.

#include "core/context.h"
#include "core/result.h"
#include "model/model_build.h"
#include "pipeline/pipeline.h"

#include <memory>
#include <optional>
#include <string>

namespace gpu {
class Context;
class VoxelModelKernels;
} // namespace gpu

namespace cli {

/// The GPU kernels of the model stages: Gpu demands them on any Vulkan device; Auto takes them on a hardware GPU
/// and falls back to the CPU reference (with a note) on a CPU-only device or when there is none; Cpu never.
struct ModelDevice {
    std::shared_ptr<gpu::Context> vk; ///< held only so the kernels outlive nothing they use
    std::unique_ptr<gpu::VoxelModelKernels> kernels;
    std::string name = "cpu"; ///< what built the model
    ModelDevice();
    ~ModelDevice();
    ModelDevice(ModelDevice&&) noexcept;
    ModelDevice& operator=(ModelDevice&&) noexcept;
};
host::Result<ModelDevice> openModelDevice(host::Context& ctx, host::Device device);

class ParsedArgs;
/// The query of --start, --goal (required, world metres), --profile (default adult) and --prefer (default shortest).
host::Result<host::RouteQuery> routeQueryFromArgs(const ParsedArgs& args);

/// The out-of-core build of --max-memory GB (> 0), --tile-bricks N (whole, [0, 4096]) and --temp-dir DIR, when any of
/// them is given (`walkscan model`, `run`, `batch`); nullopt when none is. BadInput naming the option.
host::Result<std::optional<host::OutOfCoreConfig>> outOfCoreFromArgs(const ParsedArgs& args);

/// Whether the walkscan program keeps large freed blocks for the next large allocation (large_pages.cpp); turned off
/// out of core, whose memory budget counts only what the stages hold.
void keepLargeBlocks(bool on) noexcept;

/// Runs the main job (host::runMainJob) on the model device `cfg.model.device` asks for (unless the job reuses a
/// model folder), then prints the model, the walk, the timing table and the report's path; returns the exit code.
/// A failing stage stops the run with its error and keeps what the stages before it wrote.
int runMainJob(host::Context& ctx, const std::string& command, const host::PipelineConfig& cfg, host::MainJob job);

} // namespace cli
