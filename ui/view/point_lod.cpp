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

size_t adaptBudget(size_t budget, double frameSeconds, double targetFps, size_t minBudget, size_t maxBudget) {
    const double target = 1.0 / std::max(1.0, targetFps);
    double b = static_cast<double>(budget);
    if (frameSeconds > target * 1.1)
        b *= std::max(0.5, target / frameSeconds);
    else if (frameSeconds < target * 0.7)
        b *= 1.15;
    return std::clamp(static_cast<size_t>(b), minBudget, maxBudget);
}

} // namespace ui
