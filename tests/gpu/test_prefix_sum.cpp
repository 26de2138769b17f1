// The example kernel end to end: the GPU prefix sum equals the CPU reference exactly (integer arithmetic modulo
// 2^32, so no tolerance), on 10^7 values and on the chunked and split-dispatch paths.
#include "gpu/kernels/prefix_sum.h"

#include "gpu_test.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace {

using testsupport::GpuTest;

std::vector<std::uint32_t> randomValues(std::size_t n, std::uint32_t seed, std::uint32_t maxValue) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<std::uint32_t> dist(0, maxValue);
    std::vector<std::uint32_t> v(n);
    for (auto& x : v) x = dist(rng);
    return v;
}

/// Index of the first difference, or -1.
long long firstMismatch(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b) {
    if (a.size() != b.size()) return 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        if (a[i] != b[i]) return (long long)i;
    }
    return -1;
}

TEST(PrefixSumReference, IsExclusiveAndWraps) {
    const std::vector<std::uint32_t> v{3, 1, 4, 0xFFFFFFFFu, 5};
    const auto s = gpu::prefixSumReference(v);
    EXPECT_EQ(s, (std::vector<std::uint32_t>{0, 3, 4, 8, 7}));
}

TEST_F(GpuTest, PrefixSumOfTenMillionValuesMatchesTheCpu) {
    auto scan = gpu::PrefixSum::create(ctx());
    ASSERT_TRUE(scan) << scan.error().message;
    // Values up to 2^12: the running sum wraps past 2^32 about five times, which both sides must do identically.
    const auto values = randomValues(10'000'000, 1, 1u << 12);
    auto run = scan->run(values);
    ASSERT_TRUE(run) << run.error().message;
    const auto expected = gpu::prefixSumReference(values);
    const long long bad = firstMismatch(run->values, expected);
    ASSERT_EQ(bad, -1) << "GPU " << run->values[std::size_t(std::max(bad, 0LL))] << " vs CPU "
                       << expected[std::size_t(std::max(bad, 0LL))];
    EXPECT_GT(run->dispatches, 0u);
}

TEST_F(GpuTest, PrefixSumSplitsBindingsAndDispatches) {
    // A 16 KiB binding limit and 3 workgroups per dispatch: the same answer through many chunks and parts.
    gpu::PrefixSumConfig cfg;
    cfg.workgroupSize = 64;
    cfg.maxBindingBytes = 16 * 1024;
    cfg.maxGroupsPerDispatch = 3;
    auto scan = gpu::PrefixSum::create(ctx(), cfg);
    ASSERT_TRUE(scan) << scan.error().message;
    for (std::size_t n :
         {std::size_t(1), std::size_t(255), std::size_t(256), std::size_t(4097), std::size_t(300'001)}) {
        const auto values = randomValues(n, std::uint32_t(n), 0xFFFFFFFFu);
        auto run = scan->run(values);
        ASSERT_TRUE(run) << n << ": " << run.error().message;
        EXPECT_EQ(firstMismatch(run->values, gpu::prefixSumReference(values)), -1) << "n = " << n;
        if (n == 300'001) {
            // 300001 values in 16 KiB bindings need 74 chunks; each must have been dispatched, none skipped.
            EXPECT_GT(run->dispatches, 2u * 74u) << "the split path was not taken";
        }
    }
}

TEST_F(GpuTest, PrefixSumOfNothingIsNothing) {
    auto scan = gpu::PrefixSum::create(ctx());
    ASSERT_TRUE(scan);
    auto run = scan->run({});
    ASSERT_TRUE(run);
    EXPECT_TRUE(run->values.empty());
}

TEST_F(GpuTest, PrefixSumRefusesTooSmallBuffers) {
    auto scan = gpu::PrefixSum::create(ctx());
    ASSERT_TRUE(scan);
    auto in = gpu::Buffer::create(ctx(), 400, gpu::MemoryUse::DeviceLocal, "in");
    auto out = gpu::Buffer::create(ctx(), 40, gpu::MemoryUse::DeviceLocal, "out");
    ASSERT_TRUE(in && out);
    gpu::Sequence seq(ctx());
    auto status = scan->record(seq, *in, *out, 100);
    ASSERT_FALSE(status);
    EXPECT_NE(status.error().message.find("'out'"), std::string::npos) << status.error().message;
}

} // namespace
