#pragma once
// Small splines of the micro level: a cubic spline with given end slopes
// (clamped) through a handful of knots, and the slope of a local least-squares
// cubic fit (how the method estimates angular velocities at a step's ends).

#include <array>
#include <vector>

namespace host {

/// Cubic spline through (t_i, y_i), t strictly increasing (2 to 16 knots), with
/// y'(t_0) = slope0 and y'(t_n) = slope1. C2 inside; evaluates outside the
/// knots by the end cubics.
class ClampedSpline {
  public:
    static constexpr int MAX_KNOTS = 16;
    ClampedSpline() = default;
    ClampedSpline(const double* t, const double* y, int n, double slope0, double slope1);
    double value(double t) const;
    double slope(double t) const;

  private:
    int segment(double t) const;
    int m_n = 0;
    std::array<double, MAX_KNOTS> m_t{}, m_y{}, m_m{}; // m: second derivatives at the knots
};

/// Slope at x = 0 of the least-squares cubic through (x_i, y_i), x_i = (i -
/// (n-1)) * h for the n samples ending at x = 0 (the most recent last). n in
/// [2, 16]; with n < 4 the fit drops to the highest degree n allows.
double cubicFitSlopeAtEnd(const double* y, int n, double h);
/// The same for samples that start at x = 0 (x_i = i * h), slope at x = 0.
double cubicFitSlopeAtStart(const double* y, int n, double h);

} // namespace host
