#pragma once
// Binary little-endian PLY writer for point clouds. CloudCompare and Open3D read what it writes: the standard
// property names x y z, nx ny nz, intensity, red green blue, and ground-truth scalar fields prefixed `scalar_`
// (CloudCompare shows them as scalar fields; Open3D ignores them).
//
// Coordinates: float x y z holding the local positions when the cloud's origin is zero; double x y z holding the
// world positions (origin + local) otherwise, so georeferenced offsets such as (500000, 5000000, 100) m keep their
// precision.

#include "core/result.h"
#include "io/point_cloud.h"

#include <filesystem>
#include <string>
#include <vector>

namespace host {

struct PlyWriteOptions {
    bool normals = true;   ///< nx ny nz (float) when the cloud has normals
    bool intensity = true; ///< intensity (float) when present
    bool colour = true;    ///< red green blue (uchar) when present
    bool labels = true;    ///< scalar_label (ushort), scalar_instance (int) when present
    bool station = true;   ///< scalar_station (ushort) when present
    /// Force double coordinates even when the origin is zero (e.g. to keep one layout across files).
    bool forceDouble = false;
    std::vector<std::string> comments; ///< extra `comment` header lines (no newlines)
};

/// The PLY property names the writer uses for ground truth, for readers that want to keep them.
constexpr const char* PLY_LABEL_PROPERTY = "scalar_label";
constexpr const char* PLY_INSTANCE_PROPERTY = "scalar_instance";
constexpr const char* PLY_STATION_PROPERTY = "scalar_station";

/// Writes `cloud` to `path`. Optional per-point arrays are written only when their size equals the point count;
/// an array of another non-zero size is a programmer error reported as Error::runtime. Errors name the file.
Status writePly(const std::filesystem::path& path, const PointCloud& cloud, const PlyWriteOptions& options = {});

/// The whole PLY file as bytes (what writePly writes), for tests and in-memory use.
Result<std::string> encodePly(const PointCloud& cloud, const PlyWriteOptions& options = {});

} // namespace host
