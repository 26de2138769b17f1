#pragma once
// Internal to host/model: what the two forms of stage "normals" share — the row bitmasks of normals.cpp and the
// offset-by-offset brick lookups of normals_reference.cpp: the PCA fit of step 1, which takes the neighbours as a
// callable that visits them in the order of the offset list (host::normalOffsets), so both paths run the same float
// operations in the same order, and the edge repair's parameters. The GPU kernels run the same steps
// (shaders/voxel_pca.comp, voxel_orient.comp).

#include "model/model_build.h"
#include "model/pca.h"
#include "shaders/shared/voxel_model.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace host::normals_detail {

// The edge repair's constants are the kernels' (shaders/shared/voxel_model.h), so the paths cannot drift apart.
constexpr float REPAIR_EPS = shaders::VOXEL_REPAIR_EPS;
constexpr float REPAIR_FLATNESS = shaders::VOXEL_REPAIR_FLATNESS;
constexpr float REPAIR_COS = shaders::VOXEL_REPAIR_COS;

/// The parts of the offset list (normalOffsets): 0 the inner sphere, 1 the rest of the radius sphere, 2 the wide
/// fallback's shell.
enum Part : int { INNER = 0, SHELL = 1, WIDE = 2 };

/// The config's limits for voxel size h (metres); errors name the option or field.
Status checkNormalsConfig(const NormalsConfig& cfg, double voxelSize);

struct FitParams {
    unsigned minNeighbours = 4;
    float minSpread = 0.05f;
    bool innerSplit = false; ///< the inner sphere is fitted on its own (refinedEdges; inner < whole)
    bool hasWide = false;    ///< the wide shell is not empty
};

/// The moments of step 1: of the neighbours' centroids relative to the voxel's own (e = c[u] − cv), summed in the
/// order of the offset list. normals.cpp's vector path sums eight voxels' moments lane by lane with the same float
/// operations in the same order (an empty offset adds +0, which leaves every sum as it was) and hands each lane's
/// sums to PlaneFit.
struct Moments {
    float m[6] = {0, 0, 0, 0, 0, 0}; ///< xx xy xz yy yz zz
    glm::vec3 sum{0.f};
    unsigned count = 0;
    void add(glm::vec3 e) {
        sum += e;
        m[0] += e.x * e.x;
        m[1] += e.x * e.y;
        m[2] += e.x * e.z;
        m[3] += e.y * e.y;
        m[4] += e.y * e.z;
        m[5] += e.z * e.z;
        ++count;
    }
};

/// The fits of step 1 over growing moments: each fit's normal weighted by 1 / (σ + ε)², signs aligned to the first.
struct PlaneFit {
    glm::vec3 acc{0.f};
    float bestSigma = 1;
    void fit(const FitParams& p, const Moments& mo) {
        if (mo.count < p.minNeighbours) return;
        const float inv = 1.f / float(mo.count);
        const glm::vec3 mean = mo.sum * inv;
        const float* m = mo.m;
        const float cov[6] = {m[0] * inv - mean.x * mean.x, m[1] * inv - mean.x * mean.y, m[2] * inv - mean.x * mean.z,
                              m[3] * inv - mean.y * mean.y, m[4] * inv - mean.y * mean.z, m[5] * inv - mean.z * mean.z};
        glm::vec3 nrm;
        float sigma = 1;
        if (!pca::smallestEigenvector(cov, nrm, p.minSpread, &sigma)) return;
        const float w = 1.f / ((sigma + REPAIR_EPS) * (sigma + REPAIR_EPS));
        acc += (glm::dot(acc, nrm) < 0.f ? -w : w) * nrm;
        bestSigma = std::min(bestSigma, sigma);
    }
    bool fitted() const { return bestSigma < 1; }
    /// The blended normal and the flattest fit's σ, or (0, 0, 0) and σ = 1 where no fit gave a plane.
    void finish(glm::vec3& normal, float& sigmaOut) const {
        if (!fitted()) {
            normal = glm::vec3(0.f);
            sigmaOut = 1.f;
            return;
        }
        normal = glm::normalize(acc);
        sigmaOut = bestSigma;
    }
};

/// Step 1 for the voxel with centroid cv: moments of its neighbours' centroids relative to cv, fitted after the inner
/// sphere (innerSplit) and after the whole one, continued over the wide shell where neither fits a plane. part(k, add)
/// calls add(u) for every occupied neighbour u of part k in offset order. Sets normal and sigma (σ = 1: no plane).
template <class Parts>
inline void fitVoxel(const FitParams& p, const glm::vec3* c, glm::vec3 cv, Parts&& part, glm::vec3& normal,
                     float& sigmaOut) {
    // Moments relative to the voxel's own centroid; the inner sphere is fitted between the two parts, as the kernel
    // does.
    Moments mo;
    auto add = [&](int32_t u) { mo.add(c[size_t(u)] - cv); };
    PlaneFit pf;
    part(INNER, add);
    if (p.innerSplit) pf.fit(p, mo);
    part(SHELL, add);
    pf.fit(p, mo);
    if (!pf.fitted() && p.hasWide) {
        part(WIDE, add);
        pf.fit(p, mo);
    }
    pf.finish(normal, sigmaOut);
}

struct RepairParams {
    float tau = 0;            ///< metres: a candidate's plane passes within τ of the centroid
    float distanceWeight = 0; ///< 1 / τ with refinedEdges; 0: the flattest candidate picks the plane
    bool refinedEdges = true;
};

} // namespace host::normals_detail
