#pragma once
// The environment-model stages on the GPU: down-sampling, normals (PCA, edge repair, orientation toward scanners)
// and walk classification, as a host::ModelAccelerator with the CPU reference's signatures. Device side:
// shaders/voxel_{downsample,pca,orient,classify}.comp and shaders/shared/voxel_model.h; grid layout:
// host::BrickLayout (docs/design/grid-layout.md).
//
// Splitting below the device's storage-buffer limit (maxStorageBufferRange, 128 MiB on lavapipe): down-sampling runs
// in chunks of whole voxels whose points and voxel arrays each fit one binding (a separate upload/dispatch/download
// per chunk); classification in chunks of voxels. The normal kernels keep whole arrays on the device and run over
// chunks of whole bricks, each binding windows of the arrays: the chunk's own voxels, and the voxels and bricks of
// its 27-brick neighbourhood (bricks are sorted by x, so that is the chunk plus one x-slab of bricks on each side).
// Only a single x-slab of bricks whose neighbourhood exceeds one binding is an error.

#include "gpu/context.h"
#include "gpu/resources.h"

#include "model/model_build.h"

namespace gpu {

struct VoxelModelConfig {
    /// Largest storage-buffer binding of a down-sampling chunk in bytes; 0 = the device's maxStorageBufferRange.
    /// Tests set it small to exercise the chunked path.
    std::uint64_t downsampleBindingBytes = 0;
    /// Largest storage-buffer binding of the normal and classification kernels in bytes; 0 = the device's
    /// maxStorageBufferRange. Tests set it small to exercise the chunked path.
    std::uint64_t normalsBindingBytes = 0;
    /// Most workgroups per dispatch; 0 = the device's limit. Tests set it small to exercise split dispatches.
    std::uint32_t maxGroupsPerDispatch = 0;
};

class VoxelModelKernels final : public host::ModelAccelerator {
  public:
    /// Builds the four pipelines (lavapipe compiles them here, not at the first dispatch).
    static host::Result<std::unique_ptr<VoxelModelKernels>> create(const Context& ctx,
                                                                   const VoxelModelConfig& cfg = {});

    std::string deviceName() const override;
    host::Result<host::Downsampled> downsample(host::Context& ctx, const host::DownsampleConfig& cfg,
                                               const host::SparseGrid& grid, const host::PointCloud& cloud) override;
    host::Result<std::vector<glm::vec3>> normals(host::Context& ctx, const host::NormalsConfig& cfg,
                                                 const host::SparseGrid& grid, const host::Downsampled& points,
                                                 const std::vector<glm::dvec3>& scannerOrigins) override;
    host::Result<std::vector<std::uint8_t>> classify(host::Context& ctx, const host::ClassifyConfig& cfg,
                                                     const std::vector<glm::vec3>& normals) override;

    /// GPU seconds (timestamps) of the dispatches of the last call of each stage.
    double lastGpuSeconds() const { return m_lastGpuSeconds; }
    /// Chunks the last normals call ran in (1 when every array fit one binding).
    std::size_t lastNormalChunks() const { return m_lastNormalChunks; }

  private:
    VoxelModelKernels() = default;
    std::uint64_t downsampleBinding() const;
    std::uint64_t normalsBinding() const;

    const Context* m_ctx = nullptr;
    VoxelModelConfig m_config;
    ComputePipeline m_downsample, m_pca, m_orient, m_classify;
    double m_lastGpuSeconds = 0;
    std::size_t m_lastNormalChunks = 0;
};

/// The model stages' kernels on `ctx` as `device` asks (the CLI's `--device` and the viewer's alike): Cpu never
/// (null); Gpu always, an error when they cannot be built; Auto on a hardware GPU only: on a CPU-only device (lavapipe)
/// the CPU reference is about 4x faster than the kernels (bench_model), so Auto returns null there, or when the
/// kernels cannot be built, with a note in `log` saying why the CPU reference runs.
host::Result<std::unique_ptr<VoxelModelKernels>> modelKernelsFor(const Context& ctx, host::Device device,
                                                                 host::Context& log);

} // namespace gpu
