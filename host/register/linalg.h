#pragma once
// Internal to host/register: the small dense algebra the stages need, in double: a symmetric 3×3 eigen-decomposition
// (cyclic Jacobi), a 6×6 symmetric positive definite solve (Cholesky) and the rotations they produce.

#include <glm/gtc/matrix_transform.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace host::reg {

/// Eigenvector of the smallest eigenvalue of the symmetric matrix a (row-major 3×3), unit length.
inline glm::dvec3 smallestEigenvector(std::array<double, 9> a) {
    std::array<double, 9> v = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (int sweep = 0; sweep < 50; ++sweep) {
        const double off = a[1] * a[1] + a[2] * a[2] + a[5] * a[5];
        if (off < 1e-30 * (a[0] * a[0] + a[4] * a[4] + a[8] * a[8]) || off == 0) break;
        for (int p = 0; p < 2; ++p)
            for (int q = p + 1; q < 3; ++q) {
                const double apq = a[3 * p + q];
                if (apq == 0) continue;
                const double theta = (a[3 * q + q] - a[3 * p + p]) / (2 * apq);
                const double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1));
                const double c = 1 / std::sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < 3; ++k) { // a ← Jᵀ a J
                    const double akp = a[3 * k + p], akq = a[3 * k + q];
                    a[3 * k + p] = c * akp - s * akq;
                    a[3 * k + q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; ++k) {
                    const double apk = a[3 * p + k], aqk = a[3 * q + k];
                    a[3 * p + k] = c * apk - s * aqk;
                    a[3 * q + k] = s * apk + c * aqk;
                }
                for (int k = 0; k < 3; ++k) {
                    const double vkp = v[3 * k + p], vkq = v[3 * k + q];
                    v[3 * k + p] = c * vkp - s * vkq;
                    v[3 * k + q] = s * vkp + c * vkq;
                }
            }
    }
    int m = 0;
    for (int i = 1; i < 3; ++i)
        if (a[4 * i] < a[4 * m]) m = i;
    return glm::normalize(glm::dvec3(v[m], v[3 + m], v[6 + m]));
}

/// Solves A x = b for a symmetric positive definite 6×6 A (row-major). False when A is not positive definite
/// (a degenerate set of pairs: all on one plane, say).
inline bool solve6(std::array<double, 36> a, std::array<double, 6> b, std::array<double, 6>& x) {
    for (int j = 0; j < 6; ++j) {
        double d = a[6 * j + j];
        for (int k = 0; k < j; ++k) d -= a[6 * j + k] * a[6 * j + k];
        if (!(d > 1e-12)) return false;
        d = std::sqrt(d);
        a[6 * j + j] = d;
        for (int i = j + 1; i < 6; ++i) {
            double s = a[6 * i + j];
            for (int k = 0; k < j; ++k) s -= a[6 * i + k] * a[6 * j + k];
            a[6 * i + j] = s / d;
        }
    }
    for (int i = 0; i < 6; ++i) { // L y = b
        for (int k = 0; k < i; ++k) b[i] -= a[6 * i + k] * b[k];
        b[i] /= a[6 * i + i];
    }
    for (int i = 5; i >= 0; --i) { // Lᵀ x = y
        for (int k = i + 1; k < 6; ++k) b[i] -= a[6 * k + i] * b[k];
        b[i] /= a[6 * i + i];
    }
    x = b;
    return true;
}

/// Solves the n × n symmetric positive definite system a x = b (row-major) by Cholesky, in place; false when a is not
/// positive definite.
inline bool solveSpd(std::vector<double> a, std::vector<double> b, size_t n, std::vector<double>& x) {
    for (size_t j = 0; j < n; ++j) {
        double d = a[n * j + j];
        for (size_t k = 0; k < j; ++k) d -= a[n * j + k] * a[n * j + k];
        if (!(d > 1e-300)) return false;
        d = std::sqrt(d);
        a[n * j + j] = d;
        for (size_t i = j + 1; i < n; ++i) {
            double s = a[n * i + j];
            for (size_t k = 0; k < j; ++k) s -= a[n * i + k] * a[n * j + k];
            a[n * i + j] = s / d;
        }
    }
    for (size_t i = 0; i < n; ++i) {
        for (size_t k = 0; k < i; ++k) b[i] -= a[n * i + k] * b[k];
        b[i] /= a[n * i + i];
    }
    for (size_t i = n; i-- > 0;) {
        for (size_t k = i + 1; k < n; ++k) b[i] -= a[n * k + i] * b[k];
        b[i] /= a[n * i + i];
    }
    x = std::move(b);
    return true;
}

/// The rotation by |w| radians about w (Rodrigues).
inline glm::dmat3 rotationOf(const glm::dvec3& w) {
    const double angle = glm::length(w);
    if (angle < 1e-15) return glm::dmat3(1.0);
    return glm::dmat3(glm::rotate(glm::dmat4(1.0), angle, w / angle));
}

/// The smallest rotation taking unit vector a to unit vector b.
inline glm::dmat3 rotationBetween(const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 axis = glm::cross(a, b);
    const double s = glm::length(axis), c = glm::dot(a, b);
    if (s < 1e-15) return glm::dmat3(1.0); // parallel (callers never ask for opposite vectors)
    return rotationOf(axis / s * std::atan2(s, c));
}

/// The rotation angle of a rotation matrix, degrees.
inline double rotationAngleDeg(const glm::dmat3& r) {
    const double c = std::clamp((r[0][0] + r[1][1] + r[2][2] - 1) / 2, -1.0, 1.0);
    return std::acos(c) * 180.0 / M_PI;
}

/// The rigid transform x ↦ r x + t.
inline glm::dmat4 rigid(const glm::dmat3& r, const glm::dvec3& t) {
    glm::dmat4 m(r);
    m[3] = glm::dvec4(t, 1.0);
    return m;
}

inline glm::dvec3 apply(const glm::dmat4& m, const glm::dvec3& p) {
    return glm::dvec3(m * glm::dvec4(p, 1.0));
}

/// The motion about +Z (a yaw and a shift) that best carries the points `from` onto `to` (pairwise, equal counts, at
/// least one): the plan's least-squares rotation (2-D Procrustes) about the centroids, the centroids' shift in full
/// (heights too). A registration's figures "up to the one motion of the whole set" take it out.
inline glm::dmat4 bestPlanMotion(const std::vector<glm::dvec3>& from, const std::vector<glm::dvec3>& to) {
    glm::dvec3 a(0.0), b(0.0);
    for (size_t k = 0; k < from.size(); ++k) a += from[k], b += to[k];
    a /= double(from.size()), b /= double(from.size());
    double sn = 0, cs = 0;
    for (size_t k = 0; k < from.size(); ++k) {
        const glm::dvec2 p(from[k] - a), q(to[k] - b);
        cs += p.x * q.x + p.y * q.y, sn += p.x * q.y - p.y * q.x;
    }
    glm::dmat4 m = glm::translate(glm::dmat4(1.0), b);
    m = glm::rotate(m, std::atan2(sn, cs), glm::dvec3(0, 0, 1));
    return glm::translate(m, -a);
}

} // namespace host::reg
