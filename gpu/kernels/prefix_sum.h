#pragma once
// Exclusive prefix sum of uint32 values (wrapping modulo 2^32) on the GPU: out[i] = in[0] + ... + in[i-1].
// The example kernel of the compute core; shaders/prefix_sum_blocks.comp, shaders/prefix_sum_add.comp and
// shaders/shared/prefix_sum.h hold the device side.
//
// Method: reduce-then-scan. Each workgroup scans one block of B = 16 x workgroup-size values and writes the block's
// total; the block totals are scanned by the same kernels (recursively, log_B(n) levels), and a second kernel adds
// each block's scanned total to its values. Inputs larger than one storage-buffer binding are processed in chunks
// of whole blocks, and chunks with more blocks than one dispatch may hold are dispatched in parts, so any length
// that fits in memory is scanned exactly.

#include "gpu/context.h"
#include "gpu/resources.h"
#include "gpu/sequence.h"

#include <cstdint>
#include <span>
#include <vector>

namespace gpu {

struct PrefixSumConfig {
    /// Invocations per workgroup, 1..256; clamped to the device's maxComputeWorkGroupInvocations and
    /// maxComputeWorkGroupSize[0]. Each workgroup scans PREFIX_SUM_ITEMS_PER_THREAD (16) x this many values.
    std::uint32_t workgroupSize = 256;
    /// Largest storage-buffer binding in bytes; 0 = the device's maxStorageBufferRange. Smaller values force the
    /// chunked path (tests use them to exercise splitting with small data).
    std::uint64_t maxBindingBytes = 0;
    /// Most workgroups per dispatch; 0 = the device's maxComputeWorkGroupCount[0]. Smaller values force the split
    /// dispatch path.
    std::uint32_t maxGroupsPerDispatch = 0;
};

/// The result of PrefixSum::run with its timings.
struct PrefixSumRun {
    std::vector<std::uint32_t> values; ///< the exclusive scan, same length as the input
    double gpuSeconds = 0;             ///< sum of the dispatch times measured with timestamps
    double wallSeconds = 0;            ///< upload + scan + download as seen by the host, seconds
    std::size_t dispatches = 0;
};

class PrefixSum {
  public:
    /// Builds both pipelines (the first use of a pipeline on lavapipe pays a JIT cost here, not in record()).
    static host::Result<PrefixSum> create(const Context& ctx, const PrefixSumConfig& config = {});

    /// Records the scan of the first `count` uint32 values of `input` into `output` (distinct buffers, each at
    /// least 4 x count bytes). Intermediate block sums are scratch buffers of `seq`. Errors: buffers too small,
    /// out of memory; nothing is recorded then.
    host::Status record(Sequence& seq, const Buffer& input, const Buffer& output, std::uint64_t count) const;

    /// Uploads `values`, scans them and downloads the result, in one sequence.
    host::Result<PrefixSumRun> run(std::span<const std::uint32_t> values) const;

    std::uint32_t workgroupSize() const { return m_workgroup; }
    /// Values scanned by one workgroup.
    std::uint32_t blockSize() const;

  private:
    host::Status recordLevel(Sequence& seq, const Buffer& input, const Buffer& output, std::uint64_t count,
                             int level) const;

    const Context* m_ctx = nullptr;
    PrefixSumConfig m_config;
    std::uint32_t m_workgroup = 0;
    ComputePipeline m_blocks;
    ComputePipeline m_add;
};

/// The CPU reference: the same exclusive scan, wrapping modulo 2^32.
std::vector<std::uint32_t> prefixSumReference(std::span<const std::uint32_t> values);

} // namespace gpu
