// Stage "point spacing": the median nearest-neighbour distance of a sample of the cloud's points, exact within the
// search radius, from one pass over the cloud per radius tried; and the coverage spacing, from the points per
// occupied 25 cm cell.
#include "grid/point_spacing.h"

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

} // namespace

PointSpacingEstimator::PointSpacingEstimator(size_t pointCount, size_t samples)
    : m_n(pointCount), m_radius(FIRST_RADIUS) {
    // Evenly spread through the cloud, which holds its stations (or files) one after another.
    const size_t m = std::max<size_t>(1, std::min(samples, std::max<size_t>(1, m_n)));
    m_sampleIndex.resize(m);
    for (size_t k = 0; k < m; ++k) m_sampleIndex[k] = (k * m_n + m_n / (2 * m)) / m;
    m_sample.resize(m, glm::vec3(std::numeric_limits<float>::quiet_NaN()));
    if (m_n < 2) m_nearest = MAX_RADIUS;
}

void PointSpacingEstimator::addCoverage(const glm::vec3* p, size_t count) {
    // The samples among these points.
    while (m_nextSample < m_sampleIndex.size() && m_sampleIndex[m_nextSample] < m_seen + count) {
        m_sample[m_nextSample] = p[m_sampleIndex[m_nextSample] - m_seen];
        ++m_nextSample;
    }
    m_seen += count;
    // Their coverage cells, sorted, counted run by run.
    std::vector<uint64_t> keys(count);
    const double inv = 1.0 / COVER_CELL;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 1 << 15), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i)
            keys[i] = cellKey(int64_t(std::floor(double(p[i].x) * inv + COVER_PHASE)),
                              int64_t(std::floor(double(p[i].y) * inv + COVER_PHASE)),
                              int64_t(std::floor(double(p[i].z) * inv + COVER_PHASE)));
    });
    tbb::parallel_sort(keys.begin(), keys.end());
    for (size_t i = 0; i < count;) {
        size_t j = i;
        while (j < count && keys[j] == keys[i]) ++j;
        m_cells[keys[i]] += uint64_t(j - i);
        i = j;
    }
}

bool PointSpacingEstimator::beginPass() {
    if (m_nearest >= 0) return false;
    const double inv = 1.0 / m_radius;
    // Every cell within one of a sample's cell lists the sample: a point within r of it lies in one of them.
    m_near.clear();
    m_near.reserve(m_sample.size() * 27);
    for (uint32_t k = 0; k < m_sample.size(); ++k) {
        const glm::vec3& p = m_sample[k];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
        const glm::i64vec3 c = cellOf(p, inv);
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz) m_near[cellKey(c.x + dx, c.y + dy, c.z + dz)].push_back(k);
    }
    m_best.assign(m_sample.size(), std::numeric_limits<float>::infinity());
    return true;
}

void PointSpacingEstimator::addNearest(const glm::vec3* p, size_t count) {
    const size_t m = m_sample.size();
    const double inv = 1.0 / m_radius;
    const float inf = std::numeric_limits<float>::infinity();
    tbb::enumerable_thread_specific<std::vector<float>> local([&] { return std::vector<float>(m, inf); });
    tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 1 << 15), [&](const tbb::blocked_range<size_t>& range) {
        std::vector<float>& best = local.local();
        for (size_t i = range.begin(); i < range.end(); ++i) {
            const glm::vec3& q = p[i];
            if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) continue;
            const glm::i64vec3 c = cellOf(q, inv);
            const auto it = m_near.find(cellKey(c.x, c.y, c.z));
            if (it == m_near.end()) continue;
            for (const uint32_t k : it->second) {
                const float d = glm::length(q - m_sample[k]);
                if (d > DUPLICATE && d < best[k]) best[k] = d;
            }
        }
    });
    for (const auto& best : local)
        for (size_t k = 0; k < m; ++k) m_best[k] = std::min(m_best[k], best[k]);
}

void PointSpacingEstimator::endPass() {
    const size_t m = m_best.size();
    std::nth_element(m_best.begin(), m_best.begin() + ptrdiff_t(m / 2), m_best.end());
    const float median = m_best[m / 2];
    // Beyond r a sample may have a nearer neighbour outside its 27 cells: only distances up to r are exact.
    if (median <= float(m_radius))
        m_nearest = std::min(double(median), MAX_RADIUS);
    else if (m_radius >= MAX_RADIUS)
        m_nearest = MAX_RADIUS;
    else
        m_radius *= 2;
}

PointSpacing PointSpacingEstimator::result() const {
    std::vector<float> spacing; // per occupied cell: the cell over √(its points), the spacing of a flat patch
    spacing.reserve(m_cells.size());
    for (const auto& [key, count] : m_cells) spacing.push_back(float(COVER_CELL / std::sqrt(double(count))));
    double coverage = 0;
    if (!spacing.empty()) {
        std::nth_element(spacing.begin(), spacing.begin() + ptrdiff_t(spacing.size() / 2), spacing.end());
        coverage = double(spacing[spacing.size() / 2]);
    }
    return PointSpacing{std::max(0.0, m_nearest), coverage};
}

Result<PointSpacing> estimatePointSpacing(Context& ctx, const PointCloud& cloud, size_t samples) {
    ScopedTimer timer(ctx, "point spacing");
    if (cloud.empty()) return Error::badInput("point spacing: the cloud is empty");
    // The streamed estimator, fed the whole cloud as one chunk per pass.
    PointSpacingEstimator est(cloud.size(), samples);
    est.addCoverage(cloud.positions.data(), cloud.size());
    while (est.beginPass()) {
        est.addNearest(cloud.positions.data(), cloud.size());
        if (ctx.isCancelled()) return Error::cancelled();
        est.endPass();
    }
    return est.result();
}

} // namespace host
