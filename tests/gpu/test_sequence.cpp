// The record-then-submit sequence: transfers arrive in order, timings come back per dispatch, and work beyond the
// device limits is refused with a reason instead of being truncated.
#include "gpu/resources.h"
#include "gpu/sequence.h"
#include "shaders/shared/prefix_sum.h"

#include "gpu_test.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace {

using testsupport::GpuTest;

TEST_F(GpuTest, UploadFillCopyDownloadRoundTrip) {
    std::vector<std::uint32_t> src(1000);
    std::iota(src.begin(), src.end(), 7u);
    auto a = gpu::Buffer::create(ctx(), 4000, gpu::MemoryUse::DeviceLocal, "a");
    auto b = gpu::Buffer::create(ctx(), 4000, gpu::MemoryUse::DeviceLocal, "b");
    ASSERT_TRUE(a && b);
    std::vector<std::uint32_t> out(1000, 0), filled(10, 0);

    gpu::Sequence seq(ctx());
    seq.fill(*b, 0xFFFFFFFFu)
        .upload(*a, std::span<const std::uint32_t>(src))
        .copy(*a, *b, 2000) // first half of a over b
        .barrier()
        .download(*b, std::span<std::uint32_t>(out))
        .download(*b, std::span<std::uint32_t>(filled), 3960);
    auto status = seq.run();
    ASSERT_TRUE(status) << status.error().message;
    for (std::size_t i = 0; i < 500; ++i) ASSERT_EQ(out[i], src[i]) << i;
    for (std::size_t i = 500; i < 1000; ++i) ASSERT_EQ(out[i], 0xFFFFFFFFu) << i;
    for (std::uint32_t v : filled) EXPECT_EQ(v, 0xFFFFFFFFu);
}

TEST_F(GpuTest, RangeOutsideTheBufferIsRefused) {
    auto a = gpu::Buffer::create(ctx(), 64, gpu::MemoryUse::DeviceLocal, "small");
    ASSERT_TRUE(a);
    std::vector<std::uint32_t> big(100, 1);
    gpu::Sequence seq(ctx());
    seq.upload(*a, std::span<const std::uint32_t>(big));
    auto status = seq.submit();
    ASSERT_FALSE(status);
    EXPECT_NE(status.error().message.find("'small'"), std::string::npos) << status.error().message;
}

TEST_F(GpuTest, DispatchBeyondTheLimitsIsRefusedNotTruncated) {
    auto pipeline = gpu::ComputePipeline::create(ctx(), {"prefix_sum_add", 2, sizeof(shaders::PrefixSumPush), {64}});
    ASSERT_TRUE(pipeline) << pipeline.error().message;
    auto data = gpu::Buffer::create(ctx(), 1024, gpu::MemoryUse::DeviceLocal, "data");
    ASSERT_TRUE(data);
    const shaders::PrefixSumPush push{256, 0, 0, 0};

    gpu::Sequence tooMany(ctx());
    tooMany.dispatch(*pipeline, {gpu::BufferRange(*data), gpu::BufferRange(*data)}, push,
                     ctx().limits().maxWorkGroupCount[0] + 1, "too many groups");
    auto s1 = tooMany.submit();
    ASSERT_FALSE(s1);
    EXPECT_NE(s1.error().message.find("maxComputeWorkGroupCount"), std::string::npos) << s1.error().message;

    gpu::Sequence wrongBindings(ctx());
    wrongBindings.dispatch(*pipeline, {gpu::BufferRange(*data)}, push, 1, "one binding short");
    auto s2 = wrongBindings.submit();
    ASSERT_FALSE(s2);
    EXPECT_NE(s2.error().message.find("one binding short"), std::string::npos) << s2.error().message;

    gpu::Sequence unaligned(ctx());
    unaligned.dispatch(*pipeline, {gpu::BufferRange(*data, 4, 64), gpu::BufferRange(*data)}, push, 1, "unaligned");
    auto s3 = unaligned.submit();
    if (ctx().limits().minStorageBufferOffsetAlignment > 4) {
        ASSERT_FALSE(s3);
        EXPECT_NE(s3.error().message.find("minStorageBufferOffsetAlignment"), std::string::npos);
    } else {
        ASSERT_TRUE(s3);
        ASSERT_TRUE(unaligned.wait());
    }
}

TEST_F(GpuTest, EveryDispatchIsTimed) {
    auto pipeline = gpu::ComputePipeline::create(ctx(), {"prefix_sum_add", 2, sizeof(shaders::PrefixSumPush), {64}});
    ASSERT_TRUE(pipeline);
    auto data = gpu::Buffer::create(ctx(), 1 << 20, gpu::MemoryUse::DeviceLocal, "data");
    auto offsets = gpu::Buffer::create(ctx(), 4096, gpu::MemoryUse::DeviceLocal, "offsets");
    ASSERT_TRUE(data && offsets);
    const std::uint32_t count = (1 << 20) / 4;
    const std::uint32_t groups = count / (64 * shaders::PREFIX_SUM_ITEMS_PER_THREAD); // one block per workgroup
    ASSERT_LE(groups * 4u, 4096u);
    const shaders::PrefixSumPush push{count, 0, 0, 0};
    gpu::Sequence seq(ctx());
    seq.fill(*data, 1).fill(*offsets, 2);
    for (int i = 0; i < 3; ++i) {
        seq.dispatch(*pipeline, {gpu::BufferRange(*data), gpu::BufferRange(*offsets)}, push, groups,
                     "add " + std::to_string(i));
    }
    std::vector<std::uint32_t> out(count);
    seq.download(*data, std::span<std::uint32_t>(out));
    auto status = seq.run();
    ASSERT_TRUE(status) << status.error().message;
    ASSERT_EQ(seq.timings().size(), 3u);
    for (const auto& t : seq.timings()) {
        EXPECT_TRUE(std::isfinite(t.gpuSeconds)) << t.label;
        EXPECT_GE(t.gpuSeconds, 0.0) << t.label;
        EXPECT_LT(t.gpuSeconds, 60.0) << t.label; // a wrapped or unscaled counter would be absurdly large
    }
    EXPECT_EQ(seq.timings()[2].label, "add 2");
    for (std::uint32_t v : out) EXPECT_EQ(v, 1u + 3u * 2u); // three adds of 2, in order, each after the last
}

} // namespace

namespace {

using testsupport::GpuTest;

TEST_F(GpuTest, SequenceRunsAgainAndRecordsAfresh) {
    auto a = gpu::Buffer::create(ctx(), 64, gpu::MemoryUse::DeviceLocal, "a");
    ASSERT_TRUE(a);
    std::vector<std::uint32_t> in(16, 5), out(16, 0);
    gpu::Sequence seq(ctx());
    seq.upload(*a, std::span<const std::uint32_t>(in)).download(*a, std::span<std::uint32_t>(out));
    ASSERT_TRUE(seq.run());
    EXPECT_EQ(out, in);
    // A second run reads the host span again: changed input, changed output.
    std::fill(in.begin(), in.end(), 9u);
    ASSERT_TRUE(seq.run());
    EXPECT_EQ(out, in);
    // After clear() the sequence records new work; the old operations are gone.
    seq.clear();
    seq.fill(*a, 3).download(*a, std::span<std::uint32_t>(out));
    ASSERT_TRUE(seq.run());
    EXPECT_EQ(out, std::vector<std::uint32_t>(16, 3u));
}

} // namespace
