#pragma once
// Free space as the trajectory optimiser sees it, from a navigation graph and its environment model.
//
// Clearance: every node's cylinder is free of obstacles, so a point p inside the cylinder of node v is at least
// r(v) − |p − c(v)| from any obstacle. The largest such bound over the nodes at p's level is a conservative
// clearance: the trajectory's promise, checked against it, holds against the true walls too. It grows fastest
// towards the centre of the node that gives it, which is the ascent direction the optimiser climbs.
// Floor height: the median height of the walk-surface points within one cell of p horizontally and within the step
// height of the level asked for, so the pelvis follows stair treads and thresholds as scanned.
//
// Both lookups run for every trajectory point, so the object keeps its own flat indices (built once): the node
// discs of each 0.5 m bucket and the walk points of each cell, packed contiguously, so that a query allocates
// nothing and reads a few cache lines.

#include "model/environment_model.h"
#include "navgraph/navgraph.h"
#include "route/trajectory.h"

#include <cmath>
#include <cstdint>
#include <vector>

namespace host {

class GraphFreeSpace : public FreeSpace {
  public:
    /// Both must outlive this object. `cell` (m) is the walk-point radius of floorHeight (0: 2 × voxel size).
    GraphFreeSpace(const NavGraph& graph, const EnvironmentModel& model, double cell = 0);

    double clearance(const glm::dvec3& p) const override;
    double clearanceAscent(const glm::dvec3& p, glm::dvec3& direction) const override;
    std::optional<double> floorHeight(const glm::dvec3& p) const override;
    /// The walk-surface point nearest p (3D) within maxDistance (m), or nullopt.
    std::optional<glm::dvec3> nearestWalkPoint(const glm::dvec3& p, double maxDistance) const;
    const NodeLocator& locator() const { return m_locator; }

  private:
    /// A regular 2D bucket grid over a bounding box with its items in compressed rows (bucket-major, row by row, so
    /// a run of buckets along x is one contiguous range of items).
    struct BucketGrid {
        double minX = 0, minY = 0, size = 1;
        int64_t nx = 0, ny = 0;
        std::vector<uint32_t> start; ///< nx × ny + 1
        /// Bucket column and row of a finite coordinate, clamped to [-1, n] so that far points cannot overflow.
        int64_t ix(double x) const { return index((x - minX) / size, nx); }
        int64_t iy(double y) const { return index((y - minY) / size, ny); }
        static int64_t index(double u, int64_t n) {
            return u < -1.0 ? -1 : u >= static_cast<double>(n) ? n : static_cast<int64_t>(std::floor(u));
        }
    };
    struct Disc {
        float x, y, z, r;
    };
    struct WalkPoint {
        float x, y, z;
    };

    const NavGraph* m_graph;
    NodeLocator m_locator;
    double m_cell;
    double m_maxVertical;
    BucketGrid m_discGrid;
    std::vector<Disc> m_discs; ///< per bucket, the nodes whose cylinder overlaps it
    BucketGrid m_walkGrid;
    std::vector<WalkPoint> m_walk; ///< per bucket, the walk points in it
};

} // namespace host
