#pragma once
// The environment model A1–A2 as the pipeline builds it: down-sampled points with oriented normals, walk-surface
// flags and walk surfaces. Immutable once built; the navigation graph is built from it and stored beside it.

#include <glm/vec3.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace host {

/// One walk surface grown from walk-surface points (a floor, a stair tread, a landing, a table top).
struct WalkSurface {
    int32_t id = -1;
    double area = 0;          ///< m², from the occupied voxel footprint
    float zMin = 0, zMax = 0; ///< local height range (metres)
    uint32_t pointCount = 0;
    glm::vec3 centroid{0.f}; ///< local
};

struct EnvironmentModel {
    glm::dvec3 origin{0.0};         ///< world = origin + local (metres)
    double voxelSize = 0;           ///< metres
    glm::dvec3 gridOrigin{0.0};     ///< world position of the voxel grid's (0,0,0) corner (see design note)
    std::vector<glm::vec3> points;  ///< voxel centroids, local (metres)
    std::vector<glm::ivec3> voxels; ///< grid coordinate of each point's voxel (one point per occupied voxel)
    std::vector<glm::vec3> normals; ///< unit, oriented; (0,0,0) where too few neighbours define a plane
    std::vector<uint8_t> isWalk;    ///< 1 where the normal is within maxSlope of +Z
    std::vector<int32_t> surfaceId; ///< index into surfaces, or -1
    std::vector<WalkSurface> surfaces;
    std::vector<glm::dvec3> scannerOrigins; ///< world
    double maxSlopeDeg = 20;                ///< walk-surface angle threshold used (degrees)
    double normalRadius = 0;                ///< metres
    double normalWideRadius = 0; ///< metres: the fallback sphere where the radius fits no plane (= radius: off)
    std::string device;          ///< "cpu" or the Vulkan device name that built it
    /// How voxelSize was chosen: "voxel" (given), "density" (1/√density), "spacing" (the scan's point spacing, larger
    /// than 1/√density); empty for models saved before the choice was recorded.
    std::string voxelFrom;
    double pointSpacing = 0; ///< the scan's point spacing (m, PointSpacing::spacing); 0 = not estimated
    /// The pitch (m) of the lattice the scan was quantised to (an occupancy-map export read at a voxel equal to its
    /// pitch), 0 = not a lattice. Its walk heights are known to ± pitch / 2: a floor whose points filled two layers
    /// lies on the boundary between them (see levelLatticeWalkSurfaces).
    double latticePitch = 0;
    /// Content id of the saved model (model.json "content_id", a hash of points.ply): set by loadModel, empty for a
    /// model not yet saved. A navigation graph records the id of the model it was built on.
    std::string contentId;

    size_t size() const { return points.size(); }
};

} // namespace host
