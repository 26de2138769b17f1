#pragma once
// The compute self-check: the prefix-sum kernel on the chosen device against its CPU reference, with timings.
// `walkscan demo` runs the quick check to prove the device computes correctly before any pipeline stage relies on it;
// `walkscan info --self-check` runs the full one.

#include "gpu/context.h"

#include "core/context.h"
#include "core/result.h"

#include <cstddef>
#include <cstdint>

namespace gpu {

/// The quick check: 16 blocks of 4096 values, so the block scan, the scan of the block totals and the add all run
/// (the full check's three dispatches), in milliseconds where the full check's transfers and CPU reference take most
/// of a second on lavapipe.
constexpr std::size_t SELF_CHECK_QUICK_VALUES = std::size_t(1) << 16;
/// The full check: 10^7 values, 40 MB each way.
constexpr std::size_t SELF_CHECK_FULL_VALUES = 10'000'000;

struct SelfCheckConfig {
    std::size_t values = SELF_CHECK_QUICK_VALUES; ///< uint32 values scanned, >= 1
    std::uint32_t seed = 1;                       ///< of the pseudo-random input (values in [0, 4096])
};

struct SelfCheck {
    std::size_t values = 0;
    bool isMatch = false; ///< every GPU value equals the CPU reference
    std::size_t mismatches = 0;
    std::size_t firstMismatch = 0; ///< index of the first difference, when !isMatch
    double gpuKernelSeconds = 0;   ///< sum of the dispatch times (timestamps)
    double gpuWallSeconds = 0;     ///< upload + scan + download, host clock
    double cpuSeconds = 0;         ///< the CPU reference, host clock
    std::size_t dispatches = 0;
};

/// Runs the check; records the stages "self-check gpu" and "self-check cpu" in `hctx`. A mismatch is a result
/// with isMatch == false, not an error; errors are Vulkan failures (out of memory, device lost).
host::Result<SelfCheck> runSelfCheck(host::Context& hctx, const Context& ctx, const SelfCheckConfig& cfg = {});

} // namespace gpu
