#pragma once
// The GPU/CPU agreement criteria, measured on one cloud: the model built with both paths, compared voxel by
// voxel (the same voxel set, centroid distance, normal |dot|, walk labels). Shared by the synthetic and data tests.
#include "gpu/kernels/voxel_model.h"

#include "core/context.h"

#include <gtest/gtest.h>

#include <iostream>

namespace agreement {

struct Agreement {
    double maxCentroidError = 0;
    size_t normalsCompared = 0, normalsBelow = 0, definedMismatch = 0, labelMismatch = 0, voxels = 0;
    size_t normalChunks = 0; ///< chunks the GPU normal kernels ran in
};

/// Builds the model of `cloud` on the CPU and with the GPU kernels at voxel size `voxel` (0: the default density),
/// with NormalsConfig::refinedEdges as given.
inline Agreement compare(gpu::Context& ctx, const host::PointCloud& cloud, const gpu::VoxelModelConfig& kcfg,
                         double voxel = 0.04, bool refinedEdges = false) {
    auto kernels = gpu::VoxelModelKernels::create(ctx, kcfg);
    EXPECT_TRUE(kernels.ok()) << kernels.error().message;
    host::Context hc;
    host::ModelConfig cfg;
    cfg.grid.voxelSize = voxel;
    cfg.voxelFromSpacing = false; // voxel 0: the density's own voxel, whatever the scan's spacing
    cfg.normals.refinedEdges = refinedEdges;
    cfg.device = host::Device::Cpu;
    auto cpu = host::buildEnvironmentModel(hc, cfg, cloud);
    cfg.device = host::Device::Gpu;
    auto gpu = host::buildEnvironmentModel(hc, cfg, cloud, kernels->get());
    Agreement a;
    if (!cpu.ok() || !gpu.ok()) {
        ADD_FAILURE() << (gpu.ok() ? cpu.error().message : gpu.error().message);
        return a;
    }
    const auto& c = cpu->model;
    const auto& g = gpu->model;
    EXPECT_EQ(c.voxels, g.voxels) << "the same voxel set";
    EXPECT_NE(g.device.find("gpu"), std::string::npos);
    a.voxels = c.size();
    a.normalChunks = (*kernels)->lastNormalChunks();
    for (size_t i = 0; i < c.size() && i < g.size(); ++i) {
        a.maxCentroidError = std::max(a.maxCentroidError, double(glm::distance(c.points[i], g.points[i])));
        const bool dc = c.normals[i] != glm::vec3(0.f), dg = g.normals[i] != glm::vec3(0.f);
        if (dc != dg) ++a.definedMismatch;
        if (dc && dg) {
            ++a.normalsCompared;
            if (std::abs(glm::dot(c.normals[i], g.normals[i])) < 0.999f) ++a.normalsBelow;
        }
        if (c.isWalk[i] != g.isWalk[i]) ++a.labelMismatch;
    }
    std::cout << "voxels " << a.voxels << ", max centroid difference " << a.maxCentroidError
              << " m, normals below |dot| 0.999: " << a.normalsBelow << " of " << a.normalsCompared
              << ", defined on one side only: " << a.definedMismatch << ", walk labels differing: " << a.labelMismatch
              << ", normal kernels in " << a.normalChunks << " chunks\n";
    return a;
}

} // namespace agreement
