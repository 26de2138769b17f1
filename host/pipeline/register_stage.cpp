// The registration stage: scan files read one by one, registered (host/register), and register.json with a pose file
// per scan.
#include "pipeline/pipeline.h"

#include <cstdio>
#include <fstream>

namespace host {

namespace {

nlohmann::json rowMajor(const glm::dmat4& m) {
    nlohmann::json rows = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({m[0][r], m[1][r], m[2][r], m[3][r]});
    return rows;
}

std::string poseFileName(size_t index, const std::string& source) {
    char prefix[16];
    std::snprintf(prefix, sizeof prefix, "%02zu-", index);
    return prefix + std::filesystem::path(source).stem().string() + ".pose.txt";
}

} // namespace

Result<Registration> runRegisterStage(Context& ctx, const RegisterConfig& cfg,
                                      const std::vector<std::filesystem::path>& scans) {
    if (scans.size() < 2)
        return Error::badInput("registration needs at least two scans, got " + std::to_string(scans.size()));
    std::vector<PointCloud> clouds;
    {
        ScopedTimer t(ctx, "read");
        for (const auto& path : scans) {
            ReadReport report;
            auto c = readScan(path, &report);
            if (!c) return c.error();
            for (const auto& w : report.warnings) ctx.warn(w);
            if (c->empty()) return Error::badInput(path.string() + ": the scan holds no valid points");
            clouds.push_back(std::move(*c));
        }
    }
    ctx.info("registering " + std::to_string(scans.size()) + " scans");
    return registerScans(ctx, cfg, clouds);
}

nlohmann::json registrationJson(const Registration& reg, const nlohmann::json& timings) {
    nlohmann::json list = nlohmann::json::array();
    for (size_t i = 0; i < reg.scans.size(); ++i) {
        const auto& s = reg.scans[i];
        nlohmann::json j;
        j["file"] = s.source;
        j["registered"] = s.registered;
        j["reason"] = s.registered ? nlohmann::json(nullptr) : nlohmann::json(s.reason);
        j["pose"] = s.registered ? rowMajor(s.pose) : nlohmann::json(nullptr);
        if (s.registered) j["pose_file"] = poseFileName(i, s.source);
        j["overlap"] = s.overlap;
        j["wall_overlap"] = s.wallOverlap;
        j["constraint"] = s.constraint;
        j["rms_m"] = s.rms;
        j["icp_iterations"] = s.iterations;
        j["icp_converged"] = s.converged;
        j["tilt_deg"] = s.tiltDeg;
        j["coarse_score"] = s.coarseScore;
        j["samples"] = s.samples;
        auto residualJson = [](const OverlapResidual& r) {
            return nlohmann::json{{"rms_m", r.rms},
                                  {"inlier_threshold_m", r.inlierThreshold},
                                  {"inlier_fraction", r.inlierFraction},
                                  {"all_rms_m", r.allRms},
                                  {"robust_sigma_m", r.robustSigma},
                                  {"plane_radius_m", r.radius},
                                  {"points_measured", r.queries},
                                  {"overlap_points", r.overlapPoints},
                                  {"walls",
                                   {{"rms_m", r.wallRms},
                                    {"inlier_fraction", r.wallInlierFraction},
                                    {"robust_sigma_m", r.wallRobustSigma},
                                    {"overlap_points", r.wallPoints}}}};
        };
        // Full resolution, on the overlap with the other scans (the rms_m above is the voxel samples' ICP's).
        j["residual_full_resolution"] = s.registered ? residualJson(s.residual) : nlohmann::json(nullptr);
        j["noise_floor"] = s.registered ? residualJson(s.noise) : nlohmann::json(nullptr);
        // The free-space check: its samples in the other stations' free space and theirs in its own, over those judged.
        j["free_space"] = {{"conflict_fraction", s.freeSpace.conflict},
                           {"conflicts", s.freeSpace.conflicts},
                           {"agreeing", s.freeSpace.agreeing},
                           {"refused", s.freeSpace.refused},
                           {"most_with", s.freeSpace.worstOther >= 0
                                             ? nlohmann::json(reg.scans[size_t(s.freeSpace.worstOther)].source)
                                             : nlohmann::json(nullptr)}};
        list.push_back(j);
    }
    nlohmann::json out{{"reference", reg.scans.empty() ? "" : reg.scans[0].source},
                       {"frame", "the reference scan's frame, levelled about its centroid (floor normal to +Z)"},
                       {"pose_convention", "row-major 4x4, common = pose * file point (metres)"},
                       {"voxel_m", reg.voxelSize},
                       {"all_registered", reg.allRegistered()},
                       {"scans", list}};
    if (!timings.is_null()) out["timings_s"] = timings;
    return out;
}

Status writeRegistration(const Registration& reg, const std::filesystem::path& dir, const nlohmann::json& timings) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return Error::runtime(dir.string() + ": cannot create folder: " + ec.message());
    WS_TRY(writeText(dir / "register.json", registrationJson(reg, timings).dump(2) + "\n"));
    for (size_t i = 0; i < reg.scans.size(); ++i) {
        const auto& s = reg.scans[i];
        if (!s.registered) continue;
        std::string text = "# " + s.source + " into the registration's common frame (row-major; walkscan register)\n";
        char line[160];
        for (int r = 0; r < 4; ++r) {
            std::snprintf(line, sizeof line, "%.12g %.12g %.12g %.12g\n", s.pose[0][r], s.pose[1][r], s.pose[2][r],
                          s.pose[3][r]);
            text += line;
        }
        WS_TRY(writeText(dir / poseFileName(i, s.source), text));
    }
    return Ok{};
}

} // namespace host
