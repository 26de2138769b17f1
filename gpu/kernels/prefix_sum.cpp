#include "gpu/kernels/prefix_sum.h"

#include "gpu/split.h"
#include "shaders/shared/prefix_sum.h"

#include "core/context.h"

#include <algorithm>

namespace gpu {

namespace {

constexpr std::uint64_t WORD = sizeof(std::uint32_t);

} // namespace

host::Result<PrefixSum> PrefixSum::create(const Context& ctx, const PrefixSumConfig& config) {
    const DeviceLimits& lim = ctx.limits();
    std::uint32_t wg = std::clamp<std::uint32_t>(config.workgroupSize, 1, shaders::PREFIX_SUM_MAX_WORKGROUP);
    wg = std::min({wg, lim.maxWorkGroupInvocations, lim.maxWorkGroupSize[0]});

    PrefixSum k;
    k.m_ctx = &ctx;
    k.m_config = config;
    k.m_workgroup = wg;
    auto blocks = ComputePipeline::create(ctx, {"prefix_sum_blocks", 3, sizeof(shaders::PrefixSumPush), {wg}});
    if (!blocks) return blocks.error();
    auto add = ComputePipeline::create(ctx, {"prefix_sum_add", 2, sizeof(shaders::PrefixSumPush), {wg}});
    if (!add) return add.error();
    k.m_blocks = std::move(blocks).value();
    k.m_add = std::move(add).value();
    return k;
}

std::uint32_t PrefixSum::blockSize() const {
    return m_workgroup * shaders::PREFIX_SUM_ITEMS_PER_THREAD;
}

host::Status PrefixSum::record(Sequence& seq, const Buffer& input, const Buffer& output, std::uint64_t count) const {
    if (count == 0) return host::Ok{};
    if (input.size() < count * WORD || output.size() < count * WORD) {
        return host::Error::runtime("prefix sum of " + std::to_string(count) + " values: buffers '" + input.label() +
                                    "' (" + std::to_string(input.size()) + " bytes) and '" + output.label() + "' (" +
                                    std::to_string(output.size()) + " bytes) must each hold " +
                                    std::to_string(count * WORD) + " bytes");
    }
    if (input.handle() == output.handle())
        return host::Error::runtime("prefix sum: input and output must be different buffers");
    return recordLevel(seq, input, output, count, 0);
}

host::Status PrefixSum::recordLevel(Sequence& seq, const Buffer& input, const Buffer& output, std::uint64_t count,
                                    int level) const {
    const DeviceLimits& lim = m_ctx->limits();
    const std::uint64_t block = blockSize();
    const std::uint64_t blocks = (count + block - 1) / block;
    const std::string tag = "prefix sum level " + std::to_string(level);

    // Chunks of whole blocks whose value range and block-sum range both start at aligned offsets.
    const std::uint64_t granule = block * alignedGranule(lim, WORD, 1);
    const std::uint64_t perBinding = maxItemsPerBinding(lim, WORD, m_config.maxBindingBytes, granule);
    auto chunks = splitRange(count, perBinding, granule);
    if (!chunks) return chunks.error().withContext(tag);

    auto sums = seq.scratch(blocks * WORD, tag + " block sums");
    if (!sums) return sums.error();

    // 1. Block-local scans and block totals.
    for (const Chunk& c : *chunks) {
        const std::uint64_t firstBlock = c.first / block;
        const std::uint64_t chunkBlocks = (c.count + block - 1) / block;
        auto parts = splitDispatch(lim, chunkBlocks, m_config.maxGroupsPerDispatch);
        if (!parts) return parts.error().withContext(tag);
        for (const Chunk& p : *parts) {
            const shaders::PrefixSumPush push{std::uint32_t(c.count), std::uint32_t(p.first), 0, 0};
            seq.dispatch(m_blocks,
                         {BufferRange(input, c.first * WORD, c.count * WORD),
                          BufferRange(output, c.first * WORD, c.count * WORD),
                          BufferRange(**sums, firstBlock * WORD, chunkBlocks * WORD)},
                         push, std::uint32_t(p.count), tag + " blocks");
        }
    }
    if (blocks == 1) return host::Ok{};

    // 2. Scan of the block totals, by the same method one level up.
    auto offsets = seq.scratch(blocks * WORD, tag + " block offsets");
    if (!offsets) return offsets.error();
    WS_TRY(recordLevel(seq, **sums, **offsets, blocks, level + 1));

    // 3. Each block's offset added to its values.
    for (const Chunk& c : *chunks) {
        const std::uint64_t firstBlock = c.first / block;
        const std::uint64_t chunkBlocks = (c.count + block - 1) / block;
        auto parts = splitDispatch(lim, chunkBlocks, m_config.maxGroupsPerDispatch);
        if (!parts) return parts.error().withContext(tag);
        for (const Chunk& p : *parts) {
            const shaders::PrefixSumPush push{std::uint32_t(c.count), std::uint32_t(p.first), 0, 0};
            seq.dispatch(m_add,
                         {BufferRange(output, c.first * WORD, c.count * WORD),
                          BufferRange(**offsets, firstBlock * WORD, chunkBlocks * WORD)},
                         push, std::uint32_t(p.count), tag + " add");
        }
    }
    return host::Ok{};
}

host::Result<PrefixSumRun> PrefixSum::run(std::span<const std::uint32_t> values) const {
    PrefixSumRun out;
    out.values.resize(values.size());
    if (values.empty()) return out;
    const double start = host::nowSeconds();
    auto in = Buffer::create(*m_ctx, values.size_bytes(), MemoryUse::DeviceLocal, "prefix sum input");
    if (!in) return in.error();
    auto result = Buffer::create(*m_ctx, values.size_bytes(), MemoryUse::DeviceLocal, "prefix sum output");
    if (!result) return result.error();

    Sequence seq(*m_ctx);
    seq.upload(*in, values);
    WS_TRY(record(seq, *in, *result, values.size()));
    seq.download(*result, std::span<std::uint32_t>(out.values));
    WS_TRY(seq.run());
    out.wallSeconds = host::nowSeconds() - start;
    out.gpuSeconds = seq.gpuSeconds();
    out.dispatches = seq.timings().size();
    return out;
}

std::vector<std::uint32_t> prefixSumReference(std::span<const std::uint32_t> values) {
    std::vector<std::uint32_t> out(values.size());
    std::uint32_t sum = 0;
    for (std::size_t i = 0; i < values.size(); ++i) {
        out[i] = sum;
        sum += values[i];
    }
    return out;
}

} // namespace gpu
