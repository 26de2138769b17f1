#pragma once
// The point spacing estimate (estimatePointSpacing, grid/sparse_grid.h) over points that come in chunks, for the
// out-of-core model, which never holds the cloud whole.

#include "grid/sparse_grid.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace host {

/// estimatePointSpacing over points that come in chunks, in cloud order (estimatePointSpacing itself runs it on the
/// whole cloud as one chunk): one coverage pass (addCoverage over every point), then nearest-neighbour passes while
/// beginPass() says one is needed (addNearest over every point, in any order, then endPass()). The same figures as
/// estimatePointSpacing on the cloud the chunks make up.
class PointSpacingEstimator {
  public:
    explicit PointSpacingEstimator(size_t pointCount, size_t samples = 4096);
    void addCoverage(const glm::vec3* points, size_t count);
    bool beginPass();
    void addNearest(const glm::vec3* points, size_t count);
    void endPass();
    PointSpacing result() const;

  private:
    size_t m_n = 0, m_seen = 0, m_nextSample = 0;
    std::vector<size_t> m_sampleIndex;
    std::vector<glm::vec3> m_sample;
    std::unordered_map<uint64_t, uint64_t> m_cells; ///< coverage cell → points
    double m_radius = 0;                            ///< of the next nearest pass (m), doubled until it holds the median
    double m_nearest = -1;                          ///< once known
    std::unordered_map<uint64_t, std::vector<uint32_t>> m_near;
    std::vector<float> m_best;
};

} // namespace host
