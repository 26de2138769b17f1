#pragma once
// Internal to host/model: the normal of a 3×3 covariance (eigenvector of its smallest eigenvalue), closed form so the
// GLSL kernel can run the same steps: eigenvalues by the trigonometric method, the eigenvector as the largest cross
// product of two rows of (A − λ_min I), refined by Rayleigh-quotient steps. In float the method's acos and cos are
// polynomials (trigCubicRoots), which the eight-voxel form (normals_lanes_fit.cpp) evaluates with the same operations,
// so both stay equal bit for bit without a library call per lane.

#include "shaders/shared/voxel_model.h"

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <cmath>
#include <type_traits>

namespace host::pca {

/// Least λmid − λmin (of the unit trace) for a defined normal: the value shaders/voxel_pca.comp uses.
constexpr float MIN_SEPARATION = shaders::VOXEL_MIN_SEPARATION;

/// The coefficients of trigCubicRoots' polynomials: acos(x) ≈ √(1 − x) · Σ ACOS[k] xᵏ on [0, 1] (Abramowitz and Stegun
/// 4.4.46, |error| ≤ 2·10⁻⁸), cos φ and sin φ / φ as Taylor series in φ² on [0, π/3] (truncation below 10⁻¹¹).
constexpr float ACOS[8] = {1.5707963050f, -0.2145988016f, 0.0889789874f, -0.0501743046f,
                           0.0308918810f, -0.0170881256f, 0.0066700901f, -0.0012624911f};
constexpr float COS[7] = {1.f, -1.f / 2, 1.f / 24, -1.f / 720, 1.f / 40320, -1.f / 3628800, 1.f / 479001600};
constexpr float SIN[7] = {1.f, -1.f / 6, 1.f / 120, -1.f / 5040, 1.f / 362880, -1.f / 39916800, 1.f / 6227020800.f};
constexpr float PI = 3.14159265358979f, HALF_SQRT3 = 0.866025403784439f;

/// With φ = acos(r) / 3 (r in [−1, 1]): cos φ and cos(φ + 2π/3) = −cos φ / 2 − (√3 / 2) sin φ, the two cosines of
/// the trigonometric eigenvalue method, within a few float ulps of the library's acos and cos. Every operation is a
/// separate float multiplication or addition in this order (no FMA): normals_lanes_fit.cpp repeats them lane by lane.
inline void trigCubicRoots(float r, float& cosPhi, float& cosPhiThird) {
    const float ax = std::abs(r);
    float poly = ACOS[7];
    for (int k = 6; k >= 0; --k) poly = poly * ax + ACOS[k];
    const float half = std::sqrt(1.f - ax) * poly;        // acos(|r|)
    const float phi = (r < 0.f ? PI - half : half) / 3.f; // in [0, π/3]
    const float phi2 = phi * phi;
    float c = COS[6], sn = SIN[6];
    for (int k = 5; k >= 0; --k) {
        c = c * phi2 + COS[k];
        sn = sn * phi2 + SIN[k];
    }
    cosPhi = c;
    cosPhiThird = -0.5f * c - HALF_SQRT3 * (sn * phi);
}

/// cov = {xx, xy, xz, yy, yz, zz}. Returns false (n unchanged) when the smallest eigenvalue is not separated from the
/// middle one by MIN_SEPARATION (an isotropic blob or a thick line has no plane) or when the middle eigenvalue is below
/// `minSpread` of the trace (a line, such as one scan ring at a grazing angle, has no plane either). `variation`
/// receives λmin / (λ1 + λ2 + λ3) (as nᵀ A n / trace).
template <class T> bool smallestEigenvector(const T cov[6], glm::vec<3, T>& n, T minSpread, T* variation = nullptr) {
    const T trace = cov[0] + cov[3] + cov[5];
    if (!(trace > T(0))) return false;
    // Scale to unit trace so the thresholds are relative.
    const T a00 = cov[0] / trace, a01 = cov[1] / trace, a02 = cov[2] / trace, a11 = cov[3] / trace,
            a12 = cov[4] / trace, a22 = cov[5] / trace;
    const T p1 = a01 * a01 + a02 * a02 + a12 * a12;
    const T q = T(1) / T(3);
    const T p2 = (a00 - q) * (a00 - q) + (a11 - q) * (a11 - q) + (a22 - q) * (a22 - q) + T(2) * p1;
    if (p2 < T(1e-12)) return false;
    const T p = std::sqrt(p2 / T(6));
    const T b00 = (a00 - q) / p, b11 = (a11 - q) / p, b22 = (a22 - q) / p, b01 = a01 / p, b02 = a02 / p, b12 = a12 / p;
    T r = T(0.5) * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02));
    r = r < T(-1) ? T(-1) : (r > T(1) ? T(1) : r);
    T cosPhi, cosPhiThird; // cos φ and cos(φ + 2π/3), φ = acos(r) / 3
    if constexpr (std::is_same_v<T, float>) {
        trigCubicRoots(r, cosPhi, cosPhiThird);
    } else {
        const T phi = std::acos(r) / T(3);
        cosPhi = std::cos(phi);
        cosPhiThird = std::cos(phi + T(2.0943951023931957));
    }
    const T lMax = q + T(2) * p * cosPhi;
    const T lMin = q + T(2) * p * cosPhiThird;
    const T lMid = T(1) - lMax - lMin;
    // The smallest eigenvector turns by about δA / (λmid − λmin) under a perturbation δA, and acos loses precision as
    // the two eigenvalues meet (r → −1): below a gap of 1 % of the trace the direction is noise (a thick line, a blob),
    // which float and double would resolve differently.
    if (lMid - lMin < T(MIN_SEPARATION) || lMid < minSpread) return false;
    // The eigenvector as the largest cross product of two rows of (A − λI), then twice λ ← nᵀAn (the Rayleigh
    // quotient, whose error is the square of n's) and again: acos's error in λmin (large in float on some GPUs, and
    // amplified by 1 / (λmid − λmin) in n) is gone after the two steps, so float and double agree.
    T lambda = lMin;
    for (int step = 0; step < 3; ++step) {
        const glm::vec<3, T> r0(a00 - lambda, a01, a02), r1(a01, a11 - lambda, a12), r2(a02, a12, a22 - lambda);
        const glm::vec<3, T> c0 = glm::cross(r0, r1), c1 = glm::cross(r0, r2), c2 = glm::cross(r1, r2);
        const T d0 = glm::dot(c0, c0), d1 = glm::dot(c1, c1), d2 = glm::dot(c2, c2);
        const glm::vec<3, T> best = d0 >= d1 && d0 >= d2 ? c0 : (d1 >= d2 ? c1 : c2);
        const T len2 = glm::max(d0, glm::max(d1, d2));
        if (!(len2 > T(1e-24))) return false;
        n = best / std::sqrt(len2);
        const glm::vec<3, T> an(a00 * n.x + a01 * n.y + a02 * n.z, a01 * n.x + a11 * n.y + a12 * n.z,
                                a02 * n.x + a12 * n.y + a22 * n.z);
        lambda = glm::dot(n, an); // λmin / trace, the surface variation
    }
    const T rq = lambda;
    if (variation) *variation = rq < T(0) ? T(0) : rq;
    return true;
}

} // namespace host::pca
