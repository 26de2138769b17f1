#pragma once
// The macro level's pelvis trajectory S^O: a smooth curve through a chosen graph path that keeps clear of walls.
//
// Optimisation (documented in docs/design/route.md): the path's floor points are resampled every `bandSpacing` m;
// points closer to a wall than bodyHalfWidth + margin climb the clearance gradient (targets); the band is then the
// exact minimiser of Σ w|x − target|² + Σ |second difference|² (a pentadiagonal solve; the weight sets a smoothing
// length), and any point that would come closer to a wall than it promises — min(required, what the path allowed
// there) — is pinned to its target and the system solved again. The band is interpolated by a natural cubic spline
// in arc length (C2, so curvature is continuous) and resampled uniformly; z follows the walk surface under each point
// plus the pelvis height, lightly smoothed so that the pelvis rises steadily on stairs.

#include "core/context.h"
#include "core/result.h"

#include <glm/vec3.hpp>

#include <optional>
#include <vector>

namespace host {

/// What the optimiser asks of free space. Implemented by the navigation graph's layers.
class FreeSpace {
  public:
    virtual ~FreeSpace() = default;
    /// Horizontal distance (metres) from p to the nearest obstacle on the walk layer nearest p; ≤ 0 off the layer.
    virtual double clearance(const glm::dvec3& p) const = 0;
    /// The clearance at p, and in `direction` the unit horizontal direction in which it grows fastest (zero where it
    /// does not grow). The default differentiates clearance() by central differences over 2 cm; an implementation
    /// that knows its gradient should say so, since the optimiser asks for it at every point it moves.
    virtual double clearanceAscent(const glm::dvec3& p, glm::dvec3& direction) const;
    /// Height (metres, local) of the walk surface under p on the layer nearest p.z, or nullopt where there is none.
    virtual std::optional<double> floorHeight(const glm::dvec3& p) const = 0;
};

struct TrajectoryConfig {
    double pelvisHeight = 0.95;   ///< metres above the walk surface, (0, 2]
    double bodyHalfWidth = 0.25;  ///< metres, half the shoulder width, [0, 1]
    double margin = 0.10;         ///< metres kept beyond the half-width where the passage allows, [0, 1]
    double spacing = 0.10;        ///< metres between output points, [0.01, 1]
    double bandSpacing = 0.20;    ///< metres between elastic-band points, [spacing, 1]
    double smoothingLength = 1.0; ///< metres over which the path is smoothed, [0.05, 20]
    int pushSteps = 8;            ///< gradient steps that move a point away from a wall, [0, 100]
};

struct Trajectory {
    std::vector<glm::dvec3> points; ///< pelvis positions (local metres)
    std::vector<glm::dvec3> floor;  ///< the walk-surface point under each pelvis position
    std::vector<double> clearance;  ///< metres from each floor point to the nearest obstacle
    std::vector<double> promised;   ///< per point: min(bodyHalfWidth + margin, clearance the path itself had)
    std::vector<double> curvature;  ///< 1/m, horizontal
    double length = 0;              ///< metres, horizontal arc length
    double minClearance = 0;        ///< metres, over all points
};

/// `waypoints` are floor points (start, node centres, goal), at least two, finite.
Result<Trajectory> optimiseTrajectory(Context& ctx, const TrajectoryConfig& cfg,
                                      const std::vector<glm::dvec3>& waypoints, const FreeSpace& space);

/// Natural cubic spline through (t_i, y_i), t strictly increasing; evaluates value at t (clamped to the range).
class CubicSpline1D {
  public:
    CubicSpline1D() = default;
    CubicSpline1D(std::vector<double> t, std::vector<double> y);
    double operator()(double t) const;
    double derivative(double t) const;
    double second(double t) const;
    /// Value, first and second derivative at t (clamped to the range). `segment` is a search hint that is updated:
    /// start it at 0 and evaluate at increasing t, and the whole sweep costs O(knots + samples).
    struct Sample {
        double value, first, second;
    };
    Sample sample(double t, size_t& segment) const;

  private:
    size_t segment(double t) const;
    std::vector<double> m_t, m_y, m_m; // m = second derivatives at knots
};

} // namespace host
