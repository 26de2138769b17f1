#include "gpu/sequence.h"

#include <cmath>
#include <limits>

namespace gpu {

namespace {

constexpr VkDeviceSize STAGING_ALIGN = 16;

VkDeviceSize alignUp(VkDeviceSize v, VkDeviceSize a) {
    return (v + a - 1) / a * a;
}

/// Every compute or transfer write before it is visible to every compute or transfer access after it.
void fullBarrier(VkCommandBuffer cmd) {
    VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                       VK_ACCESS_TRANSFER_WRITE_BIT;
    const VkPipelineStageFlags stages = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
    vkCmdPipelineBarrier(cmd, stages, stages, 0, 1, &mb, 0, nullptr, 0, nullptr);
}

} // namespace

Sequence::~Sequence() {
    if (m_isPending && m_fence) {
        VkFence f = m_fence.get();
        vkWaitForFences(m_ctx->device(), 1, &f, VK_TRUE, std::numeric_limits<std::uint64_t>::max());
    }
}

void Sequence::fail(host::Error error) {
    if (!m_error) m_error = std::move(error);
}

bool Sequence::checkRange(const Buffer& b, VkDeviceSize offset, VkDeviceSize bytes, const std::string& what) {
    if (b.handle() == VK_NULL_HANDLE) {
        fail(host::Error::runtime(what + ": the buffer is empty (moved from or never created)"));
        return false;
    }
    if (bytes == 0 || offset > b.size() || bytes > b.size() - offset) {
        fail(host::Error::runtime(what + ": bytes [" + std::to_string(offset) + ", " + std::to_string(offset + bytes) +
                                  ") are outside buffer '" + b.label() + "' of " + std::to_string(b.size()) +
                                  " bytes (or empty)"));
        return false;
    }
    return true;
}

Sequence& Sequence::upload(Buffer& dst, std::span<const std::byte> bytes, VkDeviceSize dstOffset) {
    if (m_error) return *this;
    if (bytes.empty()) return *this;
    if (!checkRange(dst, dstOffset, bytes.size(), "upload to '" + dst.label() + "'")) return *this;
    Op op{OpKind::Upload};
    op.dst = &dst;
    op.dstOffset = dstOffset;
    op.bytes = bytes.size();
    op.hostIn = bytes;
    m_ops.push_back(std::move(op));
    return *this;
}

Sequence& Sequence::download(const Buffer& src, std::span<std::byte> out, VkDeviceSize srcOffset) {
    if (m_error) return *this;
    if (out.empty()) return *this;
    if (!checkRange(src, srcOffset, out.size(), "download from '" + src.label() + "'")) return *this;
    Op op{OpKind::Download};
    op.src = &src;
    op.srcOffset = srcOffset;
    op.bytes = out.size();
    op.hostOut = out;
    m_ops.push_back(std::move(op));
    return *this;
}

Sequence& Sequence::fill(Buffer& dst, std::uint32_t value, VkDeviceSize offset, VkDeviceSize size) {
    if (m_error) return *this;
    const VkDeviceSize bytes = size == VK_WHOLE_SIZE ? (offset < dst.size() ? dst.size() - offset : 0) : size;
    const std::string what = "fill of '" + dst.label() + "'";
    if (!checkRange(dst, offset, bytes, what)) return *this;
    if (offset % 4 || bytes % 4) {
        fail(host::Error::runtime(what + ": offset and size must be multiples of 4 bytes"));
        return *this;
    }
    Op op{OpKind::Fill};
    op.dst = &dst;
    op.dstOffset = offset;
    op.bytes = bytes;
    op.value = value;
    m_ops.push_back(std::move(op));
    return *this;
}

Sequence& Sequence::copy(const Buffer& src, Buffer& dst, VkDeviceSize bytes, VkDeviceSize srcOffset,
                         VkDeviceSize dstOffset) {
    if (m_error) return *this;
    const std::string what = "copy '" + src.label() + "' to '" + dst.label() + "'";
    if (!checkRange(src, srcOffset, bytes, what) || !checkRange(dst, dstOffset, bytes, what)) return *this;
    Op op{OpKind::Copy};
    op.src = &src;
    op.dst = &dst;
    op.srcOffset = srcOffset;
    op.dstOffset = dstOffset;
    op.bytes = bytes;
    m_ops.push_back(std::move(op));
    return *this;
}

Sequence& Sequence::dispatch(const ComputePipeline& pipeline, std::initializer_list<BufferRange> bindings,
                             std::span<const std::byte> push, std::array<std::uint32_t, 3> groups, std::string label) {
    return dispatch(pipeline, std::span<const BufferRange>(bindings.begin(), bindings.size()), push, groups,
                    std::move(label));
}

Sequence& Sequence::dispatch(const ComputePipeline& pipeline, std::span<const BufferRange> bindings,
                             std::span<const std::byte> push, std::array<std::uint32_t, 3> groups, std::string label) {
    if (m_error) return *this;
    const std::string what = "dispatch '" + label + "' of kernel '" + pipeline.name() + "'";
    const DeviceLimits& lim = m_ctx->limits();
    if (pipeline.pipeline() == VK_NULL_HANDLE) {
        fail(host::Error::runtime(what + ": the pipeline is empty"));
        return *this;
    }
    if (bindings.size() != pipeline.storageBuffers()) {
        fail(host::Error::runtime(what + ": " + std::to_string(bindings.size()) + " bindings given, the kernel has " +
                                  std::to_string(pipeline.storageBuffers())));
        return *this;
    }
    if (push.size() != pipeline.pushConstantBytes()) {
        fail(host::Error::runtime(what + ": " + std::to_string(push.size()) +
                                  " push-constant bytes given, the kernel "
                                  "takes " +
                                  std::to_string(pipeline.pushConstantBytes())));
        return *this;
    }
    for (int d = 0; d < 3; ++d) {
        if (groups[d] > lim.maxWorkGroupCount[d]) {
            fail(host::Error::runtime(what + ": " + std::to_string(groups[d]) + " workgroups in dimension " +
                                      std::to_string(d) + " exceed maxComputeWorkGroupCount " +
                                      std::to_string(lim.maxWorkGroupCount[d]) + "; split it (gpu/split.h)"));
            return *this;
        }
    }
    for (std::size_t i = 0; i < bindings.size(); ++i) {
        const BufferRange& r = bindings[i];
        const std::string where = what + ", binding " + std::to_string(i);
        if (!r.buffer) {
            fail(host::Error::runtime(where + ": no buffer"));
            return *this;
        }
        if (!checkRange(*r.buffer, r.offset, r.bytes(), where)) return *this;
        if (r.bytes() > lim.maxStorageBufferRange) {
            fail(host::Error::runtime(where + ": " + std::to_string(r.bytes()) + " bytes of '" + r.buffer->label() +
                                      "' exceed maxStorageBufferRange " + std::to_string(lim.maxStorageBufferRange) +
                                      "; split it (gpu/split.h)"));
            return *this;
        }
        if (lim.minStorageBufferOffsetAlignment && r.offset % lim.minStorageBufferOffsetAlignment) {
            fail(host::Error::runtime(where + ": offset " + std::to_string(r.offset) +
                                      " is not a multiple of minStorageBufferOffsetAlignment " +
                                      std::to_string(lim.minStorageBufferOffsetAlignment)));
            return *this;
        }
    }
    if (groups[0] == 0 || groups[1] == 0 || groups[2] == 0) return *this;
    Op op{OpKind::Dispatch};
    op.pipeline = &pipeline;
    op.bindings.assign(bindings.begin(), bindings.end());
    op.push.assign(push.begin(), push.end());
    op.groups = groups;
    op.label = std::move(label);
    m_ops.push_back(std::move(op));
    return *this;
}

Sequence& Sequence::barrier() {
    if (!m_error) m_ops.push_back(Op{OpKind::Barrier});
    return *this;
}

host::Result<Buffer*> Sequence::scratch(VkDeviceSize bytes, std::string label) {
    auto b = Buffer::create(*m_ctx, bytes, MemoryUse::DeviceLocal, std::move(label));
    if (!b) return b.error();
    m_scratch.push_back(std::move(b).value());
    return &m_scratch.back();
}

std::size_t Sequence::dispatchCount() const {
    std::size_t n = 0;
    for (const Op& op : m_ops) n += op.kind == OpKind::Dispatch;
    return n;
}

host::Status Sequence::build() {
    // 1. Staging: one upload and one readback buffer for all transfers, filled from the host spans now.
    std::uint32_t sets = 0, descriptors = 0;
    WS_TRY(buildStaging(sets, descriptors));
    // 2. Descriptor sets, exactly as many as the dispatches need; timestamps around each dispatch.
    auto setHandles = buildDescriptorSets(sets, descriptors);
    if (!setHandles) return setHandles.error();
    // 3. The command buffer: the operations in order, a barrier between consecutive ones.
    return recordCommands(*setHandles);
}

host::Status Sequence::buildStaging(std::uint32_t& sets, std::uint32_t& descriptors) {
    const Context& ctx = *m_ctx;
    VkDeviceSize upBytes = 0, downBytes = 0;
    for (Op& op : m_ops) {
        if (op.kind == OpKind::Upload) {
            op.stagingOffset = upBytes;
            upBytes = alignUp(upBytes + op.bytes, STAGING_ALIGN);
        } else if (op.kind == OpKind::Download) {
            op.stagingOffset = downBytes;
            downBytes = alignUp(downBytes + op.bytes, STAGING_ALIGN);
        } else if (op.kind == OpKind::Dispatch) {
            ++sets;
            descriptors += std::uint32_t(op.bindings.size());
        }
    }
    m_uploadStaging = Buffer();
    m_downloadStaging = Buffer();
    if (upBytes) {
        auto b = Buffer::create(ctx, upBytes, MemoryUse::Upload, "sequence upload staging");
        if (!b) return b.error();
        m_uploadStaging = std::move(b).value();
        for (const Op& op : m_ops) {
            if (op.kind == OpKind::Upload)
                std::memcpy(m_uploadStaging.mapped() + op.stagingOffset, op.hostIn.data(), op.bytes);
        }
        m_uploadStaging.flush();
    }
    if (downBytes) {
        auto b = Buffer::create(ctx, downBytes, MemoryUse::Readback, "sequence download staging");
        if (!b) return b.error();
        m_downloadStaging = std::move(b).value();
    }
    return host::Ok{};
}

host::Result<std::vector<VkDescriptorSet>> Sequence::buildDescriptorSets(std::uint32_t sets,
                                                                         std::uint32_t descriptors) {
    const Context& ctx = *m_ctx;
    m_descriptors = DescriptorPool();
    std::vector<VkDescriptorSet> setHandles(sets, VK_NULL_HANDLE);
    if (sets) {
        auto pool = createDescriptorPool(ctx, sets, descriptors);
        if (!pool) return pool.error();
        m_descriptors = std::move(pool).value();
        std::size_t s = 0;
        std::vector<VkDescriptorBufferInfo> infos;
        std::vector<VkWriteDescriptorSet> writes;
        for (const Op& op : m_ops) {
            if (op.kind != OpKind::Dispatch) continue;
            VkDescriptorSetLayout layout = op.pipeline->setLayout();
            VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
            ai.descriptorPool = m_descriptors.get();
            ai.descriptorSetCount = 1;
            ai.pSetLayouts = &layout;
            if (VkResult r = vkAllocateDescriptorSets(ctx.device(), &ai, &setHandles[s]); r != VK_SUCCESS)
                return vulkanError("descriptor set for dispatch '" + op.label + "'", "vkAllocateDescriptorSets", r);
            infos.clear();
            writes.clear();
            infos.reserve(op.bindings.size());
            for (std::uint32_t b = 0; b < op.bindings.size(); ++b) {
                const BufferRange& br = op.bindings[b];
                infos.push_back({br.buffer->handle(), br.offset, br.bytes()});
                VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
                w.dstSet = setHandles[s];
                w.dstBinding = b;
                w.descriptorCount = 1;
                w.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
                w.pBufferInfo = &infos.back();
                writes.push_back(w);
            }
            vkUpdateDescriptorSets(ctx.device(), std::uint32_t(writes.size()), writes.data(), 0, nullptr);
            ++s;
        }
    }
    const bool hasTimestamps = ctx.limits().timestampValidBits > 0;
    m_queryCount = hasTimestamps ? 2 * sets : 0;
    m_queries = QueryPool();
    if (m_queryCount) {
        auto q = createTimestampPool(ctx, m_queryCount);
        if (!q) return q.error();
        m_queries = std::move(q).value();
    }
    return setHandles;
}

host::Status Sequence::recordCommands(const std::vector<VkDescriptorSet>& setHandles) {
    const Context& ctx = *m_ctx;
    if (!m_pool) {
        auto pool = createCommandPool(ctx);
        if (!pool) return pool.error();
        m_pool = std::move(pool).value();
        auto cmd = CommandBuffer::allocate(ctx, m_pool);
        if (!cmd) return cmd.error();
        m_cmd = std::move(cmd).value();
        auto fence = createFence(ctx);
        if (!fence) return fence.error();
        m_fence = std::move(fence).value();
    }
    VkCommandBuffer cmd = m_cmd.get();
    vkResetCommandBuffer(cmd, 0);
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    if (VkResult r = vkBeginCommandBuffer(cmd, &bi); r != VK_SUCCESS)
        return vulkanError("sequence", "vkBeginCommandBuffer", r);
    if (m_queryCount) vkCmdResetQueryPool(cmd, m_queries.get(), 0, m_queryCount);

    std::size_t set = 0;
    std::uint32_t query = 0;
    bool isFirst = true;
    for (const Op& op : m_ops) {
        if (op.kind == OpKind::Barrier) continue; // every operation is already fenced off from the previous one
        if (!isFirst) fullBarrier(cmd);
        isFirst = false;
        switch (op.kind) {
        case OpKind::Upload: {
            VkBufferCopy c{op.stagingOffset, op.dstOffset, op.bytes};
            vkCmdCopyBuffer(cmd, m_uploadStaging.handle(), op.dst->handle(), 1, &c);
            break;
        }
        case OpKind::Download: {
            VkBufferCopy c{op.srcOffset, op.stagingOffset, op.bytes};
            vkCmdCopyBuffer(cmd, op.src->handle(), m_downloadStaging.handle(), 1, &c);
            break;
        }
        case OpKind::Fill:
            vkCmdFillBuffer(cmd, op.dst->handle(), op.dstOffset, op.bytes, op.value);
            break;
        case OpKind::Copy: {
            VkBufferCopy c{op.srcOffset, op.dstOffset, op.bytes};
            vkCmdCopyBuffer(cmd, op.src->handle(), op.dst->handle(), 1, &c);
            break;
        }
        case OpKind::Dispatch: {
            vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, op.pipeline->pipeline());
            vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, op.pipeline->layout(), 0, 1, &setHandles[set],
                                    0, nullptr);
            if (!op.push.empty()) {
                vkCmdPushConstants(cmd, op.pipeline->layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0,
                                   std::uint32_t(op.push.size()), op.push.data());
            }
            // Bottom-of-pipe stamps: the first one is written once all earlier work has finished, so the
            // difference is this dispatch's execution time.
            if (m_queryCount) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, m_queries.get(), query++);
            vkCmdDispatch(cmd, op.groups[0], op.groups[1], op.groups[2]);
            if (m_queryCount) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, m_queries.get(), query++);
            ++set;
            break;
        }
        case OpKind::Barrier:
            break;
        }
    }
    if (m_downloadStaging.handle()) {
        // Device writes to the readback staging become visible to the host once the fence has signalled.
        VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
        mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
        vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0,
                             nullptr);
    }
    if (VkResult r = vkEndCommandBuffer(cmd); r != VK_SUCCESS) return vulkanError("sequence", "vkEndCommandBuffer", r);
    return host::Ok{};
}

host::Status Sequence::submit() {
    if (m_error) return *m_error;
    if (m_isPending) return host::Error::runtime("sequence: submit() while the previous submission is pending");
    WS_TRY(build());
    VkCommandBuffer cmd = m_cmd.get();
    VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.commandBufferCount = 1;
    si.pCommandBuffers = &cmd;
    VkFence fence = m_fence.get();
    vkResetFences(m_ctx->device(), 1, &fence);
    if (VkResult r = m_ctx->submit(si, fence); r != VK_SUCCESS)
        return vulkanError("sequence of " + std::to_string(m_ops.size()) + " operations", "vkQueueSubmit", r);
    m_isPending = true;
    return host::Ok{};
}

host::Status Sequence::wait() {
    if (!m_isPending) return host::Error::runtime("sequence: wait() without a submit()");
    VkFence fence = m_fence.get();
    VkResult r = vkWaitForFences(m_ctx->device(), 1, &fence, VK_TRUE, std::numeric_limits<std::uint64_t>::max());
    m_isPending = false;
    if (r != VK_SUCCESS) return vulkanError("sequence", "vkWaitForFences", r);

    if (m_downloadStaging.handle()) {
        m_downloadStaging.invalidate();
        for (const Op& op : m_ops) {
            if (op.kind == OpKind::Download)
                std::memcpy(op.hostOut.data(), m_downloadStaging.mapped() + op.stagingOffset, op.bytes);
        }
    }

    m_timings.clear();
    std::vector<std::uint64_t> stamps(m_queryCount);
    if (m_queryCount) {
        if (VkResult qr = vkGetQueryPoolResults(
                m_ctx->device(), m_queries.get(), 0, m_queryCount, stamps.size() * sizeof(std::uint64_t), stamps.data(),
                sizeof(std::uint64_t), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT);
            qr != VK_SUCCESS)
            return vulkanError("sequence timestamps", "vkGetQueryPoolResults", qr);
    }
    const DeviceLimits& lim = m_ctx->limits();
    const std::uint64_t mask =
        lim.timestampValidBits >= 64 ? ~std::uint64_t(0) : ((std::uint64_t(1) << lim.timestampValidBits) - 1);
    std::size_t q = 0;
    for (const Op& op : m_ops) {
        if (op.kind != OpKind::Dispatch) continue;
        double seconds = std::numeric_limits<double>::quiet_NaN();
        if (m_queryCount) {
            const std::uint64_t ticks = ((stamps[q + 1] & mask) - (stamps[q] & mask)) & mask;
            seconds = double(ticks) * double(lim.timestampPeriod) * 1e-9;
            q += 2;
        }
        m_timings.push_back({op.label, seconds});
    }
    return host::Ok{};
}

host::Status Sequence::run() {
    WS_TRY(submit());
    return wait();
}

double Sequence::gpuSeconds() const {
    double s = 0;
    for (const DispatchTiming& t : m_timings) s += t.gpuSeconds;
    return s;
}

void Sequence::clear() {
    if (m_isPending) (void)wait();
    m_ops.clear();
    m_error.reset();
    m_scratch.clear();
    m_timings.clear();
    m_uploadStaging = Buffer();
    m_downloadStaging = Buffer();
    m_descriptors = DescriptorPool();
    m_queries = QueryPool();
}

} // namespace gpu
