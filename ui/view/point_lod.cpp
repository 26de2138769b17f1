#include "ui/view/point_lod.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace ui {

std::vector<uint32_t> shuffledOrder(size_t n, uint64_t seed) {
    std::vector<uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    std::mt19937_64 rng(seed);
    for (size_t i = n; i > 1; --i) {
        size_t j = static_cast<size_t>(rng() % i);
        std::swap(order[i - 1], order[j]);
    }
    return order;
}

uint32_t lodDrawCount(size_t count, size_t budgetShare, bool enabled) {
    size_t n = enabled ? std::min(count, budgetShare) : count;
    return static_cast<uint32_t>(std::min<size_t>(n, UINT32_MAX));
}

float lodPointSize(float baseSize, size_t count, size_t drawn, float maxSize) {
    if (drawn == 0 || drawn >= count) return std::min(baseSize, maxSize);
    // Area per point scales with count/drawn; the side with its square root. Capped at 2× so that sparse views stay
    // legible rather than blotchy.
    float scale = std::min(2.f, std::sqrt(static_cast<float>(count) / static_cast<float>(drawn)));
    return std::min(baseSize * scale, maxSize);
}

size_t adaptBudget(size_t budget, double frameSeconds, double targetFps, size_t minBudget, size_t maxBudget) {
    const double target = 1.0 / std::max(1.0, targetFps);
    double b = static_cast<double>(budget);
    if (frameSeconds > target * 1.1) b *= std::max(0.5, target / frameSeconds);
    else if (frameSeconds < target * 0.7) b *= 1.15;
    return std::clamp(static_cast<size_t>(b), minBudget, maxBudget);
}

} // namespace ui
