#pragma once
// The environment-model pipeline A1–A2 (one module header; one source file per stage):
//
//   PointCloud ──grid──▶ SparseGrid ──downsample──▶ voxel centroids ──normals──▶ oriented normals
//              ──classify──▶ walk flags ──surfaces──▶ WalkSurfaces   = EnvironmentModel
//
// Each stage is a free function `stage(ctx, config, inputs...)` returning a value or an error, timed in the context
// under its stage name. World units (metres, degrees) are converted to voxel units once, at the top of each stage.
// The stages here are the CPU reference; the GPU kernels, where built, have the same signatures and results.

#include "core/result.h"
#include "grid/sparse_grid.h"
#include "io/point_cloud.h"
#include "model/environment_model.h"

#include <string>
#include <utility>
#include <vector>

namespace host {

class Context;

// ── down-sampling ────────────────────────────────────────────────────────────────────────────────────────────────
struct DownsampleConfig {}; ///< nothing to set: one centroid per occupied voxel of the grid

struct Downsampled {
    std::vector<glm::vec3> centroids; ///< one per grid voxel, same order; local metres (mean of its points)
    std::vector<uint16_t> station;    ///< per voxel: the lowest station index of its points, or NO_STATION
    std::vector<uint32_t> pointCount; ///< per voxel: points averaged
};
constexpr uint16_t NO_STATION = UINT16_MAX;

/// Stage "downsample". Errors: cancellation only (the grid already validated the cloud).
Result<Downsampled> downsampleVoxels(Context& ctx, const DownsampleConfig& cfg, const SparseGrid& grid,
                                     const PointCloud& cloud);

// ── normals ──────────────────────────────────────────────────────────────────────────────────────────────────────
struct NormalsConfig {
    /// Neighbourhood radius (metres) for the PCA; 0 = 3 voxels. The neighbours are the voxels whose integer offset d
    /// from the centre voxel has |d| ≤ radius / h (a sphere of voxels, the same set on CPU and GPU). Limits: [1, 8]
    /// voxels after conversion.
    double radius = 0;
    /// Fewer occupied voxels than this in the neighbourhood leave the normal undefined (0, 0, 0). At least 3. The
    /// default 4: three voxels always fit a plane exactly (σ = 0), so they show no plane, and their exact ties in the
    /// edge repair would fall either way on float and double.
    int minNeighbours = 4;
    /// A neighbourhood whose middle PCA eigenvalue is below this fraction of the eigenvalue sum is a line (e.g. one
    /// scan ring seen at a grazing angle), not a plane: its normal is left undefined. [0, 1/3).
    double minSpread = 0.05;
    /// Orientation without a scanner position: how far (metres) to look for the nearest surface on each side.
    double freeSpaceReach = 10;
    /// The refined edge handling (host/model/normals.cpp): a second, inner PCA sphere blended with the whole one, the
    /// edge repair's plane chosen by distance and flatness (not flatness alone), and voxels without a fit of their
    /// own given their candidates' plane. On the built-in office it takes the walk-point F1 from 0.977 to 0.99 and the
    /// mean normal error from 3.3° to 1.7° (tests/host/model/test_model_scenes.cpp). `walkscan model
    /// --single-scale-normals` turns it off.
    bool refinedEdges = true;
    /// A voxel whose neighbourhood fits no plane (one scan ring where the rings lie further apart than the radius, far
    /// from a scanner; too few neighbours) is fitted again on a sphere this many times the radius, at most 8 voxels,
    /// continuing the same moments. 1 turns it off. On the office's mezzanine, 7 m from its scanners, the rings lie
    /// 0.2–0.3 m apart and the 3-voxel sphere holds one ring.
    double wideRadiusFactor = 2;
};

/// Stage "normals": unit normals from the PCA of neighbouring centroids (eigenvector of the smallest eigenvalue).
/// Orientation: toward the voxel's scanner where its station is known (`scannerOrigins` are world positions, indexed
/// by PointCloud::station); otherwise by the free-space rule: march along ±n from the voxel (from 2 voxels out, up to
/// freeSpaceReach) to the first occupied voxel; a side that meets nothing counts as free distance 0 (outside the
/// building), and n points to the side with the larger free distance; ties point n up (n.z ≥ 0). So a ground floor
/// (nothing below, a ceiling above) points up, a top ceiling down, and a slab's floor side up and its ceiling side
/// down.
Result<std::vector<glm::vec3>> estimateNormals(Context& ctx, const NormalsConfig& cfg, const SparseGrid& grid,
                                               const Downsampled& points,
                                               const std::vector<glm::dvec3>& scannerOrigins);

/// estimateNormals in its straightforward form: every offset of the sphere looked up in the brick table, one by one.
/// The same normals bit for bit (estimateNormals visits the same neighbours in the same order through row
/// bitmasks and runs the same arithmetic); kept as the reference the fast path is tested against.
Result<std::vector<glm::vec3>> estimateNormalsReference(Context& ctx, const NormalsConfig& cfg, const SparseGrid& grid,
                                                        const Downsampled& points,
                                                        const std::vector<glm::dvec3>& scannerOrigins);

namespace normals_detail {
/// Whether estimateNormals runs steps 1 (the moments and fits) and 2 (the edge repair) eight voxels at a time (AVX2,
/// where the CPU has it and the switch is on) or one voxel at a time: the same normals bit for bit. setVectorPath
/// switches it for the whole process (for tests and benchmarks) and returns what it was.
bool vectorPathEnabled();
bool setVectorPath(bool on);
} // namespace normals_detail

/// The free-space rule alone, for the voxels without a station (pts.station == NO_STATION) and with a normal: flips
/// normals[v] in place. estimateNormals calls it; an accelerator that orients only toward scanners calls it after.
void orientByFreeSpace(const NormalsConfig& cfg, const SparseGrid& grid, const Downsampled& pts,
                       std::vector<glm::vec3>& normals);
/// The free-space rule marched as model_build.h states it (five voxel lookups at every half-voxel sample), which
/// estimateNormalsReference uses; orientByFreeSpace gives the same normals bit for bit through per-brick masks.
void orientByFreeSpaceReference(const NormalsConfig& cfg, const SparseGrid& grid, const Downsampled& pts,
                                std::vector<glm::vec3>& normals);

/// The radius in voxels that a config gives for voxel size h (for tests and the GPU kernel).
double normalRadiusVoxels(const NormalsConfig& cfg, double voxelSize);

/// Integer voxel offsets d with |d|² ≤ r², r in voxels, x-major; the neighbourhood both paths use.
std::vector<glm::ivec3> sphereOffsets(double radiusVoxels);

/// The radius (voxels) of the second, smaller PCA neighbourhood: max(2, radius / 2). Where a surface is narrower
/// than the whole sphere (a 28 cm stair tread at 7 cm voxels, a floor strip beside a wall) the inner sphere still
/// sees one plane; the two fits are blended by flatness. (At 1.5 voxels the inner sphere of a tread's back row holds
/// three rows of voxels across the stair's slope — tread, itself, the riser's foot — that fit a tilted plane well.)
double innerRadiusVoxels(double radiusVoxels);

/// Moves the offsets within innerRadius to the front (stable: x-major within each part) and returns their count:
/// the inner sphere is then a prefix of the list both paths loop over.
size_t partitionInner(std::vector<glm::ivec3>& offsets, double innerRadius);

/// The radius (voxels) of the wide fallback sphere: radius · wideRadiusFactor, at most 8 (the brick lookup's reach);
/// equal to radiusVoxels when the fallback is off.
double wideRadiusVoxels(const NormalsConfig& cfg, double radiusVoxels);

/// The offsets both paths loop over, in their order: the inner sphere (refinedEdges), the rest of the radius sphere,
/// then the wide fallback's shell. `inner` and `whole` receive the ends of the first two parts.
std::vector<glm::ivec3> normalOffsets(const NormalsConfig& cfg, double radiusVoxels, size_t& inner, size_t& whole);

// ── classification ───────────────────────────────────────────────────────────────────────────────────────────────
struct ClassifyConfig {
    double maxSlopeDeg = 20; ///< ε: a point is a walk-surface point when its normal is within ε of +Z. (0, 90).
};

/// Stage "classify": 1 where the normal is defined and angle(n, +Z) < ε.
Result<std::vector<uint8_t>> classifyWalk(Context& ctx, const ClassifyConfig& cfg,
                                          const std::vector<glm::vec3>& normals);

// ── walk surfaces ────────────────────────────────────────────────────────────────────────────────────────────────
/// Stage "level treads" (findLevelTreads): walk points on stair treads at voxels as coarse as a tread.
struct TreadConfig {
    bool enabled = true;
    /// Height band (m) around a voxel's centroid in which its neighbours' centroids count as level with it: a tread's
    /// centroids lie within the range noise of its plane, its risers are at least 10 cm. (0, 0.1).
    double band = 0.01;
    /// The level neighbours (the voxel itself included; within 2 voxels in x and y) must number at least this.
    int minPoints = 5;
    /// Their spread across must exceed that of a plane at the slope limit by this factor. > 1.
    double spreadMargin = 1.25;
    /// Only voxels and neighbours whose oriented normal is within this of +Z (degrees): the flight's slope (about
    /// 30-40°) and a nosing's mixed voxels (60-70°), never a wall or a riser (90°), a ceiling or a soffit (facing
    /// down).
    double maxTiltDeg = 70;
    /// The shallowest tread looked for (m; 0.28 m, ADA 2010 504.2). The stage runs only where the normals' radius
    /// exceeds half of it, where their spheres straddle a tread and its risers; at finer voxels (the density's
    /// 3.16 cm: a 9.5 cm radius) the normals resolve the treads themselves and the model is left as they give it.
    double minTread = 0.28;
    /// A level line (a tread with one voxel column free of riser points, at a voxel as coarse as half a tread) is a
    /// tread where the flight repeats around it: a tread one riser above on one side and one below on the other, each
    /// between minTread / 2 and maxTread (m) away across the line, equally far within a voxel. (minTread, 1].
    double maxTread = 0.45;
    /// The risers looked for (m): [minRiser, maxRiser], the two around a line equal within riserTolerance. Stairs
    /// are 10-18 cm (ADA 2010 504.2), the 20 cm bound allows for the centroids' noise. 0 < minRiser < maxRiser ≤ 0.3.
    double minRiser = 0.1, maxRiser = 0.2;
    double riserTolerance = 0.03;
};

/// Stage "level treads": the voxels that are not walk points by their normal (facing up, steeper than maxSlopeDeg)
/// but whose up-facing neighbours within 2 voxels across and cfg.band in height spread over an area wider than a
/// plane at maxSlopeDeg allows: the treads of a flight whose normals' spheres (normalRadius, m), at a voxel as coarse
/// as a tread, see the flight as one slope. Voxel indices, ascending; none where normalRadius ≤ cfg.minTread / 2.
/// Errors: inputs that do not match the grid, parameters out of range.
Result<std::vector<uint32_t>> findLevelTreads(Context& ctx, const TreadConfig& cfg, double maxSlopeDeg,
                                              double normalRadius, const SparseGrid& grid,
                                              const std::vector<glm::vec3>& points,
                                              const std::vector<glm::vec3>& normals,
                                              const std::vector<uint8_t>& isWalk);

/// Stage "lattice heights" (levelLatticeWalkSurfaces): walk-surface heights on a scan quantised to a lattice.
struct LatticeConfig {
    bool enabled = true;
    /// A voxel's centroid counts as on its centre within this fraction of the voxel on every axis. (0, 0.5). Float
    /// rounding of a lattice's coordinates is far below it; the mean of raw points almost never lies so close.
    double centreTolerance = 0.01;
    /// The scan is a lattice (at the voxel's pitch) when at least this fraction of the voxels have their centroid on
    /// the centre. (0.5, 1].
    double minFraction = 0.9;
    /// Columns (in x and y, at the same level) around a single walk voxel in which the two-layer columns of its floor
    /// are looked for. [1, 4].
    int reach = 2;
    /// An edge cell (the top of its column, level with a walk cell beside it) walks when its normal is within this of
    /// +Z (degrees): a tread's nosing cell that also holds the riser (45-70°), never a wall's top face seen from the
    /// side (90°) or a cell facing down. (0, 90).
    double maxEdgeTiltDeg = 70;
};

struct LatticeHeights {
    double pitch = 0; ///< the lattice pitch (m, = the voxel); 0: the scan is not a lattice and nothing moves
    /// (voxel index, new local z): the walk points put on the boundary between the two layers of their floor.
    std::vector<std::pair<uint32_t, float>> heights;
    /// Voxel indices, ascending: the edge cells made walk points (their normal set to +Z, as a level tread's).
    std::vector<uint32_t> edges;
    /// Voxel indices, ascending: walk cells under the top of a stack of three or more in a column (a riser taken
    /// for level), no longer walk points.
    std::vector<uint32_t> stacked;
    /// How many of the heights are their level patch's (a surface whose heights all lie within one pitch: at the
    /// height most of its points have), not the one their column's cells gave.
    size_t levelled = 0;
};

/// Stage "lattice heights". On a lattice scan (most centroids on their voxel's centre: one point per occupied cell
/// at a voxel equal to the pitch) a level surface on a cell boundary occupies the cells on both sides of it, so its
/// walk points take two heights one pitch apart. The walk surface is then the boundary: where a column holds exactly
/// two walk voxels one above the other both points are put on the face between them, and so is a single walk voxel
/// of that floor (within cfg.reach columns the walk cells show it on one side of its level only: singles one level
/// up or down, or two-layer columns on one face, at least half as many as the singles at its level); first, a surface's
/// edge cell (the top of its column, facing up within cfg.maxEdgeTiltDeg and level with a walk cell beside it), whose
/// normal the riser or side below it tilted, is made a walk point, so a tread split by a boundary keeps its front row.
/// A stack of three or more walk cells in a column is a face, not a surface: only its top cell stays a walk point; so
/// is any run of three or more occupied cells: none of its cells walks but its top and bottom, and those only level
/// with a surface cell beside them. Any other walk point keeps its centre: the surface lies within half a pitch of it.
/// Last, a level patch (walk points joined through neighbouring columns within half a pitch) whose heights lie within
/// one pitch goes to the height most of its points have: one height per tread, floor and landing. Either way the walk
/// height is known to ± pitch / 2 (model.json "lattice"). Off a lattice it returns pitch 0 and no heights, and the
/// model is as without it. Errors: inputs that do not match the grid, parameters out of range.
Result<LatticeHeights> levelLatticeWalkSurfaces(Context& ctx, const LatticeConfig& cfg, const SparseGrid& grid,
                                                const std::vector<glm::vec3>& points,
                                                const std::vector<glm::vec3>& normals,
                                                const std::vector<uint8_t>& isWalk);

struct SurfacesConfig {
    /// Horizontal reach of the voxel adjacency (voxels, 1–4): walk voxels within this many voxels in x and y and one
    /// voxel in z are neighbours. 2 bridges the one-voxel holes of sparse, grazing-angle floor sampling.
    int reach = 2;
    /// Height continuity (metres): neighbours join only when their centroids differ in z by at most this; 0 = one
    /// voxel. Stair risers (≥ 0.1 m) are far above it, so each tread is its own surface.
    double maxHeightStep = 0;
    /// Surfaces smaller than this footprint (m²) are dropped as fragments (their points get surface id -1).
    double minArea = 0.1;
    /// Gaps in the walk points up to this wide (m) are bridged where both sides are one level (heights within the
    /// height continuity): along x, y and the diagonals, from a walk voxel whose next column holds no voxel at its
    /// level to the first column that does, when that holds a walk voxel of the same level and the columns between
    /// hold no voxel from a voxel below the floor to bridgeClearHeight above it (no wall foot, no furniture). The
    /// shadow behind a chair leg, unseen strips between sparse scan lines, a lattice export's missing cells. [0, 1].
    double maxGap = 0.3;
    /// How high above the floor (m) the columns of a bridged gap must be empty: a wall or a cabinet standing in the
    /// gap has points there even where its foot was not seen. > 0.
    double bridgeClearHeight = 0.5;
    /// Under a scanner station (given to growWalkSurfaces), gaps up to 2 × this (m) are bridged where the gap starts
    /// within this of the station horizontally and 0.3 m or more below it: the floor a scanner never sees under
    /// itself (its blind cone, about 1.4 m across at 1.6 m with the tripod's −60°). 0 = off.
    double blindRadius = 2.0;
};

struct SurfaceResult {
    std::vector<int32_t> surfaceId;    ///< per point: index into surfaces, or -1
    std::vector<WalkSurface> surfaces; ///< sorted by area, largest first; id = index
    size_t droppedFragments = 0;
    size_t droppedPoints = 0;
};

/// Stage "surfaces": region growing of walk points over voxel adjacency with height continuity, then gap bridging
/// (SurfacesConfig::maxGap). Area is the number of occupied (x, y) voxel columns × h²; the height range and centroid
/// are over the surface's points.
/// `stations`: the scanner positions (local metres), for the blind spots under them; may be empty.
Result<SurfaceResult> growWalkSurfaces(Context& ctx, const SurfacesConfig& cfg, const SparseGrid& grid,
                                       const std::vector<glm::vec3>& points, const std::vector<uint8_t>& isWalk,
                                       const std::vector<glm::vec3>& stations = {});

// ── the whole pipeline ───────────────────────────────────────────────────────────────────────────────────────────
enum class Device { Auto, Cpu, Gpu };
Result<Device> parseDevice(const std::string& text); ///< "auto" | "cpu" | "gpu"
const char* deviceName(Device d);

/// Another device for the per-voxel stages, with the CPU reference's signatures and results (within the tolerances
/// of the GPU acceptance tests). gpu::ModelKernels implements it; host/ knows nothing of Vulkan.
class ModelAccelerator {
  public:
    virtual ~ModelAccelerator() = default;
    virtual std::string deviceName() const = 0;
    virtual Result<Downsampled> downsample(Context& ctx, const DownsampleConfig& cfg, const SparseGrid& grid,
                                           const PointCloud& cloud) = 0;
    virtual Result<std::vector<glm::vec3>> normals(Context& ctx, const NormalsConfig& cfg, const SparseGrid& grid,
                                                   const Downsampled& points,
                                                   const std::vector<glm::dvec3>& scannerOrigins) = 0;
    virtual Result<std::vector<uint8_t>> classify(Context& ctx, const ClassifyConfig& cfg,
                                                  const std::vector<glm::vec3>& normals) = 0;
};

struct ModelConfig {
    /// grid.voxelSize > 0 is used as given. Otherwise the voxel is the larger of 1/√grid.density and the scan's own
    /// point spacing (estimatePointSpacing, rounded to the nearest size that divides 1 m) when voxelFromSpacing is set:
    /// a scan sparser than the density asks for (a lattice export, a preset scanned at few points) would leave one
    /// point per voxel with empty voxels between, so walk surfaces fall apart and the normals' spheres hold too few
    /// points.
    GridConfig grid;
    bool voxelFromSpacing = true;
    DownsampleConfig downsample;
    NormalsConfig normals;
    ClassifyConfig classify;
    TreadConfig treads;
    LatticeConfig lattice;
    SurfacesConfig surfaces;
    /// Auto prefers the accelerator (the GPU) when one is given, else the CPU reference; Gpu demands it.
    Device device = Device::Auto;
};

struct ModelBuild {
    EnvironmentModel model; ///< model.voxelFrom and model.pointSpacing say how its voxel was chosen
    SparseGrid grid;
    size_t droppedFragments = 0;
};

/// Steps grid → downsample → normals → classify → surfaces on the chosen device (`accelerator`: the GPU, or null).
/// Grid and surfaces always run on the CPU. Errors: an empty cloud, bad config values (named), Device::Gpu without
/// an accelerator.
Result<ModelBuild> buildEnvironmentModel(Context& ctx, const ModelConfig& cfg, const PointCloud& cloud,
                                         ModelAccelerator* accelerator = nullptr);

} // namespace host
