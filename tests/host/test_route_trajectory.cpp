#include "route/trajectory.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace host;

namespace {

// An L-shaped corridor 1.6 m wide on a floor at z = 0: the leg along +x spans y ∈ [0, 1.6] for x ∈ [0, 10], the leg
// along +y spans x ∈ [8.4, 10] for y ∈ [0, 10]. Clearance is the exact distance to the nearest wall.
class LCorridor : public FreeSpace {
  public:
    static bool inside(double x, double y) {
        return (x >= 0 && x <= 10 && y >= 0 && y <= 1.6) || (x >= 8.4 && x <= 10 && y >= 0 && y <= 10);
    }
    double clearance(const glm::dvec3& p) const override {
        if (!inside(p.x, p.y)) return 0;
        // Distance to the boundary of a union of two boxes: check the box walls that are not shared.
        double dA = (p.x <= 10 && p.y <= 1.6) ? std::min({p.y, 1.6 - p.y, 10 - p.x}) : 0;
        double dB = (p.x >= 8.4) ? std::min({p.x - 8.4, 10 - p.x, 10 - p.y}) : 0;
        double d = std::max(dA, dB);
        // Near the inner corner (8.4, 1.6), the corner point itself is the nearest obstacle.
        if (p.x < 8.4 && p.y < 1.6) d = std::min(d, 1.6 - p.y);
        if (p.x > 8.4 && p.y > 1.6) d = std::min(d, p.x - 8.4);
        if (p.x < 8.4 && p.y > 1.6) d = 0;
        return d;
    }
    std::optional<double> floorHeight(const glm::dvec3& p) const override {
        if (!inside(p.x, p.y)) return std::nullopt;
        return 0.0;
    }
};

// A hall 6 m wide (y ∈ [0, 6]) with a flight rising along a direction `axis` (radians from +x) through the origin
// region: floor at 0 before the first riser, 10 risers of 0.16 m on 0.28 m treads, a floor at 1.6 m after. Clearance
// is the distance to the hall's long walls (the flight is as wide as the hall).
class Flight : public FreeSpace {
  public:
    explicit Flight(double axis) : c(std::cos(axis)), s(std::sin(axis)) {}
    double along(const glm::dvec3& p) const { return c * (p.x - 5) + s * (p.y - 3); }
    double clearance(const glm::dvec3& p) const override {
        return p.x < 0 || p.x > 10 || p.y < 0 || p.y > 6 ? 0 : std::min(p.y, 6 - p.y);
    }
    std::optional<double> floorHeight(const glm::dvec3& p) const override {
        if (p.x < 0 || p.x > 10 || p.y < 0 || p.y > 6) return std::nullopt;
        const double u = along(p) + 1.4; // the first riser 1.4 m before the hall's centre
        const double k = std::clamp(std::floor(u / 0.28) + 1, 0.0, 10.0);
        const double z = u < 0 ? 0.0 : 0.16 * k;
        if (std::abs(z - p.z) > 0.25) return std::nullopt; // the layer asked for, within a step
        return z;
    }
    double c, s;
};

} // namespace

// A flight is walked straight up its axis, whatever line the graph's waypoints take across it; the walker turns on
// the floor before and after.
TEST(Trajectory, WalksAFlightStraightUpItsAxis) {
    for (double axisDeg : {0.0, 20.0}) {
        const double axis = axisDeg * 3.14159265358979323846 / 180;
        Flight space(axis);
        Context ctx;
        // Waypoints that cross the flight on a diagonal, from low on one side to high on the other.
        std::vector<glm::dvec3> wp;
        for (int i = 0; i <= 8; ++i) {
            glm::dvec3 p(1.0 + i, 1.5 + 0.35 * i, 0);
            p.z = 0;
            for (int it = 0; it < 12; ++it)
                if (const auto z = space.floorHeight(p))
                    p.z = *z;
                else
                    p.z += 0.16;
            wp.push_back(p);
        }
        auto r = optimiseTrajectory(ctx, TrajectoryConfig{}, wp, space);
        ASSERT_TRUE(r.ok()) << r.error().message;
        const Trajectory& t = *r;
        double worst = 0;
        int onFlight = 0;
        for (size_t i = 1; i + 1 < t.floor.size(); ++i) {
            const double u = space.along(t.floor[i]) + 1.4;
            if (u < 0.1 || u > 2.7) continue; // on the flight, clear of its first and last riser
            const glm::dvec3 d = t.floor[i + 1] - t.floor[i - 1];
            worst = std::max(worst, std::abs(std::remainder(std::atan2(d.y, d.x) - axis, 2 * 3.14159265358979323846)));
            ++onFlight;
        }
        EXPECT_GT(onFlight, 20) << axisDeg;
        EXPECT_LT(worst * 180 / 3.14159265358979323846, 1.0) << "axis " << axisDeg << "°";
    }
}

TEST(Trajectory, KeepsClearOfWallsAndIsCurvatureContinuous) {
    LCorridor space;
    Context ctx;
    TrajectoryConfig cfg;
    // Waypoints that cut the corner close to the inner wall, as a graph path through a corner node might.
    std::vector<glm::dvec3> wp{{0.5, 0.8, 0}, {8.3, 0.5, 0}, {9.2, 1.5, 0}, {9.2, 9.5, 0}};
    auto r = optimiseTrajectory(ctx, cfg, wp, space);
    ASSERT_TRUE(r.ok()) << r.error().message;
    const Trajectory& t = *r;
    ASSERT_GT(t.points.size(), 100u);
    const double required = cfg.bodyHalfWidth + cfg.margin;
    for (size_t i = 0; i < t.points.size(); ++i) {
        // The corridor is 1.6 m wide, so the full 0.35 m is always possible except at the very ends.
        EXPECT_GE(t.clearance[i] + 0.02, std::min(required, t.promised[i])) << "point " << i;
        EXPECT_NEAR(t.points[i].z, cfg.pelvisHeight, 1e-9);
    }
    EXPECT_GE(t.minClearance, 0.30) << "2 cm grace for the final spline resampling";
    // Curvature continuity: neighbouring samples differ little (a polyline would jump to infinity at corners).
    double maxJump = 0, maxCurv = 0;
    for (size_t i = 1; i < t.curvature.size(); ++i) {
        maxJump = std::max(maxJump, std::abs(t.curvature[i] - t.curvature[i - 1]));
        maxCurv = std::max(maxCurv, std::abs(t.curvature[i]));
    }
    EXPECT_LT(maxCurv, 5.0) << "no kink tighter than a 0.2 m radius";
    EXPECT_LT(maxJump, 1.0);
    EXPECT_GT(t.length, 15.0);
    EXPECT_LT(t.length, 19.0);
}

TEST(Trajectory, BadInputIsRejected) {
    LCorridor space;
    Context ctx;
    TrajectoryConfig cfg;
    EXPECT_FALSE(optimiseTrajectory(ctx, cfg, {{1, 1, 0}}, space).ok());
    EXPECT_FALSE(optimiseTrajectory(ctx, cfg, {{1, 1, 0}, {NAN, 1, 0}}, space).ok());
    cfg.spacing = 0;
    EXPECT_FALSE(optimiseTrajectory(ctx, cfg, {{1, 1, 0}, {2, 1, 0}}, space).ok());
}

TEST(CubicSpline, InterpolatesAndHasContinuousSecondDerivative) {
    CubicSpline1D s({0, 1, 2, 3}, {0, 1, 0, 1});
    EXPECT_NEAR(s(1), 1, 1e-12);
    EXPECT_NEAR(s(2), 0, 1e-12);
    EXPECT_NEAR(s.second(0), 0, 1e-12) << "natural end";
    EXPECT_NEAR(s.second(1 - 1e-9), s.second(1 + 1e-9), 1e-6);
}
