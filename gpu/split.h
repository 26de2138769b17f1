#pragma once
// Splitting work so that no storage-buffer binding exceeds maxStorageBufferRange and no dispatch exceeds
// maxComputeWorkGroupCount: large inputs become several chunks, never a truncated one. Pure arithmetic, no Vulkan.

#include "gpu/device_info.h"

#include "core/result.h"

#include <cstdint>
#include <vector>

namespace gpu {

/// A run of items [first, first + count).
struct Chunk {
    std::uint64_t first = 0;
    std::uint64_t count = 0;
};

/// Splits `total` items into consecutive chunks of at most `maxPerChunk` items each, every chunk but the last a
/// multiple of `granule` items (so chunk starts keep an alignment). Covers [0, total) exactly; total 0 gives no
/// chunks. Error (runtime) when maxPerChunk < granule, i.e. not even one granule fits.
host::Result<std::vector<Chunk>> splitRange(std::uint64_t total, std::uint64_t maxPerChunk, std::uint64_t granule = 1);

/// Items of `itemBytes` bytes that fit one storage-buffer binding of at most `maxBindingBytes` (0: the device's
/// maxStorageBufferRange), rounded down to a multiple of `granule` items.
std::uint64_t maxItemsPerBinding(const DeviceLimits& limits, std::uint64_t itemBytes, std::uint64_t maxBindingBytes,
                                 std::uint64_t granule = 1);

/// Items per chunk that keep each chunk's byte offset a multiple of minStorageBufferOffsetAlignment, for items of
/// `itemBytes` grouped `itemsPerGroup` at a time (a chunk must also hold whole groups).
std::uint64_t alignedGranule(const DeviceLimits& limits, std::uint64_t itemBytes, std::uint64_t itemsPerGroup = 1);

/// One-dimensional dispatches: `groups` workgroups split into dispatches of at most `maxGroups` (0: the device's
/// maxComputeWorkGroupCount[0]). A kernel receives each Chunk::first as a push constant and adds it to
/// gl_WorkGroupID.x.
host::Result<std::vector<Chunk>> splitDispatch(const DeviceLimits& limits, std::uint64_t groups,
                                               std::uint32_t maxGroups = 0);

} // namespace gpu
