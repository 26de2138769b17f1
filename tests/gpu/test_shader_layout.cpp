// The host and the shaders agree on the layout of the shared structs (shaders/shared/*.h), two ways:
//   - every kernel's push-constant struct, as glslang laid it out in the embedded SPIR-V (member names, Offset
//     decorations, member sizes), equals the C++ struct field by field (offsetof, sizeof);
//   - a kernel echoes a host-written LayoutProbe, from a storage buffer and from push constants, field by field in
//     declaration order, so the std430 rules the headers rely on hold on the device too.
// If either side moves a field (a vec3, a missing pad, a reordered member), one of them fails and names the field.
#include "gpu/resources.h"
#include "gpu/sequence.h"
#include "shaders/embedded.h"
#include "shaders/shared/layout_probe.h"
#include "shaders/shared/prefix_sum.h"
#include "shaders/shared/voxel_model.h"

#include "gpu_test.h"

#include <gtest/gtest.h>

#include <bit>
#include <cstddef>
#include <map>
#include <ostream>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace {

using shaders::LayoutProbe;
using testsupport::GpuTest;

std::uint32_t bits(float f) {
    return std::bit_cast<std::uint32_t>(f);
}
std::uint32_t bits(int i) {
    return std::bit_cast<std::uint32_t>(i);
}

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

/// One member of a struct: name, byte offset, byte size.
struct Field {
    std::string name;
    std::uint32_t offset = 0, size = 0;
    bool operator==(const Field&) const = default;
};
std::ostream& operator<<(std::ostream& os, const Field& f) {
    return os << f.name << " @" << f.offset << " (" << f.size << " bytes)";
}

/// A struct as a shader sees it: its OpName and its members in declaration order.
struct StructLayout {
    std::string name;
    std::vector<Field> fields;
};

/// The struct inside a kernel's push-constant block (`uniform Push { SomeStruct pc; }`), read from the SPIR-V:
/// OpVariable (PushConstant) → OpTypePointer → block → its one member's OpTypeStruct, with OpName, OpMemberName,
/// OpMemberDecorate Offset and the member types' sizes (32-bit scalars and vectors of them, as types.h allows).
/// Empty name when the kernel has no such block; a failed expectation names what could not be read.
StructLayout pushStructOf(std::span<const std::uint32_t> spv) {
    constexpr std::uint32_t OP_NAME = 5, OP_MEMBER_NAME = 6, OP_TYPE_INT = 21, OP_TYPE_FLOAT = 22, OP_TYPE_VECTOR = 23,
                            OP_TYPE_STRUCT = 30, OP_TYPE_POINTER = 32, OP_VARIABLE = 59, OP_MEMBER_DECORATE = 72,
                            DECORATION_OFFSET = 35, STORAGE_PUSH_CONSTANT = 9;
    std::map<std::uint32_t, std::string> names;
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::string> memberNames;
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> memberOffsets;
    std::map<std::uint32_t, std::vector<std::uint32_t>> structs; // id → member type ids
    std::map<std::uint32_t, std::uint32_t> pointee, scalarBytes;
    std::map<std::uint32_t, std::pair<std::uint32_t, std::uint32_t>> vectors; // id → (component type, count)
    std::uint32_t pushPointer = 0;
    auto text = [](std::span<const std::uint32_t> w) {
        std::string out;
        for (std::uint32_t word : w)
            for (int b = 0; b < 4; ++b) {
                const char c = char((word >> (8 * b)) & 0xFFu);
                if (c == 0) return out;
                out += c;
            }
        return out;
    };
    EXPECT_GE(spv.size(), 5u);
    EXPECT_EQ(spv.empty() ? 0u : spv[0], 0x07230203u) << "not SPIR-V";
    for (std::size_t i = 5; i < spv.size();) {
        const std::uint32_t op = spv[i] & 0xFFFFu, count = spv[i] >> 16;
        if (count == 0 || i + count > spv.size()) {
            ADD_FAILURE() << "malformed SPIR-V instruction at word " << i;
            break;
        }
        const auto w = spv.subspan(i + 1, count - 1);
        switch (op) {
        case OP_NAME:
            names[w[0]] = text(w.subspan(1));
            break;
        case OP_MEMBER_NAME:
            memberNames[{w[0], w[1]}] = text(w.subspan(2));
            break;
        case OP_MEMBER_DECORATE:
            if (w[2] == DECORATION_OFFSET) memberOffsets[{w[0], w[1]}] = w[3];
            break;
        case OP_TYPE_INT:
        case OP_TYPE_FLOAT:
            scalarBytes[w[0]] = w[1] / 8;
            break;
        case OP_TYPE_VECTOR:
            vectors[w[0]] = {w[1], w[2]};
            break;
        case OP_TYPE_STRUCT:
            structs[w[0]].assign(w.begin() + 1, w.end());
            break;
        case OP_TYPE_POINTER:
            pointee[w[0]] = w[2];
            break;
        case OP_VARIABLE:
            if (w[2] == STORAGE_PUSH_CONSTANT) pushPointer = w[0];
            break;
        default:
            break;
        }
        i += count;
    }
    StructLayout out;
    if (pushPointer == 0 || !pointee.count(pushPointer)) return out;
    const auto block = structs.find(pointee[pushPointer]);
    if (block == structs.end() || block->second.size() != 1) {
        ADD_FAILURE() << "the push-constant block is not one shared struct";
        return out;
    }
    const std::uint32_t type = block->second[0];
    if (!structs.count(type)) {
        ADD_FAILURE() << "the push-constant block's member is not a struct";
        return out;
    }
    auto bytes = [&](std::uint32_t t) -> std::uint32_t {
        if (scalarBytes.count(t)) return scalarBytes[t];
        if (vectors.count(t)) return scalarBytes[vectors[t].first] * vectors[t].second;
        ADD_FAILURE() << "member type %" << t << " is not a scalar or vector (types.h allows only those)";
        return 0;
    };
    out.name = names[type];
    const auto& members = structs[type];
    for (std::uint32_t m = 0; m < members.size(); ++m)
        out.fields.push_back({memberNames[{type, m}], memberOffsets[{type, m}], bytes(members[m])});
    return out;
}

#define WS_FIELD(T, f)                                                                                                 \
    Field {                                                                                                            \
#f, std::uint32_t(offsetof(T, f)), std::uint32_t(sizeof(T::f))                                                 \
    }

/// Every push-constant struct as the C++ compiler lays it out, every field, in declaration order.
const std::map<std::string, std::vector<Field>>& hostPushStructs() {
    using namespace shaders;
    static const std::map<std::string, std::vector<Field>> structs{
        {"PrefixSumPush",
         {WS_FIELD(PrefixSumPush, count), WS_FIELD(PrefixSumPush, first_block), WS_FIELD(PrefixSumPush, pad0),
          WS_FIELD(PrefixSumPush, pad1)}},
        {"VoxelDownsamplePush",
         {WS_FIELD(VoxelDownsamplePush, voxel_count), WS_FIELD(VoxelDownsamplePush, first_group),
          WS_FIELD(VoxelDownsamplePush, voxel_size), WS_FIELD(VoxelDownsamplePush, pad0)}},
        {"VoxelNormalsPush",
         {WS_FIELD(VoxelNormalsPush, voxel_count), WS_FIELD(VoxelNormalsPush, first_group),
          WS_FIELD(VoxelNormalsPush, offset_count), WS_FIELD(VoxelNormalsPush, inner_count),
          WS_FIELD(VoxelNormalsPush, min_neighbours), WS_FIELD(VoxelNormalsPush, min_spread),
          WS_FIELD(VoxelNormalsPush, tau), WS_FIELD(VoxelNormalsPush, scanner_count),
          WS_FIELD(VoxelNormalsPush, first_voxel), WS_FIELD(VoxelNormalsPush, own_voxel),
          WS_FIELD(VoxelNormalsPush, own_brick), WS_FIELD(VoxelNormalsPush, window_voxel),
          WS_FIELD(VoxelNormalsPush, window_brick), WS_FIELD(VoxelNormalsPush, distance_weight),
          WS_FIELD(VoxelNormalsPush, fill_undefined), WS_FIELD(VoxelNormalsPush, wide_count)}},
        {"VoxelClassifyPush",
         {WS_FIELD(VoxelClassifyPush, voxel_count), WS_FIELD(VoxelClassifyPush, first_group),
          WS_FIELD(VoxelClassifyPush, cos_max_slope), WS_FIELD(VoxelClassifyPush, pad0)}},
        {"LayoutProbe",
         {WS_FIELD(LayoutProbe, a_uint), WS_FIELD(LayoutProbe, b_int), WS_FIELD(LayoutProbe, c_float),
          WS_FIELD(LayoutProbe, pad0), WS_FIELD(LayoutProbe, d_vec4), WS_FIELD(LayoutProbe, e_uvec2),
          WS_FIELD(LayoutProbe, f_vec2), WS_FIELD(LayoutProbe, g_ivec4), WS_FIELD(LayoutProbe, h_float),
          WS_FIELD(LayoutProbe, i_uint), WS_FIELD(LayoutProbe, j_ivec2)}},
    };
    return structs;
}

/// sizeof of each host struct, to check that the field tables above miss no trailing field.
const std::map<std::string, std::size_t> HOST_SIZES{{"PrefixSumPush", sizeof(shaders::PrefixSumPush)},
                                                    {"VoxelDownsamplePush", sizeof(shaders::VoxelDownsamplePush)},
                                                    {"VoxelNormalsPush", sizeof(shaders::VoxelNormalsPush)},
                                                    {"VoxelClassifyPush", sizeof(shaders::VoxelClassifyPush)},
                                                    {"LayoutProbe", sizeof(shaders::LayoutProbe)}};

TEST(SharedLayout, HostFieldTablesCoverWholeStructs) {
    for (const auto& [name, fields] : hostPushStructs()) {
        ASSERT_FALSE(fields.empty()) << name;
        std::uint32_t end = 0;
        for (const Field& f : fields) {
            EXPECT_GE(f.offset, end) << name << "::" << f.name << " overlaps the field before it";
            end = f.offset + f.size;
        }
        EXPECT_EQ(end, HOST_SIZES.at(name)) << name << ": the table misses a field, or the struct has tail padding";
    }
}

TEST(SharedLayout, EveryKernelsPushConstantsMatchTheHostStructFieldByField) {
    // Which kernel uses which struct: a new kernel must be added here, or this test fails on it below.
    const std::map<std::string, std::string> kernels{{"layout_probe", "LayoutProbe"},
                                                     {"prefix_sum_add", "PrefixSumPush"},
                                                     {"prefix_sum_blocks", "PrefixSumPush"},
                                                     {"voxel_classify", "VoxelClassifyPush"},
                                                     {"voxel_downsample", "VoxelDownsamplePush"},
                                                     {"voxel_orient", "VoxelNormalsPush"},
                                                     {"voxel_pca", "VoxelNormalsPush"}};
    for (std::string_view kernel : shaders::embeddedNames()) {
        SCOPED_TRACE(std::string(kernel) + ".comp");
        const auto expected = kernels.find(std::string(kernel));
        ASSERT_NE(expected, kernels.end()) << "kernel without a push-constant layout check; add it to this table";
        const StructLayout glsl = pushStructOf(shaders::findSpirv(kernel));
        ASSERT_EQ(glsl.name, expected->second) << "the push-constant block holds another struct";
        const auto& host = hostPushStructs().at(glsl.name);
        ASSERT_EQ(glsl.fields.size(), host.size()) << glsl.name << ": GLSL and C++ have different member counts";
        for (std::size_t i = 0; i < host.size(); ++i)
            EXPECT_EQ(glsl.fields[i], host[i]) << glsl.name << " member " << i << ": GLSL differs from C++";
    }
    EXPECT_EQ(shaders::embeddedNames().size(), kernels.size()) << "a kernel in this table is no longer embedded";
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
