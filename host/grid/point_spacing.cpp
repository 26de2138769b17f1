// Stage "point spacing": the median nearest-neighbour distance of a sample of the cloud's points, exact within the
// search radius, from one pass over the cloud per radius tried; and the coverage spacing, from the points per
// occupied 25 cm cell.
#include "grid/sparse_grid.h"

#include "core/context.h"

#include <glm/geometric.hpp>
#include <glm/gtc/type_precision.hpp>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace host {

namespace {

constexpr double FIRST_RADIUS = 0.02; ///< m; doubled until the median is found
constexpr double MAX_RADIUS = 1.0;    ///< m
constexpr float DUPLICATE = 1e-6f;    ///< m: a point this close is the same point (or the sample itself)
constexpr double COVER_CELL = 0.25;   ///< m: the cells the coverage spacing counts points in
/// The coverage cells' phase, in cells: floors and walls at round heights and positions would otherwise lie on cell
/// boundaries, their points split between two cells by the noise.
constexpr double COVER_PHASE = 0.37;

/// A cell key; distinct cells far apart may share one (21 bits per axis), which only adds candidates.
uint64_t cellKey(int64_t x, int64_t y, int64_t z) {
    constexpr int64_t MASK = (int64_t(1) << 21) - 1;
    return uint64_t(x & MASK) << 42 | uint64_t(y & MASK) << 21 | uint64_t(z & MASK);
}

glm::i64vec3 cellOf(const glm::vec3& p, double inv) {
    return {int64_t(std::floor(double(p.x) * inv)), int64_t(std::floor(double(p.y) * inv)),
            int64_t(std::floor(double(p.z) * inv))};
}

Result<double> coverageSpacing(Context& ctx, const PointCloud& cloud) {
    const size_t n = cloud.size();
    std::vector<uint64_t> keys(n);
    const double inv = 1.0 / COVER_CELL;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 15), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) {
            const glm::vec3& p = cloud.positions[i];
            keys[i] = cellKey(int64_t(std::floor(double(p.x) * inv + COVER_PHASE)),
                              int64_t(std::floor(double(p.y) * inv + COVER_PHASE)),
                              int64_t(std::floor(double(p.z) * inv + COVER_PHASE)));
        }
    });
    tbb::parallel_sort(keys.begin(), keys.end());
    if (ctx.isCancelled()) return Error::cancelled();
    std::vector<float> spacing; // per occupied cell: the cell over √(its points), the spacing of a flat patch
    for (size_t i = 0; i < n;) {
        size_t j = i;
        while (j < n && keys[j] == keys[i]) ++j;
        spacing.push_back(float(COVER_CELL / std::sqrt(double(j - i))));
        i = j;
    }
    std::nth_element(spacing.begin(), spacing.begin() + ptrdiff_t(spacing.size() / 2), spacing.end());
    return double(spacing[spacing.size() / 2]);
}

Result<double> nearestSpacing(Context& ctx, const PointCloud& cloud, size_t samples) {
    const size_t n = cloud.size();
    if (n < 2) return MAX_RADIUS;
    // Evenly spread through the cloud, which holds its stations (or files) one after another.
    const size_t m = std::max<size_t>(1, std::min(samples, n));
    std::vector<uint32_t> sample(m);
    for (size_t k = 0; k < m; ++k) sample[k] = uint32_t((k * n + n / (2 * m)) / m);

    for (double r = FIRST_RADIUS;; r *= 2) {
        const double inv = 1.0 / r;
        // Every cell within one of a sample's cell lists the sample: a point within r of it lies in one of them.
        std::unordered_map<uint64_t, std::vector<uint32_t>> near;
        near.reserve(m * 27);
        for (uint32_t k = 0; k < m; ++k) {
            const glm::vec3& p = cloud.positions[sample[k]];
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
            const glm::i64vec3 c = cellOf(p, inv);
            for (int dx = -1; dx <= 1; ++dx)
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dz = -1; dz <= 1; ++dz) near[cellKey(c.x + dx, c.y + dy, c.z + dz)].push_back(k);
        }
        const float inf = std::numeric_limits<float>::infinity();
        tbb::enumerable_thread_specific<std::vector<float>> local([&] { return std::vector<float>(m, inf); });
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 15), [&](const tbb::blocked_range<size_t>& range) {
            std::vector<float>& best = local.local();
            for (size_t i = range.begin(); i < range.end(); ++i) {
                const glm::vec3& p = cloud.positions[i];
                if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
                const glm::i64vec3 c = cellOf(p, inv);
                const auto it = near.find(cellKey(c.x, c.y, c.z));
                if (it == near.end()) continue;
                for (const uint32_t k : it->second) {
                    const float d = glm::length(p - cloud.positions[sample[k]]);
                    if (d > DUPLICATE && d < best[k]) best[k] = d;
                }
            }
        });
        if (ctx.isCancelled()) return Error::cancelled();
        std::vector<float> nearest(m, inf);
        for (const auto& best : local)
            for (size_t k = 0; k < m; ++k) nearest[k] = std::min(nearest[k], best[k]);
        std::nth_element(nearest.begin(), nearest.begin() + ptrdiff_t(m / 2), nearest.end());
        const float median = nearest[m / 2];
        // Beyond r a sample may have a nearer neighbour outside its 27 cells: only distances up to r are exact.
        if (median <= float(r)) return std::min(double(median), MAX_RADIUS);
        if (r >= MAX_RADIUS) return MAX_RADIUS;
    }
}

} // namespace

Result<PointSpacing> estimatePointSpacing(Context& ctx, const PointCloud& cloud, size_t samples) {
    ScopedTimer timer(ctx, "point spacing");
    if (cloud.empty()) return Error::badInput("point spacing: the cloud is empty");
    auto nearest = nearestSpacing(ctx, cloud, samples);
    if (!nearest) return nearest.error();
    auto cover = coverageSpacing(ctx, cloud);
    if (!cover) return cover.error();
    return PointSpacing{*nearest, *cover};
}

} // namespace host
