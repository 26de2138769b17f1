#pragma once
// The sparse voxel grid of a point cloud: which voxels hold points, which points each voxel holds, and a brick table
// (the 8³ leaf nodes of the OpenVDB tree, flattened) for cheap neighbour lookups on the CPU and, later, the GPU.
//
// Voxel phase (fixed and documented because it changes voxel counts by 10–38 % on axis-aligned floors): voxel
// (i, j, k) covers the world box [gridOrigin + (i, j, k)·h, gridOrigin + (i+1, j+1, k+1)·h), where gridOrigin is the
// multiple of h (per axis) at or just below the cloud's local origin. Voxel boundaries therefore lie on world
// multiples of h whatever the data's extent, and a cloud shifted by whole multiples of h gets the same voxels.

#include "core/result.h"
#include "io/point_cloud.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <unordered_map>
#include <vector>

namespace host {

class Context;

/// Voxel size: an explicit size wins, else the size that gives `density` voxels per m² of surface.
struct GridConfig {
    double voxelSize = 0;     ///< metres; 0 = derive from density. Limits: [0.001, 10] m.
    double density = 1000;    ///< target points per m² of surface (> 0); voxel = 1/sqrt(density) m (1000 → 3.16 cm)
};

/// The voxel size the config asks for, or a bad-input error naming --voxel or --density.
Result<double> voxelSizeFor(const GridConfig& cfg);

constexpr int BRICK_LOG2 = 3;                 ///< bricks are OpenVDB's 8³ leaf nodes
constexpr int BRICK_DIM = 1 << BRICK_LOG2;
constexpr int BRICK_VOXELS = BRICK_DIM * BRICK_DIM * BRICK_DIM;
constexpr int32_t EMPTY_SLOT = -1;

/// The occupied 8³ bricks: for each, its origin (voxel coordinates, multiples of 8) and 512 slots holding the index of
/// the voxel stored there or EMPTY_SLOT. Slot order is x-major like OpenVDB's leaf: slot = (x·8 + y)·8 + z.
struct BrickTable {
    std::vector<glm::ivec3> origins;
    std::vector<int32_t> slots;             ///< origins.size() × 512
    std::unordered_map<uint64_t, int32_t> index;  ///< packed brick coordinate → brick

    static int slotOf(glm::ivec3 inBrick) { return (inBrick.x * BRICK_DIM + inBrick.y) * BRICK_DIM + inBrick.z; }
    static uint64_t packBrick(glm::ivec3 brickCoord);
    /// Brick holding voxel coordinate v (floor division by 8), or -1.
    int32_t findBrick(glm::ivec3 brickCoord) const;
    /// Voxel index at voxel coordinate v, or EMPTY_SLOT. One hash lookup; prefer brick-level loops in hot code.
    int32_t voxelAt(glm::ivec3 v) const;
    const int32_t* brickSlots(int32_t brick) const { return slots.data() + size_t(brick) * BRICK_VOXELS; }
};

struct VdbGridHolder;  // OpenVDB kept out of this header (grid/vdb_grid.h)

/// Immutable once built. Voxels are stored brick by brick, slot order inside a brick, so each brick's voxels are a
/// contiguous index range (GPU-friendly and deterministic).
struct SparseGrid {
    double voxelSize = 0;                  ///< h, metres
    glm::dvec3 gridOrigin{0.0};            ///< world corner of voxel (0, 0, 0)
    glm::dvec3 cloudOrigin{0.0};           ///< the cloud's local origin (world); local = world − cloudOrigin
    std::vector<glm::ivec3> voxels;        ///< occupied voxel coordinates
    std::vector<uint32_t> voxelStart;      ///< voxels.size() + 1 offsets into pointOrder
    std::vector<uint32_t> pointOrder;      ///< cloud point indices grouped by voxel (ascending inside a voxel)
    BrickTable bricks;
    std::shared_ptr<const VdbGridHolder> vdb;  ///< the OpenVDB grid (value = voxel index), background EMPTY_SLOT

    size_t voxelCount() const { return voxels.size(); }
    /// Local offset of the grid corner: voxel of local point p = floor((p + cornerOffset()) / h).
    glm::dvec3 cornerOffset() const { return cloudOrigin - gridOrigin; }
    glm::ivec3 voxelOf(const glm::vec3& local) const;
};

/// Stage "grid": the occupied voxels of the cloud in an OpenVDB grid and its brick table. Errors: an empty cloud, a
/// bad voxel size, a cloud wider than ±2^20 voxels around its origin.
Result<SparseGrid> buildSparseGrid(Context& ctx, const GridConfig& cfg, const PointCloud& cloud);

/// Builds the grid of already known voxel coordinates (voxel i at coords[i]); used when loading a model. The voxel
/// order is the brick order described above; `order` receives, for each stored voxel, its index in `coords`.
Result<SparseGrid> gridFromVoxels(double voxelSize, glm::dvec3 gridOrigin, glm::dvec3 cloudOrigin,
                                  const std::vector<glm::ivec3>& coords, std::vector<uint32_t>* order = nullptr);

/// Writes the grid as a .vdb file (OpenVDB 10, opens in Houdini and Blender): a float grid "density" (1 in occupied
/// voxels) for viewers and an int32 grid "voxel_index" for walkscan, both in the cloud's local frame (metres) with the
/// world origin in the file metadata "walkscan_origin". `pointOfVoxel[i]` is the value stored for voxel i.
Status writeGridVdb(const SparseGrid& grid, const std::vector<int32_t>& pointOfVoxel, const std::filesystem::path& path);

/// Reads the "voxel_index" grid of a .vdb file: pairs of voxel coordinate and stored value, plus the voxel size and
/// grid origin (world) recorded with it.
struct VdbVoxels {
    double voxelSize = 0;
    glm::dvec3 gridOrigin{0.0};
    std::vector<glm::ivec3> coords;
    std::vector<int32_t> values;
};
Result<VdbVoxels> readGridVdb(const std::filesystem::path& path);

} // namespace host
