#pragma once
// Internal to host/model: the normal of a 3×3 covariance (eigenvector of its smallest eigenvalue), closed form so the
// GLSL kernel can run the same steps: eigenvalues by the trigonometric method, the eigenvector as the largest cross
// product of two rows of (A − λ_min I).

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <cmath>

namespace host::pca {

/// cov = {xx, xy, xz, yy, yz, zz}. Returns false (n unchanged) when the smallest eigenvalue is not separated from the
/// middle one (an isotropic blob has no plane) or when the middle eigenvalue is below `minSpread` of the trace (a line,
/// such as one scan ring at a grazing angle, has no plane either). `variation` receives λmin / (λ1 + λ2 + λ3).
inline bool smallestEigenvector(const double cov[6], glm::dvec3& n, double minSpread, double* variation = nullptr) {
    const double trace = cov[0] + cov[3] + cov[5];
    if (!(trace > 0)) return false;
    // Scale to unit trace so the thresholds are relative.
    const double a00 = cov[0] / trace, a01 = cov[1] / trace, a02 = cov[2] / trace, a11 = cov[3] / trace,
                 a12 = cov[4] / trace, a22 = cov[5] / trace;
    const double p1 = a01 * a01 + a02 * a02 + a12 * a12;
    const double q = 1.0 / 3.0;
    const double p2 = (a00 - q) * (a00 - q) + (a11 - q) * (a11 - q) + (a22 - q) * (a22 - q) + 2 * p1;
    if (p2 < 1e-12) return false;
    const double p = std::sqrt(p2 / 6);
    const double b00 = (a00 - q) / p, b11 = (a11 - q) / p, b22 = (a22 - q) / p, b01 = a01 / p, b02 = a02 / p, b12 = a12 / p;
    double r = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02));
    r = r < -1 ? -1 : (r > 1 ? 1 : r);
    const double phi = std::acos(r) / 3;
    const double lMax = q + 2 * p * std::cos(phi);
    const double lMin = q + 2 * p * std::cos(phi + 2.0943951023931957);  // + 2π/3
    const double lMid = 1.0 - lMax - lMin;
    if (lMid - lMin < 1e-6 || lMid < minSpread) return false;
    const glm::dvec3 r0(a00 - lMin, a01, a02), r1(a01, a11 - lMin, a12), r2(a02, a12, a22 - lMin);
    const glm::dvec3 c0 = glm::cross(r0, r1), c1 = glm::cross(r0, r2), c2 = glm::cross(r1, r2);
    const double d0 = glm::dot(c0, c0), d1 = glm::dot(c1, c1), d2 = glm::dot(c2, c2);
    const glm::dvec3 best = d0 >= d1 && d0 >= d2 ? c0 : (d1 >= d2 ? c1 : c2);
    const double len2 = glm::max(d0, glm::max(d1, d2));
    if (!(len2 > 1e-24)) return false;
    n = best / std::sqrt(len2);
    if (variation) *variation = lMin < 0 ? 0 : lMin;  // of unit trace: the surface variation
    return true;
}

} // namespace host::pca
