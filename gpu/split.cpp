#include "gpu/split.h"

#include <algorithm>
#include <numeric>

namespace gpu {

host::Result<std::vector<Chunk>> splitRange(std::uint64_t total, std::uint64_t maxPerChunk, std::uint64_t granule) {
    if (granule == 0) granule = 1;
    const std::uint64_t step = (maxPerChunk / granule) * granule;
    if (step == 0) {
        return host::Error::runtime("cannot split " + std::to_string(total) + " items: a chunk may hold at most " +
                                    std::to_string(maxPerChunk) + " but must hold whole groups of " +
                                    std::to_string(granule));
    }
    std::vector<Chunk> chunks;
    chunks.reserve(std::size_t((total + step - 1) / step));
    for (std::uint64_t first = 0; first < total; first += step) {
        chunks.push_back({first, std::min(step, total - first)});
    }
    return chunks;
}

std::uint64_t maxItemsPerBinding(const DeviceLimits& limits, std::uint64_t itemBytes, std::uint64_t maxBindingBytes,
                                 std::uint64_t granule) {
    std::uint64_t bytes = limits.maxStorageBufferRange;
    if (maxBindingBytes != 0) bytes = std::min(bytes, maxBindingBytes);
    if (granule == 0) granule = 1;
    return ((bytes / std::max<std::uint64_t>(itemBytes, 1)) / granule) * granule;
}

std::uint64_t alignedGranule(const DeviceLimits& limits, std::uint64_t itemBytes, std::uint64_t itemsPerGroup) {
    const std::uint64_t align = std::max<std::uint64_t>(limits.minStorageBufferOffsetAlignment, 1);
    const std::uint64_t groupBytes = std::max<std::uint64_t>(itemBytes, 1) * std::max<std::uint64_t>(itemsPerGroup, 1);
    // The smallest number of groups whose byte size is a multiple of the alignment.
    const std::uint64_t groups = std::lcm(groupBytes, align) / groupBytes;
    return groups * std::max<std::uint64_t>(itemsPerGroup, 1);
}

host::Result<std::vector<Chunk>> splitDispatch(const DeviceLimits& limits, std::uint64_t groups,
                                               std::uint32_t maxGroups) {
    std::uint64_t limit = limits.maxWorkGroupCount[0];
    if (maxGroups != 0) limit = std::min<std::uint64_t>(limit, maxGroups);
    return splitRange(groups, limit, 1);
}

} // namespace gpu
