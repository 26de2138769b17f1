#include "gpu/self_check.h"

#include "gpu/kernels/prefix_sum.h"

#include <random>
#include <vector>

namespace gpu {

host::Result<SelfCheck> runSelfCheck(host::Context& hctx, const Context& ctx, const SelfCheckConfig& cfg) {
    if (cfg.values == 0) return host::Error::badInput("self-check: values must be at least 1");
    std::mt19937 rng(cfg.seed);
    std::uniform_int_distribution<std::uint32_t> dist(0, 4096);
    std::vector<std::uint32_t> input(cfg.values);
    for (auto& v : input) v = dist(rng);

    SelfCheck out;
    out.values = cfg.values;

    auto scan = PrefixSum::create(ctx);
    if (!scan) return scan.error().withContext("self-check");
    host::ScopedTimer gpuTimer(hctx, "self-check gpu");
    auto gpuRun = scan->run(input);
    gpuTimer.stop();
    if (!gpuRun) return gpuRun.error().withContext("self-check");

    host::ScopedTimer cpuTimer(hctx, "self-check cpu");
    const std::vector<std::uint32_t> expected = prefixSumReference(input);
    out.cpuSeconds = cpuTimer.stop();

    for (std::size_t i = 0; i < expected.size(); ++i) {
        if (gpuRun->values[i] != expected[i]) {
            if (out.mismatches == 0) out.firstMismatch = i;
            ++out.mismatches;
        }
    }
    out.isMatch = out.mismatches == 0;
    out.gpuKernelSeconds = gpuRun->gpuSeconds;
    out.gpuWallSeconds = gpuRun->wallSeconds;
    out.dispatches = gpuRun->dispatches;
    return out;
}

} // namespace gpu
