#pragma once
// Deterministic arithmetic for the simulated scanner: a counter-based random generator, a Gaussian sampler and
// sin/cos/log built from + and × only, so the same seed gives the same bits whatever libm or CPU runs it.

#include <cmath>
#include <cstdint>

namespace scenes::detail {

inline uint64_t mix64(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/// SplitMix64: tiny, fast, passes BigCrush; seeded per (station, column) so threads never share a stream.
class Rng {
  public:
    explicit Rng(uint64_t seed) : m_state(seed) {}
    uint64_t next() { return mix64(m_state += 0x9e3779b97f4a7c15ULL); }
    /// Uniform in [0, 1).
    double uniform() { return double(next() >> 11) * 0x1.0p-53; }
    /// Standard normal by Marsaglia's polar method with detLog.
    double normal();

  private:
    uint64_t m_state;
    double m_spare = 0;
    bool m_hasSpare = false;
};

/// Natural log of x > 0 from frexp and an atanh series (error below 1e-15 relative).
inline double detLog(double x) {
    int e = 0;
    double m = std::frexp(x, &e); // exact: x = m * 2^e, m in [0.5, 1)
    if (m < 0.70710678118654752) m *= 2, e -= 1;
    const double s = (m - 1) / (m + 1), s2 = s * s;
    double term = s, sum = 0;
    for (int k = 1; k <= 41; k += 2) {
        sum += term / k;
        term *= s2;
    }
    return 2 * sum + e * 0.69314718055994530942;
}

/// sin and cos of a in [-2π, 2π] by Taylor series after reduction to [-π/4, π/4].
void detSinCos(double a, double& s, double& c);

inline double Rng::normal() {
    if (m_hasSpare) {
        m_hasSpare = false;
        return m_spare;
    }
    double u, v, q;
    do {
        u = 2 * uniform() - 1;
        v = 2 * uniform() - 1;
        q = u * u + v * v;
    } while (q >= 1 || q == 0);
    const double f = std::sqrt(-2 * detLog(q) / q); // sqrt is exactly rounded by IEEE 754
    m_spare = v * f;
    m_hasSpare = true;
    return u * f;
}

inline void detSinCos(double a, double& s, double& c) {
    constexpr double HALF_PI = 1.57079632679489661923;
    const double k = std::nearbyint(a / HALF_PI);
    const double r = a - k * HALF_PI;
    const double r2 = r * r;
    // Taylor series to r^17 / r^16: |r| <= π/4 keeps the truncation below 1e-17.
    double sn = 0, cs = 0, ts = r, tc = 1;
    for (int n = 1; n <= 17; n += 2) {
        sn += ts;
        cs += tc;
        ts *= -r2 / double((n + 1) * (n + 2));
        tc *= -r2 / double(n * (n + 1));
    }
    const int q = int(((long long)k % 4 + 4) % 4);
    switch (q) {
    case 0:
        s = sn, c = cs;
        break;
    case 1:
        s = cs, c = -sn;
        break;
    case 2:
        s = -sn, c = -cs;
        break;
    default:
        s = -cs, c = sn;
        break;
    }
}

} // namespace scenes::detail
