// The host and the shaders agree on the layout of the shared structs (shaders/shared/*.h): a kernel echoes a
// host-written LayoutProbe, from a storage buffer and from push constants, field by field in declaration order.
// If either side moves a field (a vec3, a missing pad, a reordered member), the echoed words come back wrong.
#include "gpu/resources.h"
#include "gpu/sequence.h"
#include "shaders/shared/layout_probe.h"
#include "shaders/shared/prefix_sum.h"

#include "gpu_test.h"

#include <gtest/gtest.h>

#include <bit>
#include <vector>

namespace {

using shaders::LayoutProbe;
using testsupport::GpuTest;

std::uint32_t bits(float f) { return std::bit_cast<std::uint32_t>(f); }
std::uint32_t bits(int i) { return std::bit_cast<std::uint32_t>(i); }

LayoutProbe makeProbe(std::uint32_t seed) {
    LayoutProbe p{};
    p.a_uint = 0xA0000000u + seed;
    p.b_int = -int(seed) - 1;
    p.c_float = 1.5f + float(seed);
    p.pad0 = 0xDEAD0000u + seed;
    p.d_vec4 = {2.25f, -3.5f, 4.75f, float(seed)};
    p.e_uvec2 = {0xE0000001u, 0xE0000002u + seed};
    p.f_vec2 = {-0.125f, 6.0f + float(seed)};
    p.g_ivec4 = {-7, 8, -9, int(seed)};
    p.h_float = 1e-3f * float(seed + 1);
    p.i_uint = 0x11110000u + seed;
    p.j_ivec2 = {-12, 13 + int(seed)};
    return p;
}

/// The words the kernel must write, from the fields (not the bytes), in declaration order.
std::vector<std::uint32_t> expectedWords(const LayoutProbe& p) {
    return {p.a_uint,          bits(p.b_int),     bits(p.c_float),   p.pad0,
            bits(p.d_vec4.x),  bits(p.d_vec4.y),  bits(p.d_vec4.z),  bits(p.d_vec4.w),
            p.e_uvec2.x,       p.e_uvec2.y,       bits(p.f_vec2.x),  bits(p.f_vec2.y),
            bits(p.g_ivec4.x), bits(p.g_ivec4.y), bits(p.g_ivec4.z), bits(p.g_ivec4.w),
            bits(p.h_float),   p.i_uint,          bits(p.j_ivec2.x), bits(p.j_ivec2.y)};
}

TEST(SharedLayout, HostSizesMatchStd430) {
    // The same rules the shared headers assert at compile time, checked here so a failure names the struct.
    EXPECT_EQ(sizeof(LayoutProbe), 80u);
    EXPECT_EQ(alignof(LayoutProbe), 16u);
    EXPECT_EQ(sizeof(shaders::vec4), 16u);
    EXPECT_EQ(sizeof(shaders::vec2), 8u);
    EXPECT_EQ(sizeof(shaders::PrefixSumPush), 16u);
    EXPECT_EQ(std::size_t(shaders::LAYOUT_PROBE_WORDS) * 4, sizeof(LayoutProbe));
}

TEST_F(GpuTest, ShaderReadsHostStructsFieldByField) {
    auto pipeline = gpu::ComputePipeline::create(ctx(), {"layout_probe", 2, sizeof(LayoutProbe), {}});
    ASSERT_TRUE(pipeline) << pipeline.error().message;
    auto input = gpu::Buffer::create(ctx(), sizeof(LayoutProbe), gpu::MemoryUse::DeviceLocal, "probe input");
    auto output =
        gpu::Buffer::create(ctx(), 2 * shaders::LAYOUT_PROBE_WORDS * 4, gpu::MemoryUse::DeviceLocal, "probe output");
    ASSERT_TRUE(input && output);

    const LayoutProbe inBuffer = makeProbe(1);
    const LayoutProbe inPush = makeProbe(2);
    std::vector<std::uint32_t> words(2 * shaders::LAYOUT_PROBE_WORDS, 0);

    gpu::Sequence seq(ctx());
    seq.upload(*input, std::span<const LayoutProbe>(&inBuffer, 1))
        .dispatch(*pipeline, {gpu::BufferRange(*input), gpu::BufferRange(*output)}, inPush, 1, "layout probe")
        .download(*output, std::span<std::uint32_t>(words));
    auto status = seq.run();
    ASSERT_TRUE(status) << status.error().message;

    const auto fromBuffer = expectedWords(inBuffer);
    const auto fromPush = expectedWords(inPush);
    for (std::size_t i = 0; i < shaders::LAYOUT_PROBE_WORDS; ++i) {
        EXPECT_EQ(words[i], fromBuffer[i]) << "storage-buffer word " << i << " differs";
        EXPECT_EQ(words[shaders::LAYOUT_PROBE_WORDS + i], fromPush[i]) << "push-constant word " << i << " differs";
    }
}

} // namespace
