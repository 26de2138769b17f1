#pragma once
// Decimated level of detail for millions of points on a slow device (lavapipe draws on the order of a million points
// per second per core). The points are uploaded once in a random order, so any prefix of the buffer is a uniform
// subsample with the cloud's own density. The renderer draws `pointBudget` more of them each frame into a persistent
// image (see renderer.h): a moving view shows a uniform subsample of the budget's size, a still one refines to all.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace ui {

/// A random permutation of 0..n-1 (deterministic for a seed).
std::vector<uint32_t> shuffledOrder(size_t n, uint64_t seed = 0x5eed);

struct LodSettings {
    bool enabled = true;
    size_t pointBudget = 1'500'000; ///< points added per frame over all point layers, [1e4, 1e9]
    bool adaptive = false;          ///< adjust the budget to hold targetFps
    double targetFps = 20;          ///< frames per second the adaptive budget aims for, [1, 240]
};

/// Adaptive budget: shrinks when a frame took longer than the target, grows when well under it.
size_t adaptBudget(size_t budget, double frameSeconds, double targetFps, size_t minBudget = 50'000,
                   size_t maxBudget = 50'000'000);

} // namespace ui
