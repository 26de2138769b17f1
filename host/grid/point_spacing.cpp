// Stage "point spacing": the median nearest-neighbour distance of a sample of the cloud's points, exact within the
// search radius, from one pass over the cloud per radius tried; and the coverage spacing, from the points per
// occupied 25 cm cell, counted in hash tables.
#include "grid/sparse_grid.h"

#include "core/context.h"

#include <glm/geometric.hpp>
#include <glm/gtc/type_precision.hpp>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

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

/// The filter of cells near a sample (nearestSpacing): 2^21 bits, 256 KB, a few per cent of them set by 4096 samples.
constexpr int FILTER_LOG2 = 21;
constexpr size_t FILTER_BITS = size_t(1) << FILTER_LOG2;
uint64_t filterBit(uint64_t key) {
    return (key * 0x9E3779B97F4A7C15ull) >> (64 - FILTER_LOG2);
}

glm::i64vec3 cellOf(const glm::vec3& p, double inv) {
    return {int64_t(std::floor(double(p.x) * inv)), int64_t(std::floor(double(p.y) * inv)),
            int64_t(std::floor(double(p.z) * inv))};
}

/// Points per cell key: open addressing with linear probing, grown at half load. UINT64_MAX marks a free entry
/// (cellKey uses 63 bits).
class CellCounts {
  public:
    CellCounts() : m_keys(1024, FREE), m_counts(1024, 0) {}
    void add(uint64_t key, uint32_t count = 1) {
        if (2 * (m_used + 1) > m_keys.size()) grow();
        const size_t at = slotOf(key);
        if (m_keys[at] == FREE) {
            m_keys[at] = key;
            ++m_used;
        }
        m_counts[at] += count;
    }
    template <class Fn> void forEach(Fn&& fn) const {
        for (size_t i = 0; i < m_keys.size(); ++i)
            if (m_keys[i] != FREE) fn(m_keys[i], m_counts[i]);
    }
    size_t size() const { return m_used; }

  private:
    static constexpr uint64_t FREE = UINT64_MAX;
    size_t slotOf(uint64_t key) const {
        const size_t mask = m_keys.size() - 1;
        // The product's top bits: its low ones do not depend on the key's high bits (the cell's x).
        size_t at = size_t((key * 0x9E3779B97F4A7C15ull) >> (64 - m_log2));
        while (m_keys[at] != FREE && m_keys[at] != key) at = (at + 1) & mask;
        return at;
    }
    void grow() {
        ++m_log2;
        std::vector<uint64_t> keys(m_keys.size() * 2, FREE);
        std::vector<uint32_t> counts(keys.size(), 0);
        keys.swap(m_keys);
        counts.swap(m_counts);
        for (size_t i = 0; i < keys.size(); ++i)
            if (keys[i] != FREE) {
                const size_t at = slotOf(keys[i]);
                m_keys[at] = keys[i];
                m_counts[at] = counts[i];
            }
    }
    std::vector<uint64_t> m_keys;
    std::vector<uint32_t> m_counts;
    size_t m_used = 0;
    int m_log2 = 10; // m_keys.size() = 2^m_log2
};

Result<double> coverageSpacing(Context& ctx, const PointCloud& cloud) {
    const size_t n = cloud.size();
    const double inv = 1.0 / COVER_CELL;
    // Points per occupied cell, counted per thread in hash tables (a few thousand cells for a building) and merged:
    // the same counts as grouping the sorted keys, without sorting millions of them.
    tbb::enumerable_thread_specific<CellCounts> local;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 15), [&](const tbb::blocked_range<size_t>& r) {
        CellCounts& counts = local.local();
        for (size_t i = r.begin(); i < r.end(); ++i) {
            const glm::vec3& p = cloud.positions[i];
            counts.add(cellKey(int64_t(std::floor(double(p.x) * inv + COVER_PHASE)),
                               int64_t(std::floor(double(p.y) * inv + COVER_PHASE)),
                               int64_t(std::floor(double(p.z) * inv + COVER_PHASE))));
        }
    });
    if (ctx.isCancelled()) return Error::cancelled();
    CellCounts all;
    for (const CellCounts& counts : local) counts.forEach([&](uint64_t key, uint32_t count) { all.add(key, count); });
    std::vector<float> spacing; // per occupied cell: the cell over √(its points), the spacing of a flat patch
    spacing.reserve(all.size());
    all.forEach([&](uint64_t, uint32_t count) { spacing.push_back(float(COVER_CELL / std::sqrt(double(count)))); });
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
        // A bit per hashed cell key where some sample's cells lie: most points lie far from every sample, and one bit
        // test passes them by without a hash-map lookup.
        std::unordered_map<uint64_t, std::vector<uint32_t>> near;
        near.reserve(m * 27);
        std::vector<uint64_t> listed(FILTER_BITS / 64, 0);
        for (uint32_t k = 0; k < m; ++k) {
            const glm::vec3& p = cloud.positions[sample[k]];
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
            const glm::i64vec3 c = cellOf(p, inv);
            for (int dx = -1; dx <= 1; ++dx)
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dz = -1; dz <= 1; ++dz) {
                        const uint64_t key = cellKey(c.x + dx, c.y + dy, c.z + dz);
                        near[key].push_back(k);
                        const uint64_t bit = filterBit(key);
                        listed[bit >> 6] |= uint64_t(1) << (bit & 63);
                    }
        }
        const float inf = std::numeric_limits<float>::infinity();
        tbb::enumerable_thread_specific<std::vector<float>> local([&] { return std::vector<float>(m, inf); });
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 15), [&](const tbb::blocked_range<size_t>& range) {
            std::vector<float>& best = local.local();
            for (size_t i = range.begin(); i < range.end(); ++i) {
                const glm::vec3& p = cloud.positions[i];
                if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
                const glm::i64vec3 c = cellOf(p, inv);
                const uint64_t key = cellKey(c.x, c.y, c.z), bit = filterBit(key);
                if (!(listed[bit >> 6] >> (bit & 63) & 1)) continue;
                const auto it = near.find(key);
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
