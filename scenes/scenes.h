#pragma once
// scenes: built-in as-built scenes. A scene description (JSON or a preset) becomes triangles with per-triangle
// classes and a ground truth; the simulated laser scanner turns it into a labelled point cloud. OBJ meshes can be
// scanned too, with labels derived from their geometry.
//
//   auto scene = scenes::loadPreset(ctx, "office-small");      // triangles + truth + stations
//   auto scan = scenes::scanScene(ctx, {}, *scene);             // labelled cloud, in memory
//   scene->truth.surfaceAt({3, 2, 0});                          // which floor is there
//
// Tests of later stages use this API to make small scans fast without files.

#include "core/context.h"
#include "core/result.h"
#include "labels.h"
#include "mesh.h"
#include "scanner.h"
#include "scene.h"
#include "truth.h"

#include <filesystem>
#include <string>
#include <vector>

namespace scenes {

/// A scene ready to scan: immutable once built, shareable.
struct BuiltScene {
    std::string name;
    TriangleMesh mesh;
    SceneTruth truth;
    ScannerSpec scanner;
    std::vector<StationSpec> stations;
};

struct PresetInfo {
    std::string name;
    std::string summary;
    size_t approxPoints = 0;
};

/// The built-in presets: office (default, about 7 million points), office-small, ramps, narrow, ...
std::vector<PresetInfo> listPresets();
/// A preset's description; unknown names are BadInput listing the known ones.
host::Result<SceneDescription> presetDescription(const std::string& name);

/// Description → triangles and truth. Validates first (BadInput naming `scene.name` and the field).
host::Result<BuiltScene> buildScene(host::Context& ctx, const SceneDescription& scene);
/// A preset by name, or a scene JSON file when `nameOrPath` ends in .json or names an existing file.
host::Result<BuiltScene> loadScene(host::Context& ctx, const std::string& nameOrPath);
inline host::Result<BuiltScene> loadPreset(host::Context& ctx, const std::string& name) {
    return loadScene(ctx, name);
}

/// Scans a built scene from its stations. The cloud's label/labelId hold the truth per point.
host::Result<ScanResult> scanScene(host::Context& ctx, const ScanConfig& cfg, const BuiltScene& scene);

/// OBJ mesh scenes (see mesh_scene.h for the details).
struct MeshSceneConfig {
    bool yUp = false;                 ///< the file is Y-up (converted to Z-up: (x, y, z) -> (x, -z, y))
    std::vector<glm::dvec3> stations; ///< given stations (scanner centres); empty = placed automatically
    double stationHeight = 1.6;       ///< automatic stations: above the floor (m)
    int maxStations = 12;             ///< automatic stations: at most this many
    double maxWalkSlopeDeg = 35;      ///< faces within this of +Z are floors or ramps
    ScannerSpec scanner;              ///< default steps 0.3°
};
host::Result<BuiltScene> loadMeshScene(host::Context& ctx, const MeshSceneConfig& cfg,
                                       const std::filesystem::path& objPath);

/// The cloud snapped to the centres of a cubic lattice of `cell` metres on world multiples of the cell, one point per
/// occupied cell (as occupancy maps such as OctoMap export them): no normals, intensity or colour. The scanner
/// positions are kept (the floor a scanner never sees under itself is the scan's, not the lattice's: an occupancy map
/// from a moving sensor has no such holes), and each cell keeps the station, truth label and instance of its first
/// point. BadInput: a cell outside [0.001, 10] m,
/// a point more than 2^20 cells from the world origin.
host::Result<host::PointCloud> snapToLattice(const host::PointCloud& cloud, double cell);

/// Writes the merged cloud as PLY and the truth sidecar beside it (`scan.truth.json`); with `stationsDir`, each
/// station's cloud in its own frame plus its pose (station_NN.ply, station_NN.pose.txt, stations.json).
host::Status writeScan(const std::filesystem::path& plyPath, const ScanResult& scan, const BuiltScene& scene,
                       const std::filesystem::path& stationsDir = {});

/// Writes every station's cloud as one E57 file: a data3D per station (named after it) holding its points in its
/// scanner frame, as doubles computed from the merged cloud, with its pose (the yaw as a quaternion about +Z and the
/// scanner position), and its intensity. Reading it back (host::readScan) gives the merged cloud's points to within
/// 1e-9 m and one station per scanner. Errors name the file.
host::Status writeStationsE57(const std::filesystem::path& e57Path, const ScanResult& scan, const BuiltScene& scene);

} // namespace scenes
