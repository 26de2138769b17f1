// The model folder: points.ply (binary little-endian: x y z nx ny nz label surface_id), grid.vdb (voxel_index = point
// index, density = 1) and model.json. Writes go to temporary names first and are renamed, so a failed save never
// leaves a folder that looks complete.
#include "model/model_io.h"

#include "grid/sparse_grid.h"
#include "io/read_util.h"

#include <cstring>
#include <fstream>
#include <unordered_map>

namespace host {

namespace {

constexpr int FORMAT_VERSION = 1;
constexpr const char* FORMAT_NAME = "walkscan-model";
constexpr size_t RECORD = 6 * 4 + 1 + 4; // x y z nx ny nz (float), label (uchar), surface_id (int)

std::string plyHeader(size_t n) {
    return "ply\nformat binary_little_endian 1.0\n"
           "comment walkscan environment model: voxel centroids in the model's local frame (metres, +Z up);\n"
           "comment world = origin in model.json + local. label: 1 walk surface, 0 other. surface_id: -1 none\n"
           "element vertex " +
           std::to_string(n) +
           "\n"
           "property float x\nproperty float y\nproperty float z\n"
           "property float nx\nproperty float ny\nproperty float nz\n"
           "property uchar label\nproperty int surface_id\nend_header\n";
}

template <class T> void putLE(std::vector<uint8_t>& b, size_t at, T v) {
    uint8_t tmp[sizeof(T)];
    std::memcpy(tmp, &v, sizeof(T));
    if constexpr (std::endian::native == std::endian::big)
        for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(tmp[i], tmp[sizeof(T) - 1 - i]);
    std::memcpy(&b[at], tmp, sizeof(T));
}

nlohmann::json vec3Json(const glm::dvec3& v) {
    return nlohmann::json::array({v.x, v.y, v.z});
}

Result<glm::dvec3> vec3From(const nlohmann::json& j, const std::string& what) {
    if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
        return Error::badInput(what + " must be an array of 3 numbers");
    return glm::dvec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}

Status writeAtomically(const std::filesystem::path& path, const void* data, size_t size) {
    const auto tmp = std::filesystem::path(path.string() + ".tmp");
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) return Error::runtime(tmp.string() + ": cannot create");
        out.write(static_cast<const char*>(data), std::streamsize(size));
        if (!out) return Error::runtime(tmp.string() + ": write failed (disk full?)");
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) return Error::runtime(path.string() + ": cannot rename into place: " + ec.message());
    return Ok{};
}

} // namespace

Status saveModel(const EnvironmentModel& m, const std::filesystem::path& dir, const nlohmann::json& extra) {
    const size_t n = m.points.size();
    if (m.normals.size() != n || m.isWalk.size() != n || m.surfaceId.size() != n || m.voxels.size() != n)
        return Error::runtime("saveModel: the model's per-point arrays differ in length");
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return Error::runtime(dir.string() + ": cannot create the model folder: " + ec.message());

    // 1. points.ply
    const std::string header = plyHeader(n);
    std::vector<uint8_t> ply(header.size() + n * RECORD);
    std::memcpy(ply.data(), header.data(), header.size());
    for (size_t i = 0; i < n; ++i) {
        const size_t at = header.size() + i * RECORD;
        for (int a = 0; a < 3; ++a) putLE<float>(ply, at + 4 * size_t(a), m.points[i][a]);
        for (int a = 0; a < 3; ++a) putLE<float>(ply, at + 12 + 4 * size_t(a), m.normals[i][a]);
        ply[at + 24] = m.isWalk[i];
        putLE<int32_t>(ply, at + 25, m.surfaceId[i]);
    }
    WS_TRY(writeAtomically(dir / "points.ply", ply.data(), ply.size()));
    ply = {};

    // 2. grid.vdb: the voxels of the points, value = point index.
    std::vector<uint32_t> order;
    auto grid = gridFromVoxels(m.voxelSize, m.gridOrigin, m.origin, m.voxels, &order);
    if (!grid) return grid.error().withContext(dir.string() + ": grid");
    std::vector<int32_t> pointOfVoxel(order.begin(), order.end());
    const auto vdbTmp = std::filesystem::path((dir / "grid.vdb").string() + ".tmp");
    WS_TRY(writeGridVdb(*grid, pointOfVoxel, vdbTmp));
    std::filesystem::rename(vdbTmp, dir / "grid.vdb", ec);
    if (ec) return Error::runtime((dir / "grid.vdb").string() + ": cannot rename into place: " + ec.message());

    // 3. model.json
    nlohmann::json j;
    j["format"] = FORMAT_NAME;
    j["format_version"] = FORMAT_VERSION;
    j["files"] = {{"points", "points.ply"}, {"grid", "grid.vdb"}};
    j["origin"] = vec3Json(m.origin);
    j["voxel_size"] = m.voxelSize;
    j["grid_origin"] = vec3Json(m.gridOrigin);
    j["device"] = m.device;
    j["parameters"] = {
        {"max_slope_deg", m.maxSlopeDeg}, {"normal_radius_m", m.normalRadius},
        {"normal_wide_radius_m", m.normalWideRadius}, {"voxel_size_m", m.voxelSize}};
    j["scanner_origins"] = nlohmann::json::array();
    for (const auto& s : m.scannerOrigins) j["scanner_origins"].push_back(vec3Json(s));
    size_t walk = 0;
    for (auto w : m.isWalk) walk += w ? 1 : 0;
    j["counts"] = {{"points", n}, {"walk_points", walk}, {"surfaces", m.surfaces.size()}};
    j["surfaces"] = nlohmann::json::array();
    for (const auto& s : m.surfaces)
        j["surfaces"].push_back({{"id", s.id},
                                 {"area_m2", s.area},
                                 {"z_min", s.zMin},
                                 {"z_max", s.zMax},
                                 {"point_count", s.pointCount},
                                 {"centroid", {s.centroid.x, s.centroid.y, s.centroid.z}}});
    if (!extra.is_null()) j.merge_patch(extra);
    const std::string text = j.dump(2) + "\n";
    return writeAtomically(dir / "model.json", text.data(), text.size());
}

Result<nlohmann::json> loadModelJson(const std::filesystem::path& dir) {
    const auto path = dir / "model.json";
    auto buf = ioutil::readFile(path);
    if (!buf) return Error::badInput(dir.string() + ": not a model folder (" + buf.error().message + ")");
    nlohmann::json j = nlohmann::json::parse(buf->begin(), buf->end(), nullptr, false);
    if (j.is_discarded()) return Error::badInput(path.string() + ": not valid JSON");
    if (!j.is_object() || j.value("format", "") != FORMAT_NAME)
        return Error::badInput(path.string() + ": not a walkscan model (\"format\" is not \"" + FORMAT_NAME + "\")");
    if (!j.contains("format_version") || !j["format_version"].is_number_integer() ||
        j["format_version"].get<int>() != FORMAT_VERSION)
        return Error::badInput(path.string() + ": model from a different version (format_version " +
                               (j.contains("format_version") ? j["format_version"].dump() : std::string("missing")) +
                               "; this walkscan reads " + std::to_string(FORMAT_VERSION) + ")");
    return j;
}

Result<EnvironmentModel> loadModel(const std::filesystem::path& dir) {
    auto jr = loadModelJson(dir);
    if (!jr) return jr.error();
    const nlohmann::json& j = *jr;
    const std::string jsonPath = (dir / "model.json").string();
    EnvironmentModel m;
    try {
        auto o = vec3From(j.at("origin"), jsonPath + ": origin");
        if (!o) return o.error();
        m.origin = *o;
        auto go = vec3From(j.at("grid_origin"), jsonPath + ": grid_origin");
        if (!go) return go.error();
        m.gridOrigin = *go;
        m.voxelSize = j.at("voxel_size").get<double>();
        m.device = j.value("device", "");
        m.maxSlopeDeg = j.at("parameters").at("max_slope_deg").get<double>();
        m.normalRadius = j.at("parameters").at("normal_radius_m").get<double>();
        m.normalWideRadius = j.at("parameters").value("normal_wide_radius_m", m.normalRadius); // older models: none
        for (const auto& s : j.at("scanner_origins")) {
            auto v = vec3From(s, jsonPath + ": scanner_origins");
            if (!v) return v.error();
            m.scannerOrigins.push_back(*v);
        }
        for (const auto& s : j.at("surfaces")) {
            WalkSurface w;
            w.id = s.at("id").get<int32_t>();
            w.area = s.at("area_m2").get<double>();
            w.zMin = s.at("z_min").get<float>();
            w.zMax = s.at("z_max").get<float>();
            w.pointCount = s.at("point_count").get<uint32_t>();
            const auto& c = s.at("centroid");
            w.centroid = {c.at(0).get<float>(), c.at(1).get<float>(), c.at(2).get<float>()};
            m.surfaces.push_back(w);
        }
    } catch (const nlohmann::json::exception& e) {
        return Error::badInput(jsonPath + ": missing or malformed field: " + e.what());
    }
    if (!(m.voxelSize > 0)) return Error::badInput(jsonPath + ": voxel_size must be positive");

    // points.ply, exactly as saveModel writes it.
    const auto plyPath = dir / "points.ply";
    auto buf = ioutil::readFile(plyPath);
    if (!buf) return buf.error();
    const std::string text(buf->begin(), buf->begin() + long(std::min<size_t>(buf->size(), 4096)));
    const size_t end = text.find("end_header\n");
    const size_t at = text.find("element vertex ");
    if (end == std::string::npos || at == std::string::npos ||
        text.rfind("ply\nformat binary_little_endian 1.0\n", 0) != 0)
        return Error::badInput(plyPath.string() + ": not a walkscan points file");
    const size_t n = std::strtoull(text.c_str() + at + 15, nullptr, 10);
    if (text.substr(0, end + 11) != plyHeader(n)) return Error::badInput(plyPath.string() + ": unexpected properties");
    const size_t dataAt = end + 11;
    if (buf->size() != dataAt + n * RECORD)
        return Error::badInput(plyPath.string() + ": size does not match " + std::to_string(n) +
                               " points (truncated?)");
    m.points.resize(n);
    m.normals.resize(n);
    m.isWalk.resize(n);
    m.surfaceId.resize(n);
    const uint8_t* p = buf->data() + dataAt;
    for (size_t i = 0; i < n; ++i, p += RECORD) {
        for (int a = 0; a < 3; ++a) m.points[i][a] = ioutil::loadScalar<float>(p + 4 * a, false);
        for (int a = 0; a < 3; ++a) m.normals[i][a] = ioutil::loadScalar<float>(p + 12 + 4 * a, false);
        m.isWalk[i] = p[24];
        m.surfaceId[i] = ioutil::loadScalar<int32_t>(p + 25, false);
        if (m.surfaceId[i] < -1 || m.surfaceId[i] >= int32_t(m.surfaces.size()))
            return Error::badInput(plyPath.string() + ": point " + std::to_string(i) + " has an unknown surface id");
    }

    // grid.vdb: each point's voxel.
    auto vox = readGridVdb(dir / "grid.vdb");
    if (!vox) return vox.error();
    if (vox->coords.size() != n)
        return Error::badInput((dir / "grid.vdb").string() + ": " + std::to_string(vox->coords.size()) +
                               " voxels for " + std::to_string(n) + " points");
    m.voxels.assign(n, glm::ivec3(0));
    std::vector<uint8_t> seen(n, 0);
    for (size_t k = 0; k < n; ++k) {
        const int32_t i = vox->values[k];
        if (i < 0 || size_t(i) >= n || seen[size_t(i)])
            return Error::badInput((dir / "grid.vdb").string() + ": voxel values are not a permutation of the points");
        seen[size_t(i)] = 1;
        m.voxels[size_t(i)] = vox->coords[k];
    }
    return m;
}

} // namespace host
