#pragma once
// The environment model out of core (host/model/out_of_core.cpp, docs/design/model.md "Out of core"): the scans
// streamed from their files and the model built tile by tile, in memory that follows the largest tile and the voxels,
// not the points. The same model as readScans + buildEnvironmentModel (model_build.h).

#include "core/result.h"
#include "grid/sparse_grid.h"
#include "io/scan_reader.h"
#include "model/model_build.h"

#include <filesystem>
#include <string>
#include <vector>

namespace host {

class Context;

struct OutOfCoreConfig {
    /// The memory the build may take (bytes, > 0): the tiles are sized from it; a model whose voxels alone would not
    /// fit is refused (bad input).
    double maxMemory = 4e9;
    /// Tile edge in bricks of 8 voxels; 0 = the largest power of two whose largest tile fits maxMemory.
    int tileBricks = 0;
    std::filesystem::path tempDir;        ///< where the spill files go; empty = the system's temporary folder
    size_t chunkPoints = size_t(1) << 20; ///< points per chunk read from a scan
};

struct OutOfCoreStats {
    size_t points = 0;        ///< kept
    size_t tiles = 0;         ///< holding points
    size_t tileBricks = 0;    ///< the tile edge chosen (bricks)
    size_t maxTilePoints = 0; ///< in the largest tile
    uint64_t spillBytes = 0;  ///< written to temporary files
};

/// buildEnvironmentModel on scans streamed from their files (readScans' merge, transforms and stations), tile by
/// tile: the same voxels and centroids, normals and labels (tests/host/model/test_out_of_core.cpp). `report` receives
/// the read counts; dropped points are warned about, as readScanStage does. Errors: as readScans and
/// buildEnvironmentModel; BadInput where the model's voxels alone need more than ooc.maxMemory, or one column of
/// bricks more than a tile may hold; Runtime where a temporary file cannot be made or written (naming its folder).
Result<ModelBuild> buildEnvironmentModelOutOfCore(Context& ctx, const ModelConfig& cfg, const OutOfCoreConfig& ooc,
                                                  const std::vector<ScanInput>& scans, ReadReport* report = nullptr,
                                                  OutOfCoreStats* stats = nullptr,
                                                  ModelAccelerator* accelerator = nullptr);

/// The voxel a scan of point spacing `sp` gets (ModelConfig::grid, voxelFromSpacing) where `h` is the density's: the
/// nearest size that divides 1 m to the spacing when that is larger than h, else h; said on the log. `voxelFrom`
/// becomes "spacing" in the first case. Shared by both builds.
double voxelForSpacing(Context& ctx, const ModelConfig& cfg, double h, const PointSpacing& sp, std::string& voxelFrom);

} // namespace host
