// bench_gpu: the prefix-sum kernel on the chosen Vulkan device against the CPU reference, in the same run.
//   build/bin/bench_gpu [--values N] [--reps R] [--device auto|gpu|cpu|NAME]
// Prints the median of R repetitions (after one warm-up that pays lavapipe's first-dispatch JIT) for:
//   cpu        the serial CPU reference
//   gpu kernel the dispatches alone, from timestamps (data resident on the device)
//   gpu resident the whole resident sequence as seen by the host (submit to fence)
//   gpu total  upload + scan + download of fresh host data, host clock
// and each GPU figure's ratio to the CPU (> 1 means the GPU path is slower).
#include "cli.h"

#include "gpu/kernels/prefix_sum.h"

#include "core/context.h"

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace {

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

} // namespace

int main(int argc, char** argv) {
    static const cli::CommandSpec SPEC{
        "bench_gpu",
        "[--values N] [--reps R] [--device auto|gpu|cpu|NAME]",
        "Prefix sum on the Vulkan device vs the CPU reference.",
        "",
        {{"values", "N", "uint32 values to scan (default 10000000)"},
         {"reps", "R", "timed repetitions after one warm-up (default 5)"},
         {"device", "auto|gpu|cpu|NAME", "force a device (default: WALKSCAN_DEVICE, auto)"}},
        0,
        0};
    std::vector<std::string> args(argv + 1, argv + argc);
    int code = cli::EXIT_OK;
    auto parsed = cli::parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    auto valuesArg = parsed->number("values", 1e7);
    auto repsArg = parsed->number("reps", 5);
    if (!valuesArg || !repsArg) return cli::fail("bench_gpu", !valuesArg ? valuesArg.error() : repsArg.error());
    if (*valuesArg < 1 || *valuesArg > 5e8 || *repsArg < 1 || *repsArg > 1000)
        return cli::fail("bench_gpu", host::Error::badInput("--values must be in [1, 5e8] and --reps in [1, 1000]"));
    const auto n = std::size_t(*valuesArg);
    const int reps = int(*repsArg);

    gpu::ContextOptions opt;
    opt.device = parsed->get("device");
    auto ctx = gpu::Context::create(opt);
    if (!ctx) return cli::fail("bench_gpu", ctx.error());
    const gpu::Context& c = **ctx;

    std::mt19937 rng(7);
    std::uniform_int_distribution<std::uint32_t> dist(0, 4096);
    std::vector<std::uint32_t> values(n);
    for (auto& v : values) v = dist(rng);

    const double t0 = host::nowSeconds();
    auto scan = gpu::PrefixSum::create(c);
    if (!scan) return cli::fail("bench_gpu", scan.error());
    const double pipelineSeconds = host::nowSeconds() - t0;

    auto in = gpu::Buffer::create(c, n * 4, gpu::MemoryUse::DeviceLocal, "bench input");
    auto out = gpu::Buffer::create(c, n * 4, gpu::MemoryUse::DeviceLocal, "bench output");
    if (!in || !out) return cli::fail("bench_gpu", !in ? in.error() : out.error());
    {
        gpu::Sequence up(c);
        up.upload(*in, std::span<const std::uint32_t>(values));
        if (auto s = up.run(); !s) return cli::fail("bench_gpu", s.error());
    }

    std::vector<double> cpu, kernel, resident, total;
    std::vector<std::uint32_t> expected;
    std::size_t dispatches = 0;
    std::vector<gpu::DispatchTiming> lastTimings;
    bool isMatch = true;
    for (int r = 0; r <= reps; ++r) { // r == 0 is the warm-up
        double s = host::nowSeconds();
        expected = gpu::prefixSumReference(values);
        const double cpuSeconds = host::nowSeconds() - s;

        gpu::Sequence seq(c);
        if (auto st = scan->record(seq, *in, *out, n); !st) return cli::fail("bench_gpu", st.error());
        s = host::nowSeconds();
        if (auto st = seq.run(); !st) return cli::fail("bench_gpu", st.error());
        const double residentSeconds = host::nowSeconds() - s;
        dispatches = seq.timings().size();
        lastTimings = seq.timings();

        auto full = scan->run(values);
        if (!full) return cli::fail("bench_gpu", full.error());
        isMatch = isMatch && full->values == expected;
        if (r == 0) continue;
        cpu.push_back(cpuSeconds);
        kernel.push_back(seq.gpuSeconds());
        resident.push_back(residentSeconds);
        total.push_back(full->wallSeconds);
    }

    const double cpuMed = median(cpu);
    std::printf("bench_gpu: exclusive prefix sum of %zu uint32 values, median of %d runs after 1 warm-up\n", n, reps);
    std::printf("device: %s (%s), %u hardware threads on the host\n", c.chosen().name.c_str(),
                gpu::deviceTypeName(c.chosen().type), std::thread::hardware_concurrency());
    std::printf("pipeline creation (JIT): %.4f s; %zu dispatches per scan, workgroup %u\n", pipelineSeconds, dispatches,
                scan->workgroupSize());
    auto row = [&](const char* name, double sec) {
        std::printf("  %-13s %9.4f s  %7.1f M values/s  ratio to cpu %6.2f\n", name, sec, double(n) / sec * 1e-6,
                    sec / cpuMed);
    };
    row("cpu", cpuMed);
    row("gpu kernel", median(kernel));
    row("gpu resident", median(resident));
    row("gpu total", median(total));
    std::printf("per dispatch (last run):");
    for (const auto& t : lastTimings) std::printf(" %s %.4f s;", t.label.c_str(), t.gpuSeconds);
    std::printf("\n");
    std::printf("result: %s\n", isMatch ? "GPU equals the CPU reference in every run" : "MISMATCH");
    return isMatch ? cli::EXIT_OK : cli::EXIT_RUNTIME;
}
