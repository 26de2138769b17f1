#include "walk/spline.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace host {

ClampedSpline::ClampedSpline(const double* t, const double* y, int n, double slope0, double slope1) {
    assert(n >= 2 && n <= MAX_KNOTS);
    m_n = n;
    for (int i = 0; i < n; ++i) m_t[size_t(i)] = t[i], m_y[size_t(i)] = y[i];
    // Tridiagonal system for the second derivatives (Thomas algorithm), clamped
    // ends.
    std::array<double, MAX_KNOTS> a{}, b{}, c{}, d{};
    for (int i = 0; i < n; ++i) {
        if (i == 0) {
            const double h = t[1] - t[0];
            b[0] = h / 3, c[0] = h / 6, d[0] = (y[1] - y[0]) / h - slope0;
        } else if (i == n - 1) {
            const double h = t[i] - t[i - 1];
            a[size_t(i)] = h / 6, b[size_t(i)] = h / 3, d[size_t(i)] = slope1 - (y[i] - y[i - 1]) / h;
        } else {
            const double h0 = t[i] - t[i - 1], h1 = t[i + 1] - t[i];
            a[size_t(i)] = h0 / 6, b[size_t(i)] = (h0 + h1) / 3, c[size_t(i)] = h1 / 6;
            d[size_t(i)] = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
        }
    }
    for (int i = 1; i < n; ++i) {
        const double w = a[size_t(i)] / b[size_t(i - 1)];
        b[size_t(i)] -= w * c[size_t(i - 1)];
        d[size_t(i)] -= w * d[size_t(i - 1)];
    }
    m_m[size_t(n - 1)] = d[size_t(n - 1)] / b[size_t(n - 1)];
    for (int i = n - 2; i >= 0; --i) m_m[size_t(i)] = (d[size_t(i)] - c[size_t(i)] * m_m[size_t(i + 1)]) / b[size_t(i)];
}

int ClampedSpline::segment(double t) const {
    int i = 0;
    while (i + 2 < m_n && t > m_t[size_t(i + 1)]) ++i;
    return i;
}

double ClampedSpline::value(double t) const {
    if (m_n == 0) return 0;
    const int i = segment(t);
    const double t0 = m_t[size_t(i)], t1 = m_t[size_t(i + 1)], h = t1 - t0;
    const double A = (t1 - t) / h, B = (t - t0) / h;
    return A * m_y[size_t(i)] + B * m_y[size_t(i + 1)] +
           ((A * A * A - A) * m_m[size_t(i)] + (B * B * B - B) * m_m[size_t(i + 1)]) * h * h / 6;
}

double ClampedSpline::slope(double t) const {
    if (m_n == 0) return 0;
    const int i = segment(t);
    const double t0 = m_t[size_t(i)], t1 = m_t[size_t(i + 1)], h = t1 - t0;
    const double A = (t1 - t) / h, B = (t - t0) / h;
    return (m_y[size_t(i + 1)] - m_y[size_t(i)]) / h +
           (-(3 * A * A - 1) * m_m[size_t(i)] + (3 * B * B - 1) * m_m[size_t(i + 1)]) * h / 6;
}

namespace {

// Least-squares polynomial of degree deg through (x_i, y_i); returns the
// coefficient of x (the slope at 0).
double polySlopeAtZero(const double* x, const double* y, int n, int deg) {
    const int m = deg + 1;
    double A[4][5] = {};
    for (int i = 0; i < n; ++i) {
        double p[4] = {1, x[i], x[i] * x[i], x[i] * x[i] * x[i]};
        for (int r = 0; r < m; ++r) {
            for (int c = 0; c < m; ++c) A[r][c] += p[r] * p[c];
            A[r][m] += p[r] * y[i];
        }
    }
    for (int col = 0; col < m; ++col) { // Gauss-Jordan with partial pivoting
        int piv = col;
        for (int r = col + 1; r < m; ++r)
            if (std::abs(A[r][col]) > std::abs(A[piv][col])) piv = r;
        for (int c = 0; c <= m; ++c) std::swap(A[col][c], A[piv][c]);
        if (std::abs(A[col][col]) < 1e-300) return 0;
        for (int r = 0; r < m; ++r) {
            if (r == col) continue;
            const double f = A[r][col] / A[col][col];
            for (int c = col; c <= m; ++c) A[r][c] -= f * A[col][c];
        }
    }
    return deg >= 1 ? A[1][m] / A[1][1] : 0;
}

// The fitted slope is linear in the samples: slope = Σ w_i y_i / h, with weights that depend only on n (and on
// which end). They are the fits of the unit samples, computed once.
struct FitWeights {
    double end[17][16] = {}, start[17][16] = {};
    FitWeights() {
        for (int n = 2; n <= 16; ++n) {
            double xe[16], xs[16];
            for (int i = 0; i < n; ++i) xe[i] = double(i - (n - 1)), xs[i] = double(i);
            for (int k = 0; k < n; ++k) {
                double e[16] = {};
                e[k] = 1;
                end[n][k] = polySlopeAtZero(xe, e, n, std::min(3, n - 1));
                start[n][k] = polySlopeAtZero(xs, e, n, std::min(3, n - 1));
            }
        }
    }
};
const FitWeights& fitWeights() {
    static const FitWeights w;
    return w;
}

double weighted(const double* w, const double* y, int n, double h) {
    double s = 0;
    for (int i = 0; i < n; ++i) s += w[i] * y[i];
    return s / h;
}

} // namespace

double cubicFitSlopeAtEnd(const double* y, int n, double h) {
    n = std::clamp(n, 0, 16);
    if (n < 2) return 0;
    return weighted(fitWeights().end[n], y, n, h);
}

double cubicFitSlopeAtStart(const double* y, int n, double h) {
    n = std::clamp(n, 0, 16);
    if (n < 2) return 0;
    return weighted(fitWeights().start[n], y, n, h);
}

} // namespace host
