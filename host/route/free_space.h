#pragma once
// Free space as the trajectory optimiser sees it, from a navigation graph and its environment model.
//
// Clearance: every node's cylinder is free of obstacles, so a point p inside the cylinder of node v is at least
// r(v) − |p − c(v)| from any obstacle. The largest such bound over the nodes at p's level is a conservative
// clearance: the trajectory's promise, checked against it, holds against the true walls too.
// Floor height: the median height of the walk-surface points within one cell of p horizontally and within the step
// height of the level asked for, so the pelvis follows stair treads and thresholds as scanned.

#include "model/environment_model.h"
#include "navgraph/navgraph.h"
#include "route/trajectory.h"

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace host {

class GraphFreeSpace : public FreeSpace {
  public:
    /// Both must outlive this object. `cell` (m) is the bucket size of the walk-point index (0: 2 × voxel size).
    GraphFreeSpace(const NavGraph& graph, const EnvironmentModel& model, double cell = 0);

    double clearance(const glm::dvec3& p) const override;
    std::optional<double> floorHeight(const glm::dvec3& p) const override;
    /// The walk-surface point nearest p (3D) within maxDistance (m), or nullopt.
    std::optional<glm::dvec3> nearestWalkPoint(const glm::dvec3& p, double maxDistance) const;
    const NodeLocator& locator() const { return m_locator; }

  private:
    const NavGraph* m_graph;
    const EnvironmentModel* m_model;
    NodeLocator m_locator;
    double m_cell;
    double m_maxVertical;
    std::unordered_map<int64_t, std::vector<uint32_t>> m_walkBuckets;
    int64_t key(int64_t ix, int64_t iy) const { return (ix << 32) ^ (iy & 0xffffffff); }
};

} // namespace host
