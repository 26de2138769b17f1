#pragma once
// Walk-surface points for the micro level: a 2-D grid over the walk-flagged
// points of an environment model (read-only, shareable) and a query object that
// owns its scratch memory (one per walking DHM or thread).
//
// The grid bins the walk points by their horizontal position (cells of
// `cellSize` metres, compressed-row layout), so a cylinder or a disc query
// visits only the cells it overlaps. Heights stay as the points give them: a
// query's vertical window picks the layer (a floor, a stair tread, a threshold
// top) and ignores others above or below.

#include "core/result.h"
#include "model/environment_model.h"

#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

namespace host {

class WalkPointGrid {
  public:
    /// Bins the points with isWalk set. cellSize in metres, [0.01, 1]; 0 picks 2
    /// voxels (at least 5 cm). BadInput: the model has no walk points, its arrays
    /// differ in length, or cellSize is out of range.
    static Result<WalkPointGrid> build(const EnvironmentModel& model, double cellSize = 0);

    size_t size() const { return m_points.size(); }
    double cellSize() const { return m_cell; }
    /// The model's voxel (m): the spacing of its walk points.
    double voxelSize() const { return m_voxel; }
    const glm::vec3& point(uint32_t i) const { return m_points[i]; }
    /// Calls fn(index) for every walk point with horizontal distance < radius
    /// from (x, y) and z in [zMin, zMax].
    template <class Fn>
    void forEachInCylinder(double x, double y, double radius, double zMin, double zMax, Fn&& fn) const;
    /// Calls fn(index) for every walk point in the horizontal rectangle centred at (x, y) with half-extents
    /// `halfAlong` along the unit horizontal (fx, fy) and `halfAcross` across it, z in [zMin, zMax]. It visits only
    /// the cells the rectangle overlaps: a long thin strip costs its own area, not that of the disc around it.
    template <class Fn>
    void forEachInStrip(double x, double y, double fx, double fy, double halfAlong, double halfAcross, double zMin,
                        double zMax, Fn&& fn) const;

    /// The highest z of the walk points in horizontal reach < radius of (x, y) with z in [zMin, zMax], or -inf where
    /// there is none. A cell whose highest point is no higher than the best so far is not searched.
    double highestInCylinder(double x, double y, double radius, double zMin, double zMax) const;

  private:
    /// Calls fn(c) for each cell c of the bounding box of the disc of `radius` about (x, y), row by row.
    template <class Fn> void forEachCellInDisc(double x, double y, double radius, Fn&& fn) const;

    double m_cell = 0.05;
    double m_voxel = 0;
    double m_x0 = 0, m_y0 = 0;
    int m_nx = 0, m_ny = 0;
    std::vector<uint32_t> m_start;   // m_nx * m_ny + 1 offsets into m_points
    std::vector<glm::vec3> m_points; // walk points sorted by cell (local metres)
    std::vector<float> m_cellTop;    // per cell, its points' highest z (-inf where it has none)
};

/// Where the footprint search looks, and how it splits the points it finds.
/// A gap in the scanned walk surface is a place with no walk point within this radius (metres) of it: wider than the
/// sampling of a sparse scan's lines on a ramp (0.1-0.25 m apart at the ramps preset's density), narrower than a
/// scanner's blind disc.
inline constexpr double GAP_RADIUS = 0.2;

struct FootprintSearchConfig {
    double radius = 0.10;         ///< metres, radius of the vertical search cylinder, (0, 1]
    double stepUp = 0.25;         ///< metres above the reference height the cylinder reaches, [0, 1]
    double stepDown = 0.25;       ///< metres below, [0, 1]
    double clusterGap = 0.008;    ///< metres: points whose heights differ by more
                                  ///< than this split into subsets, > 0
    double flatTolerance = 0.008; ///< metres: the sole counts as resting on one
                                  ///< subset when heights under it differ less
    double shiftStep = 0.04;      ///< metres between alternative centres along the
                                  ///< walking direction, > 0
    int maxShifts = 6;            ///< alternatives tried on either side when the sole would
                                  ///< not rest flat, [0, 50]
    /// Where no centre lets the sole rest flat: true takes the nearest centre whose sole samples span no more than
    /// flatTolerance, those over no walk points aside (a sole that failed over a hole only), before the step's own
    /// centre; false (a ramp, where no sole spans so little) takes the step's own centre's largest subset.
    bool levelFallback = true;
};

struct FootprintCandidate {
    glm::dvec3 centroid{0.0}; ///< x_f: centroid of the chosen subset (local metres)
    uint32_t pointsInCylinder = 0;
    uint32_t pointsInSubset = 0;
    int subsets = 0;  ///< height subsets found in the cylinder
    double shift = 0; ///< metres the centre was moved along the walking direction
                      ///< so that the sole rests flat
    bool flat = true; ///< false: no alternative let the sole rest flat; the best
                      ///< subset was taken anyway
};

/// The query object: the footprint search (A6) and surface heights under a
/// point. Not thread-safe; cheap to copy.
class WalkPointQuery {
  public:
    explicit WalkPointQuery(const WalkPointGrid& grid) : m_grid(&grid) {}
    const WalkPointGrid& grid() const { return *m_grid; }

    /// The subset with the most points inside the cylinder centred at `centre`
    /// (horizontal) within the height window around centre.z; x_f is its
    /// centroid. The sole (heel at x_f, `footLength` along `forward`) is checked
    /// against the points under it; when it would straddle two heights the centre
    /// moves along `forward` in steps of shiftStep (nearest first). nullopt when
    /// the cylinder holds no walk point at any of the tried centres.
    std::optional<FootprintCandidate> searchFootprint(const glm::dvec3& centre, const glm::dvec3& forward,
                                                      double footLength, const FootprintSearchConfig& cfg);

    /// Height of the highest walk point within `radius` horizontally of p with z
    /// in [p.z - below, p.z + above]; nullopt when there is none.
    std::optional<double> surfaceHeight(const glm::dvec3& p, double radius, double below, double above) const;
    /// The walk metrics' look-up of the ground under a sole point p (computeWalkMetrics): the highest walk point
    /// within CONTACT_RADIUS (3 cm) of p, from CONTACT_BELOW (0.3 m) below it to CONTACT_ABOVE (0.15 m) above. The
    /// walker's contact tests that must agree with the metrics use this one.
    static constexpr double CONTACT_RADIUS = 0.03, CONTACT_BELOW = 0.3, CONTACT_ABOVE = 0.15;
    std::optional<double> contactHeight(const glm::dvec3& p) const {
        return surfaceHeight(p, CONTACT_RADIUS, CONTACT_BELOW, CONTACT_ABOVE);
    }
    /// Height of the local walk surface at p's horizontal position: where a walk point lies within `radius` of p
    /// (z in [p.z - below, p.z + above]), the plane fitted to the top layer of the walk points within
    /// max(radius, 1.5 voxels, 10 cm), evaluated at p.x, p.y (never above the highest point within `radius`), so that a
    /// slope reads its own height under p rather than the highest point near it (5 mm above the plane 3 cm up a 1:6
    /// slope). On a level surface (the plane tilted under 2.5°) and where the plane does not fit (fewer than three
    /// points, all on a line, tilted over 20°, points more than 4 mm off it, or the highest point near p higher above
    /// it than the slope explains: an edge or a step, or the plane over twice the disc sloped otherwise: a tilted
    /// patch of a level floor) it is the highest point within `radius` (surfaceHeight). nullopt when there is none.
    std::optional<double> localSurfaceHeight(const glm::dvec3& p, double radius, double below, double above) const;
    /// The same where surfaceHeight(p, radius, below, above) is known already (`top`): it is not searched again.
    double localSurfaceHeight(const glm::dvec3& p, double radius, double below, double above, double top) const;
    /// Height of the walk point horizontally nearest p within `radius`, with z in [p.z - below, p.z + above];
    /// nullopt when there is none.
    std::optional<double> nearestHeight(const glm::dvec3& p, double radius, double below, double above) const;

    /// Median height of the walk points in the horizontal rectangle centred at p with half-extents `halfAlong` along
    /// the unit horizontal `forward` and `halfAcross` across it, with z in [p.z - below, p.z + above], and how many
    /// there are (`count`); nullopt when there is none.
    std::optional<double> stripHeight(const glm::dvec3& p, const glm::dvec3& forward, double halfAlong,
                                      double halfAcross, double below, double above, int* count = nullptr) const;

  private:
    std::optional<FootprintCandidate> searchAt(const glm::dvec3& centre, const FootprintSearchConfig& cfg);

    const WalkPointGrid* m_grid;
    std::vector<float> m_heights;       // scratch
    mutable std::vector<float> m_strip; // scratch of stripHeight
    std::vector<glm::vec3> m_found;
};

template <class Fn> void WalkPointGrid::forEachCellInDisc(double x, double y, double radius, Fn&& fn) const {
    if (m_nx == 0) return;
    const int i0 = std::max(0, int(std::floor((x - radius - m_x0) / m_cell)));
    const int i1 = std::min(m_nx - 1, int(std::floor((x + radius - m_x0) / m_cell)));
    const int j0 = std::max(0, int(std::floor((y - radius - m_y0) / m_cell)));
    const int j1 = std::min(m_ny - 1, int(std::floor((y + radius - m_y0) / m_cell)));
    for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) fn(size_t(j) * size_t(m_nx) + size_t(i));
}

template <class Fn>
void WalkPointGrid::forEachInCylinder(double x, double y, double radius, double zMin, double zMax, Fn&& fn) const {
    const double r2 = radius * radius;
    forEachCellInDisc(x, y, radius, [&](size_t c) {
        for (uint32_t k = m_start[c]; k < m_start[c + 1]; ++k) {
            const glm::vec3& p = m_points[k];
            const double dx = double(p.x) - x, dy = double(p.y) - y;
            if (dx * dx + dy * dy < r2 && double(p.z) >= zMin && double(p.z) <= zMax) fn(k);
        }
    });
}

template <class Fn>
void WalkPointGrid::forEachInStrip(double x, double y, double fx, double fy, double halfAlong, double halfAcross,
                                   double zMin, double zMax, Fn&& fn) const {
    if (m_nx == 0) return;
    // The rectangle's corners, in order around it.
    const double ax = fx * halfAlong, ay = fy * halfAlong, bx = -fy * halfAcross, by = fx * halfAcross;
    const double cx[4] = {x + ax + bx, x + ax - bx, x - ax - bx, x - ax + bx};
    const double cy[4] = {y + ay + by, y + ay - by, y - ay - by, y - ay + by};
    const double yLo = std::min({cy[0], cy[1], cy[2], cy[3]}), yHi = std::max({cy[0], cy[1], cy[2], cy[3]});
    const int j0 = std::max(0, int(std::floor((yLo - m_y0) / m_cell)));
    const int j1 = std::min(m_ny - 1, int(std::floor((yHi - m_y0) / m_cell)));
    constexpr double PAD = 1e-7; // metres: rounding never drops a cell the rectangle touches
    for (int j = j0; j <= j1; ++j) {
        // The x extent of the rectangle within this row of cells: over its edges clipped to the row's band.
        const double bandLo = std::max(yLo, m_y0 + j * m_cell) - PAD,
                     bandHi = std::min(yHi, m_y0 + (j + 1) * m_cell) + PAD;
        double xLo = 1e300, xHi = -1e300;
        for (int e = 0; e < 4; ++e) {
            const double x0 = cx[e], y0 = cy[e], x1 = cx[(e + 1) % 4], y1 = cy[(e + 1) % 4];
            double t0 = 0, t1 = 1;
            if (y1 != y0) {
                const double ta = (bandLo - y0) / (y1 - y0), tb = (bandHi - y0) / (y1 - y0);
                t0 = std::max(0.0, std::min(ta, tb)), t1 = std::min(1.0, std::max(ta, tb));
                if (t0 > t1) continue;
            } else if (y0 < bandLo || y0 > bandHi) {
                continue;
            }
            const double xa = x0 + t0 * (x1 - x0), xb = x0 + t1 * (x1 - x0);
            xLo = std::min({xLo, xa, xb}), xHi = std::max({xHi, xa, xb});
        }
        if (xLo > xHi) continue;
        const int i0 = std::max(0, int(std::floor((xLo - PAD - m_x0) / m_cell)));
        const int i1 = std::min(m_nx - 1, int(std::floor((xHi + PAD - m_x0) / m_cell)));
        for (int i = i0; i <= i1; ++i) {
            const size_t c = size_t(j) * size_t(m_nx) + size_t(i);
            for (uint32_t k = m_start[c]; k < m_start[c + 1]; ++k) {
                const glm::vec3& p = m_points[k];
                const double dx = double(p.x) - x, dy = double(p.y) - y;
                if (std::abs(dx * fx + dy * fy) <= halfAlong && std::abs(dy * fx - dx * fy) <= halfAcross &&
                    double(p.z) >= zMin && double(p.z) <= zMax)
                    fn(k);
            }
        }
    }
}

/// A flat walk surface for tests and the validation: a square grid of walk
/// points with +Z normals covering [xMin, xMax] × [yMin, yMax] at height z,
/// `spacing` metres apart (a real input to the footprint search).
EnvironmentModel flatWalkPlane(double xMin, double xMax, double yMin, double yMax, double z, double spacing);

} // namespace host
