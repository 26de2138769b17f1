#pragma once
// Registration of scans without poses (one module header; one source file per stage):
//
//   PointCloud per scan ──sample──▶ ScanSample (voxel centroids + PCA normals, the scan's own frame)
//        ──level──▶ Levelling (the dominant floor normal turned to +Z: the tilt)
//        ──coarse──▶ CoarseCandidate list (yaw from the wall directions' histograms, then x, y from the correlation of
//                     the wall occupancy in plan and z from the floor heights where the plans overlap)
//        ──icp──▶ IcpResult (point-to-plane ICP on the samples against the map of the scans registered so far)
//   = Registration: a 4×4 pose per scan, its overlap and residual RMS, or the reason it did not register.
//
// The common frame is the reference scan's (scan 0) levelled: its pose is a pure rotation about its centroid that
// turns its floor normal to +Z, so the registered scans lie where scan 0 lay, level. Every pose maps the scan's file
// coordinates (world metres, as the reader returns them: origin + positions) into that frame.
//
// Scans are added one at a time to a growing map: each pass tries every scan still pending against the map (coarse
// candidates, each refined by ICP, the one with the largest overlap kept) and accepts it when its overlap reaches
// RegisterConfig::minOverlap and its ICP converged; passes repeat while one adds a scan. Then every scan is refined
// again against all the others (RegisterConfig::refineSweeps), and every posed scan is checked against the other
// stations' free space (checkFreeSpace: a scan placed where another station saw through it is refused). A scan that
// never registers keeps no pose: its ScanPose says why (overlap too small, ICP not converged, no floor, seen
// through), never a guess.
//
// Units: metres and degrees in the configs; each stage converts to its own units once, at its top.

#include "core/result.h"
#include "io/point_cloud.h"

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace host {

class Context;

// ── sample ───────────────────────────────────────────────────────────────────────────────────────────────────────
struct SampleConfig {
    /// Voxel of the down-sampling (metres), [0.01, 1]: one centroid per occupied voxel. The ICP's accuracy does not
    /// hang on it (a plane's centroids lie on the plane), its cost and reach do.
    double voxelSize = 0.05;
    /// PCA neighbourhood radius (metres) of the normals; 0 = three voxels.
    double normalRadius = 0;
    /// A scan with fewer samples (voxels with a normal) than this is refused: BadInput naming it. ≥ 10.
    size_t minSamples = 200;
};

/// A scan's voxel model: the samples the other stages read. Immutable once built.
struct ScanSample {
    std::string source;               ///< the scan's file name, for messages
    glm::dvec3 origin{0.0};           ///< the cloud's local origin (world metres); points are relative to it
    std::vector<glm::dvec3> points;   ///< voxel centroids with a normal, metres, relative to `origin`
    std::vector<glm::vec3> normals;   ///< unit, one per point, toward the scanner (or the free side)
    glm::dvec3 centroid{0.0};         ///< mean of `points`
    std::vector<glm::dvec3> stations; ///< scanner positions, relative to `origin` (may be empty)
    /// The voxel centroids with no normal, relative to `origin`: returns all the same, which bound the space the
    /// scanner saw empty (a wall seen at a grazing angle is too sparse for a normal; checkFreeSpace).
    std::vector<glm::dvec3> bare;
    /// The samples' spacing (metres): the 90th percentile of the distance from a sample to its nearest other sample.
    /// About the voxel where the scan is denser than the voxel; larger where it is sparser (the points far apart at
    /// range, where the overlap with other scans mostly lies), and there a sample's nearest neighbour in another scan
    /// lies that far off on the same surface.
    double spacing = 0;
};

/// Stage "sample" (timed by registerScans). Errors: BadInput naming the scan when it is empty or has fewer than
/// minSamples samples; a bad voxel size.
Result<ScanSample> sampleScan(Context& ctx, const SampleConfig& cfg, const PointCloud& cloud);

// ── level ────────────────────────────────────────────────────────────────────────────────────────────────────────
struct LevelConfig {
    /// The floor normal is looked for within this many degrees of +Z (a tripod's bubble is good to 1–2°), (0, 45].
    double maxTiltDeg = 15;
    /// Normals within this many degrees of the histogram's peak belong to the horizontal planes that are fitted,
    /// (0, 10].
    double bandDeg = 3;
    /// Fewer samples than this on horizontal planes: no floor, the scan cannot be levelled. ≥ 10.
    size_t minSupport = 100;
};

struct Levelling {
    glm::dmat3 rotation{1.0}; ///< turns the floor normal to +Z (the smallest such rotation)
    glm::dvec3 floorNormal{0, 0, 1};
    double tiltDeg = 0; ///< angle between the floor normal and +Z before levelling
    size_t support = 0; ///< samples on the fitted horizontal planes
};

/// Gravity from the dominant floor normal: the peak of the normals' histogram near ±Z, then the common normal of the
/// horizontal planes around it (every sample within bandDeg of the peak, each plane centred on its own height, one
/// PCA), so floors and ceilings at several heights all count. BadInput naming the scan: no horizontal plane.
Result<Levelling> levelScan(const LevelConfig& cfg, const ScanSample& scan);

// ── coarse ───────────────────────────────────────────────────────────────────────────────────────────────────────
struct CoarseConfig {
    double yawBinDeg = 0.5;     ///< bin of the wall-direction histograms (degrees), [0.1, 5]
    int maxYawCandidates = 4;   ///< yaw hypotheses tried (each peak of the correlation and its turn by 180°), ≥ 1
    double yawPeakRatio = 0.35; ///< a secondary yaw peak counts when at least this fraction of the highest, (0, 1]
    double cellSize = 0.2;      ///< plan cell of the wall occupancy (metres), [0.02, 1]
    double heightBin = 0.02;    ///< bin of the floor-height histograms (metres), [0.005, 0.5]
    double wallMaxNz = 0.3;     ///< a sample with |n.z| below this is on a wall, [0, 1)
    double floorMinNz = 0.95;   ///< a sample with |n.z| above this is on a floor or ceiling, (0, 1]
    /// Yaw hypotheses within this many degrees of the placement as given, [0, 180]: 180 searches every yaw; the
    /// registration narrows it when the scans' frames are trusted (RegisterConfig::approximatePoses).
    double maxYawDeg = 180;
    /// Plan shifts (metres, beyond the turn about the pivot) at most this long, ≥ 0; 0 searches every shift.
    double maxShift = 0;
    /// Height shifts at most this long (metres), ≥ 0; 0 = up to 10 m.
    double maxHeightShift = 0;
};

/// A hypothesis: the levelled scan turned by `yawRad` about +Z through the pivot, which is `rotation` then `shift`,
/// lies on the levelled map.
struct CoarseCandidate {
    double yawRad = 0;
    glm::dmat3 rotation{1.0}; ///< about +Z at the local origin
    glm::dvec3 shift{0.0};    ///< metres, applied after `rotation`
    double score = 0;         ///< fraction of the scan's wall cells that land on the map's walls, [0, 1]
};

/// Both inputs levelled, in one local frame (metres); yaws turn about `pivot` (the scan's centroid). Candidates best
/// first; empty when either has no wall.
std::vector<CoarseCandidate> coarseAlign(const CoarseConfig& cfg, const std::vector<glm::dvec3>& mapPoints,
                                         const std::vector<glm::vec3>& mapNormals,
                                         const std::vector<glm::dvec3>& scanPoints,
                                         const std::vector<glm::vec3>& scanNormals, const glm::dvec3& pivot);

// ── icp ──────────────────────────────────────────────────────────────────────────────────────────────────────────
struct IcpConfig {
    int maxIterations = 80;        ///< ≥ 1
    double startDistance = 0.5;    ///< pairs farther apart than this (metres) are not matched at first, > 0
    double endDistance = 0.05;     ///< the distance shrinks to this (metres) as the ICP settles; the overlap's, > 0
    double maxNormalAngleDeg = 30; ///< pairs whose normals differ more are not matched, (0, 90]
    double convergedRotationDeg = 1e-4; ///< converged when one step turns less than this and
    double convergedTranslation = 1e-5; ///< moves less than this (metres)
    /// Turns about +Z only (both scans levelled: their tilts stay as they are).
    bool lockTilt = false;
    /// No turn at all, translation only (the yaw already agreed).
    bool lockYaw = false;
    /// No plan (x, y) translation: with lockYaw, heights only.
    bool lockPlan = false;
    /// No height (z) translation: the plan and the turns only.
    bool lockHeight = false;
    /// Metres, ≥ 0: in the figures of the result (overlap, walls, constraint, RMS), a pair farther apart than the
    /// end distance, by at most this much more, still counts when the source sample lies within half the end
    /// distance of the target's plane. A sparse scan's nearest sample on the same wall lies up to its spacing away
    /// (ScanSample::spacing; 10–15 cm on the office's far walls at 20,000 points per station), so at 5 cm most of its
    /// overlap would go uncounted. The steps do not use it (pairs that come and go each step keep the ICP from
    /// settling). 0: off.
    double planeReach = 0;
};

/// The points and normals an ICP matches against, in a k-d tree for nearest-neighbour queries (exact, at any match
/// distance). Immutable once built; queries are const and thread-safe.
class IcpTarget {
  public:
    IcpTarget(std::vector<glm::dvec3> points, std::vector<glm::vec3> normals);
    /// Index of the nearest point within `maxDistance` of p, or -1.
    int64_t nearest(const glm::dvec3& p, double maxDistance) const;
    /// Appends to `out` the indices (into points()) of every point within `radius` of p.
    void within(const glm::dvec3& p, double radius, std::vector<uint32_t>& out) const;
    /// The points and normals (in the tree's order, not the order given).
    const std::vector<glm::dvec3>& points() const { return m_points; }
    const std::vector<glm::vec3>& normals() const { return m_normals; }

  private:
    static constexpr size_t LEAF = 8; ///< points per leaf
    void build(std::vector<uint32_t>& order, size_t b, size_t e);
    void search(size_t b, size_t e, const glm::dvec3& p, double& best2, int64_t& found) const;
    void gather(size_t b, size_t e, const glm::dvec3& p, double r2, std::vector<uint32_t>& out) const;
    std::vector<glm::dvec3> m_points;
    std::vector<glm::vec3> m_normals;
    std::vector<uint8_t> m_axis;     ///< split axis of the node whose median is point m (the middle of its range)
    glm::dvec3 m_lo{0.0}, m_hi{0.0}; ///< the points' bounding box
};

struct IcpResult {
    glm::dmat4 transform{1.0}; ///< source frame → target frame
    double rms = 0;            ///< point-to-plane residual RMS (metres) over the pairs within endDistance
    double overlap = 0;        ///< fraction of the source samples with a pair within endDistance, [0, 1]
    /// The same fraction among the source's wall samples (|n.z| < 0.3): the floor alone lies on any floor, so only
    /// the walls say that two scans' plans agree.
    double wallOverlap = 0;
    /// How well the pairs pin the translation, [0, 1/3]: the smallest eigenvalue of the pairs' Σ w n nᵀ per pair;
    /// near 0 the scan can slide along some direction (a corridor's walls all run one way) and the pose is not fixed.
    double constraint = 0;
    size_t pairs = 0;
    int iterations = 0;
    bool converged = false; ///< the last step was below both convergence limits at endDistance
};

/// Point-to-plane ICP from `initial`: each step matches every source sample to its nearest target sample (within the
/// current distance, oriented normals within maxNormalAngleDeg), solves the linearised 6-DOF least squares with Huber
/// weights and applies the step; the distance shrinks from startDistance to endDistance. Too few pairs (< 6) stops it
/// unconverged.
IcpResult icpPointToPlane(const IcpConfig& cfg, const IcpTarget& target, const std::vector<glm::dvec3>& sourcePoints,
                          const std::vector<glm::vec3>& sourceNormals, const glm::dmat4& initial);

/// A target placed in the common frame: its points and normals under `pose`.
struct PosedTarget {
    const IcpTarget* target = nullptr;
    glm::dmat4 pose{1.0};
};

/// The same against several targets at once (each scan against each of the others, the sum over every pair
/// minimised: a sample pairs with its nearest point in each target, not only with the nearest of them all, so scans
/// still misplaced pull toward their mean instead of holding the sample on the nearest one's layer). The overlap
/// counts a sample once however many targets it pairs with; the constraint is per pair.
IcpResult icpPointToPlane(const IcpConfig& cfg, const std::vector<PosedTarget>& targets,
                          const std::vector<glm::dvec3>& sourcePoints, const std::vector<glm::vec3>& sourceNormals,
                          const glm::dmat4& initial);

// ── residual ─────────────────────────────────────────────────────────────────────────────────────────────────────
struct ResidualConfig {
    /// The other scans' points within this radius (metres) of a query point fit the plane it is measured against.
    double radius = 0.05;
    /// Fewer neighbours than this: the point is off the overlap. ≥ 3.
    size_t minNeighbours = 8;
    /// Residuals at most this large (metres) are the inliers the RMS is taken over.
    double inlierThreshold = 0.03;
    /// Query points at most (an even subsample of the scan's points beyond).
    size_t maxQueries = 50000;
};

/// The residual of a scan against the others on their overlap, at full resolution (residual.cpp).
struct OverlapResidual {
    double rms = 0;             ///< over the inliers (metres)
    double allRms = 0;          ///< over every overlap point (metres)
    double robustSigma = 0;     ///< 1.4826 × the median |residual| (metres)
    double inlierThreshold = 0; ///< metres
    double radius = 0;          ///< the plane neighbourhood (metres)
    double inlierFraction = 0;  ///< inliers / overlap points
    size_t queries = 0;         ///< points measured
    size_t overlapPoints = 0;   ///< of them, those with a plane of the others' points around them
    size_t inliers = 0;
    /// The same on the walls alone (planes with |n.z| < 0.3): two floors at one height agree whatever the yaw, so
    /// only the walls say that the plans do.
    size_t wallPoints = 0;
    double wallRms = 0, wallRobustSigma = 0, wallInlierFraction = 0;
};

/// Each query point's signed distance to the plane of `target`'s points within cfg.radius (edges and corners, where
/// no plane fits, left out). `leaveOneOut`: the query points are the target's own, each left out of its own plane:
/// the scan's noise floor, the residual a perfect registration would still have.
OverlapResidual overlapResidual(const ResidualConfig& cfg, const IcpTarget& target,
                                const std::vector<glm::dvec3>& queries, bool leaveOneOut);

// ── free space ───────────────────────────────────────────────────────────────────────────────────────────────────
struct FreeSpaceConfig {
    /// Angular bin of each station's range image (degrees), [0.1, 10].
    double binDeg = 1.0;
    /// A sample this much nearer (metres) to another station's scanner than every return around its direction lies
    /// in the space that station saw empty, > 0. Larger than the samples' error (a voxel) and a wall's thickness is
    /// not needed: what it catches is a room laid 2 m off, a storey off, across a corridor.
    double margin = 0.2;
    /// A scan whose samples and the other stations' conflict on more than this fraction of those judged (the
    /// conflicts and the samples on the other's returns) is refused, [0, 1),
    double maxConflict = 0.1;
    /// when at least this many conflict.
    size_t minConflicts = 50;
};

/// One scan for the check: its samples in the common frame and, when known, its scanner's position there.
struct FreeSpaceScan {
    std::vector<glm::dvec3> points;
    /// More of the station's returns, not judged (the voxels without a normal): its range image holds them too.
    std::vector<glm::dvec3> returns;
    glm::dvec3 scanner{0.0};
    bool hasScanner = false; ///< without one it sees nothing (only its samples are judged by the others' views)
    bool active = true;      ///< false: not posed, left out
};

struct FreeSpaceVerdict {
    bool refused = false;
    double conflict = 0;  ///< conflicts / (conflicts + agreeing), with the scans still trusted when it was judged
    size_t conflicts = 0; ///< its samples in the others' free space, and theirs in its own
    size_t agreeing = 0;  ///< samples of either on the other's returns
    int worstOther = -1;  ///< the scan it conflicts with most, -1 when none
};

/// Every active scan's samples judged by every other station's range image, and the other way round; the scan that
/// conflicts most (beyond cfg.maxConflict and cfg.minConflicts) is refused, then the others judged again without it,
/// until none is beyond (freespace.cpp).
std::vector<FreeSpaceVerdict> checkFreeSpace(const FreeSpaceConfig& cfg, const std::vector<FreeSpaceScan>& scans);

// ── pose graph ───────────────────────────────────────────────────────────────────────────────────────────────────
struct PoseGraphConfig {
    /// Two poses of a station agree (a loop closes) when they put its pivot at most this far apart (metres) and
    double loopShift = 0.05;
    /// turn it by at most this much (degrees).
    double loopAngleDeg = 0.5;
    /// Metres of residual that one radian of yaw weighs in the adjustment, > 0.
    double angleWeight = 5;
    /// Gauss-Newton iterations of the adjustment, ≥ 0.
    int iterations = 10;
};

/// One hypothesis of an edge: the pose of station b in station a's frame (levelled: a turn about +Z and a shift).
struct PoseGraphCandidate {
    glm::dmat4 relative{1.0};
    double score = 0; ///< its fit (overlap plus wall overlap): higher is better
};

struct PoseGraphEdge {
    size_t a = 0, b = 0;
    std::vector<PoseGraphCandidate> candidates; ///< distinct poses of b in a's frame that fit
};

struct PoseGraphSolution {
    std::vector<glm::dmat4> poses;            ///< per node, in node 0's frame (node 0 is the identity)
    std::vector<bool> posed;                  ///< false: no chain of chosen edges reaches node 0
    std::vector<int> chosen;                  ///< per edge, the candidate kept, or -1 (none agrees with the loops)
    std::vector<std::vector<size_t>> support; ///< per edge and candidate, the triangles that agree with it
    double worstEdgeShift = 0;    ///< after the adjustment, the largest disagreement of a chosen edge (metres)
    double worstEdgeAngleDeg = 0; ///< and of turn (degrees)
};

/// Chooses one candidate per edge so that the loops close (the candidates ranked by how many triangles a–k–b compose
/// to them within loopShift and loopAngleDeg, then by score; Kruskal over them: a candidate joining two groups of
/// stations is taken, one within a group only where it agrees with the poses there, else the edge's next candidate
/// may), then adjusts every posed node's (yaw, x, y, z) by Gauss-Newton over the chosen edges, node 0 fixed.
/// `pivots` (a point of each node, in its own frame: its centroid) is where poses are compared.
PoseGraphSolution solvePoseGraph(const PoseGraphConfig& cfg, const std::vector<glm::dvec3>& pivots,
                                 const std::vector<PoseGraphEdge>& edges);

/// The nearest pose to `m` that turns about +Z only, agreeing with it at `pivot`.
glm::dmat4 yawOnly(const glm::dmat4& m, const glm::dvec3& pivot);

// ── the whole registration ───────────────────────────────────────────────────────────────────────────────────────
struct RegisterConfig {
    SampleConfig sample;
    LevelConfig level;
    CoarseConfig coarse;
    IcpConfig icp;
    /// A scan registers when at least this fraction of its samples lies within icp.endDistance of the map, (0, 1],
    double minOverlap = 0.1;
    /// and at least this fraction of its wall samples (|n.z| < 0.3), [0, 1],
    double minWallOverlap = 0.1;
    /// and its pairs pin the translation at least this well (IcpResult::constraint), [0, 1/3].
    double minConstraint = 0.01;
    /// The scans' own frames are roughly registered already (within placementYawDeg of yaw and placementShift, as
    /// from E57 poses, a scanner's compass and GNSS or a coarse manual placement): every scan is refined from its
    /// placement as given against all the others at once (register.cpp jointScans: the yaws agreed on the wall
    /// azimuths, the heights on the floors' own planes within twice placementShift, then every scan's shift solved
    /// jointly, the plan within 1 m, then each yaw), in the frame the placements agree on (the mean shift and turn of
    /// the set is 0; the reference is no gauge). A scan the others cannot hold within twice placementShift of its
    /// placement, or that fails the acceptance (overlap, walls, constraint, converged, free space, held together with
    /// the largest group of posed scans), keeps no pose. Off, every yaw and shift is tried and the map grows from the
    /// reference.
    bool approximatePoses = false;
    double approximateYawDeg = 25; ///< degrees, (0, 180]
    /// Metres, > 0: how far from its placement as given a scan's centroid is searched with approximatePoses. The
    /// reference's own error counts: its frame turned by 10° moves a scan 10 m away by 1.7 m.
    double approximateShift = 4;
    /// Hypotheses whose fit (overlap plus wall overlap) is within this fraction of the best's fit alike, [0, 1).
    double ambiguityTolerance = 0.03;
    /// Samples per scan the ICP of each coarse hypothesis uses (an even subsample) to choose among them, ≥ 100.
    size_t candidateSamples = 4000;
    /// Coarse candidates refined by ICP per try (the best by coarse score), ≥ 1.
    int icpCandidates = 3;
    /// Sweeps of the final refinement of every scan against all the others, ≥ 0.
    int refineSweeps = 2;
    /// The full-resolution residual of every registered scan against the others (ScanPose::residual).
    ResidualConfig residual;
    /// With approximatePoses: the stations are registered by a pose graph instead of one by one (every pair whose
    /// plans as placed meet fitted on its own, one candidate per edge chosen so that the loops close, then one
    /// adjustment; register.cpp graphScans). Off by default: on the office it does not yet recover the stations
    /// (docs/design/register.md).
    bool poseGraph = false;
    /// With approximatePoses: the pose graph's loop check and adjustment.
    PoseGraphConfig graph;
    /// With approximatePoses: distinct candidate poses kept per pair of stations, ≥ 1.
    int pairCandidates = 4;
    /// With approximatePoses, each scan's placement is good to this shift (metres, > 0) and yaw (degrees, (0, 180]):
    /// a pair's candidate may move the second scan's centroid by at most twice the shift plus the yaw's lever over
    /// the distance between the two centroids, up or down by at most twice the shift, and turn it by at most twice
    /// the yaw; beyond, it is no candidate (a floor laid on the ceiling, a room a storey on).
    double placementShift = 1.0;
    double placementYawDeg = 10;
    /// Points of the other scans the residual measures against at most (an even subsample beyond), ≥ 1000.
    size_t residualTargetPoints = 2000000;
    /// The posed scans' check against the stations' free space (checkFreeSpace): a scan placed where another station
    /// saw through it is refused, and says which.
    bool checkFreeSpace = true;
    FreeSpaceConfig freeSpace;
    /// The ICP's planeReach raised to the sparsest scan's spacing beyond the voxel (ScanSample::spacing − voxel), in
    /// the overlap and in the joint shift step's pairs, so they hold at the scans' own density.
    bool reachFromSpacing = true;
    /// With approximatePoses: after each scan's yaw refined alone against the others, every scan's yaw and shift
    /// solved once more together at the end distance (jointScans), so a chain of stations shares one yaw instead of
    /// adding each one's small error (at 600 k points, seed 21, the mezzanine lay 11–15 mm off without it).
    bool jointYaw = true;
};

/// One scan's outcome.
struct ScanPose {
    std::string source;
    bool registered = false;
    std::string reason;   ///< why it did not register (empty when it did)
    glm::dmat4 pose{1.0}; ///< file coordinates → common frame (world metres); identity when not registered
    /// Where the registration had the scan when it was refused (file coordinates → common frame), for diagnosis
    /// (tools/bench_register measures how far off the refused ones were); never a pose to apply. Identity when the
    /// scan never had one (no floor); equal to `pose` when registered.
    glm::dmat4 heldPose{1.0};
    double overlap = 0;     ///< with the other scans, [0, 1]
    double wallOverlap = 0; ///< of its wall samples with the other scans, [0, 1]
    double constraint = 0;  ///< how well its pairs pin the translation (IcpResult::constraint)
    double rms = 0;         ///< point-to-plane residual RMS on the overlap (metres)
    int iterations = 0;     ///< of the last ICP
    bool converged = false; ///< the last ICP converged
    double tiltDeg = 0;     ///< the levelling's tilt
    double coarseScore = 0; ///< of the chosen coarse candidate (0 for the reference)
    size_t samples = 0;     ///< voxel samples the ICP used
    /// Its full-resolution points against the other registered scans' on their overlap (residual.cpp): the RMS on
    /// the inliers, their fraction and threshold, the walls' own figures. Zero when it did not register.
    OverlapResidual residual;
    /// The same measurement of the scan against itself, each point left out of its own plane: its noise floor.
    OverlapResidual noise;
    /// The free-space check (RegisterConfig::checkFreeSpace): its conflicts with the other posed scans.
    FreeSpaceVerdict freeSpace;
};

struct Registration {
    std::vector<ScanPose> scans; ///< in input order; scans[0] is the reference
    double voxelSize = 0;        ///< of the samples (metres)
    /// With approximatePoses, the pose graph: pairs fitted, edges with a fitting candidate, edges chosen (the others
    /// broke the loops), and the largest disagreement left on a chosen edge after the adjustment.
    size_t graphPairs = 0, graphEdges = 0, graphChosen = 0;
    double graphWorstShift = 0, graphWorstAngleDeg = 0;
    bool allRegistered() const;
    /// "scan_b.ply: overlap 3 % is below 20 %; ..." for the scans that did not register (empty when all did).
    std::string failures() const;
};

/// Registers the scans (each in its own frame; scans[0] is the reference). Timed as stage "register" with its phases
/// "register: sample", "register: level", "register: coarse", "register: icp", "register: refine" (each summed over
/// the scans), "register: free space", "register: held together", "register: residual" and, with approximatePoses,
/// the joint agreement's steps within "register: icp" ("register: joint yaw histograms", "… floor heights",
/// "… shifts", "… yaws", "… final"); progress under "register". Errors (BadInput,
/// naming the scan): fewer than two scans, an empty scan or one with too few samples, a config value out of range;
/// cancellation. A scan that does not register is no error: its ScanPose says why.
Result<Registration> registerScans(Context& ctx, const RegisterConfig& cfg, const std::vector<PointCloud>& scans);

/// BadInput naming the field when a config value is out of its limits.
Status checkRegisterConfig(const RegisterConfig& cfg);

} // namespace host
