#pragma once
// GPU work as a record-then-submit sequence, in the manner of Kompute:
//
//     gpu::Sequence seq(ctx);
//     seq.upload(points, hostPoints)                     // host → device buffer
//        .dispatch(normals, {points, normalsOut}, push, groups, "normals")
//        .download(normalsOut, hostNormals);              // device buffer → host, after wait()
//     WS_TRY(seq.run());                                  // submit() + wait()
//     seq.timings();                                      // GPU seconds of each dispatch
//
// Recording only stores the operations; submit() builds the staging buffers, descriptor sets, timestamp queries and
// the command buffer, and submits it; wait() waits for the fence, copies downloads to their host spans and reads
// the timestamps. Host spans given to upload() and download() must stay valid until wait() returns.
//
// Ordering: every operation sees the results of all operations recorded before it (the sequence inserts a full
// compute/transfer memory barrier between consecutive operations), so a recorded sequence reads like a data-flow
// diagram. barrier() exists for symmetry with the data-flow description and is never needed for correctness.
//
// Threads: a sequence is used from one thread at a time; sequences on different threads may submit concurrently
// (Context::submit serialises the queue). Staging: all uploads of one submission share one host-visible buffer (and
// downloads another), so the uploads of one sequence together must fit maxMemoryAllocationSize; split larger
// transfers over several sequences.
//
// Errors while recording (a binding larger than maxStorageBufferRange, a dispatch larger than
// maxComputeWorkGroupCount, a range outside its buffer) are kept: later operations are ignored and submit() returns
// the first error, naming the operation.

#include "gpu/context.h"
#include "gpu/resources.h"

#include <array>
#include <cstddef>
#include <cstring>
#include <deque>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace gpu {

struct DispatchTiming {
    std::string label;
    double gpuSeconds = 0; ///< from timestamps; NaN when the queue has no timestamps
};

class Sequence {
  public:
    explicit Sequence(const Context& ctx) : m_ctx(&ctx) {}
    Sequence(const Sequence&) = delete;
    Sequence& operator=(const Sequence&) = delete;
    Sequence(Sequence&&) = default;
    Sequence& operator=(Sequence&&) = delete;
    ~Sequence();

    const Context& context() const { return *m_ctx; }

    /// Copies `bytes` into `dst` at `dstOffset` (through a staging buffer at submit time).
    Sequence& upload(Buffer& dst, std::span<const std::byte> bytes, VkDeviceSize dstOffset = 0);
    template <class T> Sequence& upload(Buffer& dst, std::span<const T> values, VkDeviceSize dstOffset = 0) {
        static_assert(std::is_trivially_copyable_v<T>);
        return upload(dst, std::as_bytes(values), dstOffset);
    }
    /// Copies `src` from `srcOffset` into the host span `out` once the sequence has finished.
    Sequence& download(const Buffer& src, std::span<std::byte> out, VkDeviceSize srcOffset = 0);
    template <class T> Sequence& download(const Buffer& src, std::span<T> out, VkDeviceSize srcOffset = 0) {
        static_assert(std::is_trivially_copyable_v<T>);
        return download(src, std::as_writable_bytes(out), srcOffset);
    }
    /// Fills `size` bytes (VK_WHOLE_SIZE: to the end) of `dst` from `offset` with the 32-bit `value`.
    Sequence& fill(Buffer& dst, std::uint32_t value, VkDeviceSize offset = 0, VkDeviceSize size = VK_WHOLE_SIZE);
    Sequence& copy(const Buffer& src, Buffer& dst, VkDeviceSize bytes, VkDeviceSize srcOffset = 0,
                   VkDeviceSize dstOffset = 0);

    /// Dispatches `groups` workgroups of `pipeline` with `bindings` at bindings 0, 1, ... and the push constants.
    /// Each binding must be at most maxStorageBufferRange bytes at an offset aligned to
    /// minStorageBufferOffsetAlignment; each group count at most maxComputeWorkGroupCount (gpu/split.h splits).
    /// A dispatch with zero groups records nothing. `label` names it in timings and errors.
    Sequence& dispatch(const ComputePipeline& pipeline, std::initializer_list<BufferRange> bindings,
                       std::span<const std::byte> push, std::array<std::uint32_t, 3> groups, std::string label);
    Sequence& dispatch(const ComputePipeline& pipeline, std::span<const BufferRange> bindings,
                       std::span<const std::byte> push, std::array<std::uint32_t, 3> groups, std::string label);
    template <class Push>
    Sequence& dispatch(const ComputePipeline& pipeline, std::initializer_list<BufferRange> bindings, const Push& push,
                       std::uint32_t groupsX, std::string label) {
        static_assert(std::is_trivially_copyable_v<Push>);
        return dispatch(pipeline, bindings, std::as_bytes(std::span<const Push, 1>(&push, 1)), {groupsX, 1, 1},
                        std::move(label));
    }
    /// A full memory barrier; the sequence already orders every operation after the previous one.
    Sequence& barrier();

    /// A device-local scratch buffer owned by the sequence until clear() or destruction: for a kernel's
    /// intermediate results that only live during this sequence.
    host::Result<Buffer*> scratch(VkDeviceSize bytes, std::string label);

    /// Builds and submits the command buffer. Returns the first recording error, if any.
    host::Status submit();
    /// Waits for the submitted work, copies downloads to the host and reads the timestamps.
    host::Status wait();
    /// submit() then wait().
    host::Status run();

    /// Per-dispatch GPU times of the last completed run, in recording order.
    const std::vector<DispatchTiming>& timings() const { return m_timings; }
    /// Sum of the dispatch times of the last run (NaN without timestamps).
    double gpuSeconds() const;
    std::size_t dispatchCount() const;

    /// Forgets all operations and scratch buffers, to record a new sequence. Waits for submitted work first.
    void clear();

  private:
    enum class OpKind { Upload, Download, Fill, Copy, Dispatch, Barrier };
    struct Op {
        OpKind kind;
        const Buffer* src = nullptr;
        const Buffer* dst = nullptr;
        VkDeviceSize srcOffset = 0, dstOffset = 0, bytes = 0;
        std::uint32_t value = 0;
        std::span<const std::byte> hostIn;
        std::span<std::byte> hostOut;
        VkDeviceSize stagingOffset = 0;
        const ComputePipeline* pipeline = nullptr;
        std::vector<BufferRange> bindings;
        std::vector<std::byte> push;
        std::array<std::uint32_t, 3> groups{};
        std::string label;
    };
    void fail(host::Error error);
    bool checkRange(const Buffer& b, VkDeviceSize offset, VkDeviceSize bytes, const std::string& what);
    host::Status build();
    /// The staging buffers, filled from the host spans; counts the dispatches' sets and descriptors.
    host::Status buildStaging(std::uint32_t& sets, std::uint32_t& descriptors);
    /// One descriptor set per dispatch, written; the timestamp pool.
    host::Result<std::vector<VkDescriptorSet>> buildDescriptorSets(std::uint32_t sets, std::uint32_t descriptors);
    /// The command buffer: the operations in order, a barrier between consecutive ones.
    host::Status recordCommands(const std::vector<VkDescriptorSet>& setHandles);

    const Context* m_ctx;
    std::vector<Op> m_ops;
    std::optional<host::Error> m_error;
    std::deque<Buffer> m_scratch;

    // Built by submit().
    Buffer m_uploadStaging;
    Buffer m_downloadStaging;
    DescriptorPool m_descriptors;
    QueryPool m_queries;
    CommandPool m_pool;
    CommandBuffer m_cmd;
    Fence m_fence;
    bool m_isPending = false;
    std::uint32_t m_queryCount = 0;
    std::vector<DispatchTiming> m_timings;
};

} // namespace gpu
