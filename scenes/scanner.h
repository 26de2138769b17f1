#pragma once
// The simulated terrestrial laser scanner: Embree ray casting from each station over a regular azimuth × elevation
// grid (so density falls off with range like a real scan), Gaussian range noise, occlusion by construction, an
// intensity from incidence angle and range, and all stations merged into one registered cloud.
//
// Deterministic: the same scene, config and seed give the same points in the same order on every machine and for
// any thread count. Each azimuth column of each station draws its noise from its own counter-based generator; the
// hit distance is recomputed in double from the hit triangle, so Embree's ISA-specific arithmetic never shows.

#include "core/context.h"
#include "core/result.h"
#include "io/point_cloud.h"
#include "mesh.h"
#include "scene.h"

#include <cstdint>
#include <optional>
#include <vector>

namespace scenes {

struct ScanConfig {
    uint64_t seed = 1;
    /// Range noise sigma (m), >= 0; negative means the scene's own (default 0.003).
    double noiseSigma = -1;
    /// About this many points in all (> 0): the angular steps of every station are scaled by one factor found from
    /// a coarse pilot scan; 0 keeps the scene's steps.
    size_t targetPoints = 0;
    /// World position of the local origin: world = offset + local (m). Written as double coordinates.
    glm::dvec3 offset{0.0};
    bool intensity = true;
    bool normals = true; ///< the true surface normal of each point, facing its station
    /// Rays per Embree call: 1 (rtcIntersect1), 8 or 16 (packets). 16 is the fastest here; 1 is the baseline.
    int packetWidth = 16;
    /// Worker threads; 0 = all (TBB's default).
    int threads = 0;
};

struct ScanStats {
    uint64_t rays = 0;
    uint64_t points = 0;
    double seconds = 0;                  ///< ray casting and point making, without the scene build
    double buildSeconds = 0;             ///< Embree BVH build
    double azStepDeg = 0, elStepDeg = 0; ///< the steps used at the first station
};

struct ScanResult {
    host::PointCloud cloud;            ///< merged, registered; labels, instances, stations, normals, intensity
    std::vector<size_t> stationBegin;  ///< first point of each station; size = stations + 1
    std::vector<StationSpec> stations; ///< the stations, in order
    ScanStats stats;
};

/// Scans `mesh` from `stations` with `scanner` settings. Errors: no stations, bad settings (BadInput).
host::Result<ScanResult> scanMesh(host::Context& ctx, const ScanConfig& cfg, const TriangleMesh& mesh,
                                  const ScannerSpec& scanner, const std::vector<StationSpec>& stations);

/// Single rays against a mesh, for placing and checking stations. Owns its Embree scene; not thread-safe to build,
/// safe to query from several threads.
class RayQuery {
  public:
    struct Hit {
        double t = 0; ///< distance along the unit direction (m)
        uint32_t triangle = 0;
        bool backFace = false; ///< the ray met the triangle's back (its winding faces away)
    };
    static host::Result<RayQuery> create(const TriangleMesh& mesh);
    RayQuery(RayQuery&&) noexcept;
    RayQuery& operator=(RayQuery&&) noexcept;
    ~RayQuery();
    /// The first hit within maxRange of origin along the unit vector dir, if any.
    std::optional<Hit> cast(glm::dvec3 origin, glm::dvec3 dir, double maxRange) const;

  private:
    RayQuery() = default;
    struct Impl;
    Impl* m_impl = nullptr;
};

/// One station's points in its own scanner frame (origin at the scanner, rotated by its yaw) and the 4×4 pose
/// (row-major) that maps them to world coordinates (including the offset).
struct StationCloud {
    host::PointCloud cloud;
    double pose[16];
};
StationCloud stationCloud(const ScanResult& scan, size_t station);

} // namespace scenes
