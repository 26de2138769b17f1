// The registration's configuration check and its outcome's summaries (register.h).
#include "register/register.h"

#include <algorithm>

namespace host {

bool Registration::allRegistered() const {
    return std::all_of(scans.begin(), scans.end(), [](const ScanPose& s) { return s.registered; });
}

std::string Registration::failures() const {
    std::string out;
    for (const auto& s : scans)
        if (!s.registered) out += (out.empty() ? "" : "; ") + s.source + ": " + s.reason;
    return out;
}

Status checkRegisterConfig(const RegisterConfig& cfg) {
    auto bad = [](const std::string& what) { return Error::badInput("register: " + what); };
    if (!(cfg.sample.voxelSize >= 0.01 && cfg.sample.voxelSize <= 1)) return bad("voxel must be in [0.01, 1] m");
    if (!(cfg.sample.normalRadius >= 0)) return bad("normal radius must be >= 0 m");
    if (cfg.sample.minSamples < 10) return bad("minSamples must be >= 10");
    if (!(cfg.coarse.yawBinDeg >= 0.1 && cfg.coarse.yawBinDeg <= 5)) return bad("yaw bin must be in [0.1, 5] deg");
    if (cfg.coarse.maxYawCandidates < 1) return bad("maxYawCandidates must be >= 1");
    if (!(cfg.coarse.yawPeakRatio > 0 && cfg.coarse.yawPeakRatio <= 1)) return bad("yawPeakRatio must be in (0, 1]");
    if (!(cfg.coarse.cellSize >= 0.02 && cfg.coarse.cellSize <= 1)) return bad("plan cell must be in [0.02, 1] m");
    if (!(cfg.coarse.heightBin >= 0.005 && cfg.coarse.heightBin <= 0.5))
        return bad("height bin must be in [0.005, 0.5] m");
    if (!(cfg.coarse.wallMaxNz >= 0 && cfg.coarse.wallMaxNz < 1)) return bad("wallMaxNz must be in [0, 1)");
    if (!(cfg.coarse.floorMinNz > 0 && cfg.coarse.floorMinNz <= 1)) return bad("floorMinNz must be in (0, 1]");
    if (cfg.icp.maxIterations < 1) return bad("ICP iterations must be >= 1");
    if (!(cfg.icp.endDistance > 0) || !(cfg.icp.startDistance > 0))
        return bad("ICP start and end distances must be positive");
    if (!(cfg.icp.maxNormalAngleDeg > 0 && cfg.icp.maxNormalAngleDeg <= 90))
        return bad("ICP normal angle must be in (0, 90] deg");
    if (!(cfg.minOverlap > 0 && cfg.minOverlap <= 1)) return bad("minimum overlap must be in (0, 1]");
    if (!(cfg.ambiguityTolerance >= 0 && cfg.ambiguityTolerance < 1))
        return bad("ambiguityTolerance must be in [0, 1)");
    if (!(cfg.coarse.maxYawDeg >= 0 && cfg.coarse.maxYawDeg <= 180)) return bad("maxYawDeg must be in [0, 180]");
    if (!(cfg.approximateShift > 0)) return bad("approximateShift must be > 0 m");
    if (!(cfg.placementShift > 0)) return bad("placementShift must be > 0 m");
    if (!(cfg.placementYawDeg > 0 && cfg.placementYawDeg <= 180)) return bad("placementYawDeg must be in (0, 180]");
    if (cfg.pairCandidates < 1) return bad("pairCandidates must be >= 1");
    if (!(cfg.graph.loopShift > 0) || !(cfg.graph.loopAngleDeg > 0)) return bad("graph loop limits must be positive");
    if (!(cfg.graph.angleWeight > 0) || cfg.graph.iterations < 0)
        return bad("graph angleWeight must be > 0 and iterations >= 0");
    if (!(cfg.coarse.maxShift >= 0)) return bad("maxShift must be >= 0 m");
    if (!(cfg.coarse.maxHeightShift >= 0)) return bad("maxHeightShift must be >= 0 m");
    if (!(cfg.approximateYawDeg > 0 && cfg.approximateYawDeg <= 180))
        return bad("approximateYawDeg must be in (0, 180]");
    if (!(cfg.minWallOverlap >= 0 && cfg.minWallOverlap <= 1)) return bad("minimum wall overlap must be in [0, 1]");
    if (!(cfg.minConstraint >= 0 && cfg.minConstraint <= 1.0 / 3)) return bad("minConstraint must be in [0, 1/3]");
    if (cfg.candidateSamples < 100) return bad("candidateSamples must be >= 100");
    if (cfg.icpCandidates < 1) return bad("icpCandidates must be >= 1");
    if (cfg.refineSweeps < 0) return bad("refineSweeps must be >= 0");
    if (!(cfg.residual.radius > 0 && cfg.residual.radius <= 1)) return bad("residual radius must be in (0, 1] m");
    if (cfg.residual.minNeighbours < 3) return bad("residual minNeighbours must be >= 3");
    if (!(cfg.residual.inlierThreshold > 0)) return bad("residual inlier threshold must be > 0 m");
    if (cfg.residual.maxQueries < 1) return bad("residual maxQueries must be >= 1");
    if (cfg.residualTargetPoints < 1000) return bad("residualTargetPoints must be >= 1000");
    if (!(cfg.freeSpace.binDeg >= 0.1 && cfg.freeSpace.binDeg <= 10))
        return bad("free-space bin must be in [0.1, 10] deg");
    if (!(cfg.freeSpace.margin > 0)) return bad("free-space margin must be > 0 m");
    if (!(cfg.freeSpace.maxConflict >= 0 && cfg.freeSpace.maxConflict < 1))
        return bad("free-space maxConflict must be in [0, 1)");
    if (!(cfg.icp.planeReach >= 0)) return bad("ICP planeReach must be >= 0 m");
    return Ok{};
}

} // namespace host
