// Loading scenes by name or file, scanning them, and writing a scan with its truth and per-station files.
#include "scenes.h"

#include "io/e57.h"
#include "io/ply_writer.h"

#include <nlohmann/json.hpp>

#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>

namespace scenes {

host::Result<BuiltScene> loadScene(host::Context& ctx, const std::string& nameOrPath) {
    const std::filesystem::path p(nameOrPath);
    std::error_code ec;
    const bool isFile = p.extension() == ".json" || std::filesystem::exists(p, ec);
    if (isFile) {
        auto d = loadSceneFile(p);
        if (!d) return d.error();
        auto b = buildScene(ctx, *d);
        if (!b) return b.error().message.rfind(p.string(), 0) == 0 ? b.error() : b.error().withContext(p.string());
        return b;
    }
    auto d = presetDescription(nameOrPath);
    if (!d) return d.error();
    return buildScene(ctx, *d);
}

host::Result<ScanResult> scanScene(host::Context& ctx, const ScanConfig& cfg, const BuiltScene& scene) {
    return scanMesh(ctx, cfg, scene.mesh, scene.scanner, scene.stations);
}

host::Status writeScan(const std::filesystem::path& plyPath, const ScanResult& scan, const BuiltScene& scene,
                       const std::filesystem::path& stationsDir) {
    host::PlyWriteOptions opt;
    opt.comments.push_back("scene " + scene.name);
    WS_TRY(host::writePly(plyPath, scan.cloud, opt));
    WS_TRY(writeTruthFile(truthPathFor(plyPath), scene.truth));
    if (stationsDir.empty()) return host::Ok{};
    std::error_code ec;
    std::filesystem::create_directories(stationsDir, ec);
    if (ec) return host::Error::runtime(stationsDir.string() + ": cannot create folder: " + ec.message());
    nlohmann::json list = nlohmann::json::array();
    for (size_t s = 0; s < scan.stations.size(); ++s) {
        char base[32];
        std::snprintf(base, sizeof base, "station_%02zu", s);
        const auto sc = stationCloud(scan, s);
        host::PlyWriteOptions so;
        so.comments.push_back("scene " + scene.name + " station " + scan.stations[s].name +
                              " in its scanner frame; pose in " + base + ".pose.txt");
        WS_TRY(host::writePly(stationsDir / (std::string(base) + ".ply"), sc.cloud, so));
        const auto posePath = stationsDir / (std::string(base) + ".pose.txt");
        std::ofstream f(posePath, std::ios::trunc);
        if (!f) return host::Error::runtime(posePath.string() + ": cannot open for writing");
        char line[200];
        for (int r = 0; r < 4; ++r) {
            std::snprintf(line, sizeof line, "%.9f %.9f %.9f %.9f\n", sc.pose[4 * r], sc.pose[4 * r + 1],
                          sc.pose[4 * r + 2], sc.pose[4 * r + 3]);
            f << line;
        }
        const glm::dvec3 o = scan.cloud.origin + scan.stations[s].position;
        list.push_back({{"name", scan.stations[s].name},
                        {"ply", std::string(base) + ".ply"},
                        {"pose", std::string(base) + ".pose.txt"},
                        {"position", {o.x, o.y, o.z}},
                        {"yaw_deg", scan.stations[s].yawDeg},
                        {"points", scan.stationBegin[s + 1] - scan.stationBegin[s]}});
    }
    std::ofstream f(stationsDir / "stations.json", std::ios::trunc);
    f << nlohmann::json{{"scene", scene.name},
                        {"pose_convention", "row-major 4x4, world = pose * scanner-frame point"},
                        {"stations", list}}
             .dump(1)
      << "\n";
    if (!f) return host::Error::runtime((stationsDir / "stations.json").string() + ": write failed");
    return host::Ok{};
}

host::Status writeStationsE57(const std::filesystem::path& e57Path, const ScanResult& scan, const BuiltScene& scene) {
    auto writer = host::E57Writer::create(e57Path);
    if (!writer) return writer.error();
    const auto& c = scan.cloud;
    for (size_t s = 0; s < scan.stations.size(); ++s) {
        const auto& st = scan.stations[s];
        host::E57WriteScan out;
        out.name = st.name.empty() ? scene.name + " station " + std::to_string(s) : st.name;
        const double half = st.yawDeg * M_PI / 360.0;
        out.pose.rotation = glm::dquat(std::cos(half), 0.0, 0.0, std::sin(half));
        out.pose.translation = c.origin + st.position;
        // The inverse of the rotation the reader applies, so that reading gives back the merged cloud's doubles.
        const glm::dmat3 toScanner = glm::transpose(glm::mat3_cast(out.pose.rotation));
        const size_t b = scan.stationBegin[s], e = scan.stationBegin[s + 1];
        out.xyz.reserve(e - b);
        for (size_t i = b; i < e; ++i) out.xyz.push_back(toScanner * (glm::dvec3(c.positions[i]) - st.position));
        if (!c.intensity.empty()) out.intensity.assign(c.intensity.begin() + long(b), c.intensity.begin() + long(e));
        if (!c.colour.empty()) out.colour.assign(c.colour.begin() + long(b), c.colour.begin() + long(e));
        WS_TRY(writer->addScan(out));
    }
    return writer->finish();
}

} // namespace scenes
