// Splitting keeps every binding and dispatch inside the device limits and covers the work exactly.
#include "gpu/split.h"

#include <gtest/gtest.h>

namespace {

gpu::DeviceLimits lavapipeLike() {
    gpu::DeviceLimits lim;
    lim.maxStorageBufferRange = 128u << 20;
    lim.maxWorkGroupCount = {65535, 65535, 65535};
    lim.minStorageBufferOffsetAlignment = 16;
    return lim;
}

void expectExactCover(const std::vector<gpu::Chunk>& chunks, std::uint64_t total, std::uint64_t maxPer,
                      std::uint64_t granule) {
    std::uint64_t next = 0;
    for (std::size_t i = 0; i < chunks.size(); ++i) {
        EXPECT_EQ(chunks[i].first, next) << "chunk " << i << " leaves a gap or overlaps";
        EXPECT_GT(chunks[i].count, 0u);
        EXPECT_LE(chunks[i].count, maxPer) << "chunk " << i << " exceeds the limit";
        EXPECT_EQ(chunks[i].first % granule, 0u) << "chunk " << i << " starts unaligned";
        next += chunks[i].count;
    }
    EXPECT_EQ(next, total) << "the chunks do not cover all items";
}

TEST(SplitRange, CoversEveryItemWithinTheLimit) {
    for (std::uint64_t total : {1ull, 7ull, 1000ull, 1024ull, 1025ull, 10'000'019ull}) {
        auto chunks = gpu::splitRange(total, 1000, 64);
        ASSERT_TRUE(chunks) << chunks.error().message;
        expectExactCover(*chunks, total, 1000, 64);
    }
}

TEST(SplitRange, NothingToSplitGivesNoChunks) {
    auto chunks = gpu::splitRange(0, 100, 4);
    ASSERT_TRUE(chunks);
    EXPECT_TRUE(chunks->empty());
}

TEST(SplitRange, ImpossibleLimitIsAnErrorNotATruncation) {
    auto chunks = gpu::splitRange(100, 3, 4);
    ASSERT_FALSE(chunks);
    EXPECT_NE(chunks.error().message.find("100 items"), std::string::npos) << chunks.error().message;
}

TEST(SplitDispatch, LargeGridBecomesSeveralDispatches) {
    const auto lim = lavapipeLike();
    auto parts = gpu::splitDispatch(lim, 200'000);
    ASSERT_TRUE(parts);
    EXPECT_EQ(parts->size(), 4u); // ceil(200000 / 65535)
    expectExactCover(*parts, 200'000, 65535, 1);

    auto forced = gpu::splitDispatch(lim, 100, 7);
    ASSERT_TRUE(forced);
    expectExactCover(*forced, 100, 7, 1);
}

TEST(SplitBinding, ItemsPerBindingRespectsRangeAndAlignment) {
    const auto lim = lavapipeLike();
    EXPECT_EQ(gpu::maxItemsPerBinding(lim, 4, 0), (128u << 20) / 4);
    EXPECT_EQ(gpu::maxItemsPerBinding(lim, 4, 1000, 16), 240u); // 250 fit, rounded down to whole 16-item granules
    // 12-byte items: the smallest run whose byte size is a multiple of 16 is 4 items (48 bytes).
    EXPECT_EQ(gpu::alignedGranule(lim, 12, 1), 4u);
    // 1024-value blocks of 4 bytes are already 16-byte aligned.
    EXPECT_EQ(gpu::alignedGranule(lim, 4, 1024), 1024u);
}

} // namespace
