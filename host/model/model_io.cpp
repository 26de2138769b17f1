// The model folder: points.ply (binary little-endian: x y z nx ny nz label surface_id), grid.vdb (voxel_index = point
// index, density = 1) and model.json. A save writes a temporary sibling folder and renames it into place, so a failed
// save never leaves a folder that looks complete and a reused folder never mixes two models.
#include "model/model_io.h"

#include "grid/sparse_grid.h"
#include "io/read_util.h"

#include <glm/geometric.hpp>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_group.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <future>
#include <limits>
#include <memory>
#include <unordered_map>

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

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

template <class T> void putLE(uint8_t* at, T v) {
    uint8_t tmp[sizeof(T)];
    std::memcpy(tmp, &v, sizeof(T));
    if constexpr (std::endian::native == std::endian::big)
        for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(tmp[i], tmp[sizeof(T) - 1 - i]);
    std::memcpy(at, tmp, sizeof(T));
}

nlohmann::json vec3Json(const glm::dvec3& v) {
    return nlohmann::json::array({v.x, v.y, v.z});
}

Result<glm::dvec3> vec3From(const nlohmann::json& j, const std::string& what) {
    if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
        return Error::badInput(what + " must be an array of 3 numbers");
    const glm::dvec3 v(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
    // World positions: a national grid is 10^7 m at most; anything beyond is a corrupt file, not a place.
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(v[a]) || std::abs(v[a]) > 1e9)
            return Error::badInput(what + " has the value " + j[a].dump() + ", outside ±1e9 m");
    return v;
}

/// A number of model.json that must lie in [lo, hi]; errors name the file, the field and the value.
Status checkRange(const std::string& jsonPath, const char* field, double v, double lo, double hi) {
    if (std::isfinite(v) && v >= lo && v <= hi) return Ok{};
    char buf[160];
    std::snprintf(buf, sizeof buf, ": %s is %.17g, outside [%g, %g]", field, v, lo, hi);
    return Error::badInput(jsonPath + buf);
}

/// Local coordinates of a model stay within the 100 km the readers accept for a cloud.
constexpr float MAX_LOCAL_M = 1e5f;

/// Writes a whole file; on failure the partial file is removed. Errors name `shown` (the path the user knows).
Status writeWhole(const std::filesystem::path& path, const void* data, size_t size,
                  const std::filesystem::path& shown) {
    {
        std::ofstream out(path, std::ios::binary | std::ios::trunc);
        if (out) out.write(static_cast<const char*>(data), std::streamsize(size));
        if (out) out.close();
        if (out) return Ok{};
    }
    std::error_code ec;
    std::filesystem::remove(path, ec);
    return Error::runtime(shown.string() + ": write failed (disk full?)");
}

/// Files a model folder may hold; saveModel replaces only folders that hold nothing else.
bool isModelFile(const std::string& name) {
    for (const char* f : {"points.ply", "grid.vdb", "model.json", "graph.bin", "graph.json"})
        if (name == f) return true;
    return name.size() > 4 && name.compare(name.size() - 4, 4, ".tmp") == 0; // left by older versions
}

/// `dir` as an absolute path without a trailing separator, so that its parent and name are what they look like.
std::filesystem::path folderPath(const std::filesystem::path& dir) {
    std::error_code ec;
    std::filesystem::path p = std::filesystem::absolute(dir, ec).lexically_normal();
    if (p.filename().empty()) p = p.parent_path();
    return p;
}

/// points.ply in one pass: its records and the bounds filled in parallel into one buffer (left uninitialised before:
/// every byte is written), hashed and written in one piece. Gives the content id and the bounds for model.json.
struct PlyWritten {
    std::string contentId;
    glm::vec3 lo{0.f}, hi{0.f};
};
Result<PlyWritten> writePointsPly(const EnvironmentModel& m, const std::filesystem::path& path,
                                  const std::filesystem::path& shown) {
    const size_t n = m.points.size();
    const std::string header = plyHeader(n);
    const size_t plySize = header.size() + n * RECORD;
    std::unique_ptr<uint8_t[]> ply(new uint8_t[plySize]); // default-initialised: every byte is written below
    std::memcpy(ply.get(), header.data(), header.size());
    struct Bounds {
        glm::vec3 lo{std::numeric_limits<float>::infinity()}, hi{-std::numeric_limits<float>::infinity()};
    };
    const Bounds bounds = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, n, 1 << 14), Bounds{},
        [&](const tbb::blocked_range<size_t>& r, Bounds b) {
            for (size_t i = r.begin(); i < r.end(); ++i) {
                uint8_t* rec = ply.get() + header.size() + i * RECORD;
                for (int a = 0; a < 3; ++a) putLE<float>(rec + 4 * a, m.points[i][a]);
                for (int a = 0; a < 3; ++a) putLE<float>(rec + 12 + 4 * a, m.normals[i][a]);
                rec[24] = m.isWalk[i];
                putLE<int32_t>(rec + 25, m.surfaceId[i]);
                b.lo = glm::min(b.lo, m.points[i]);
                b.hi = glm::max(b.hi, m.points[i]);
            }
            return b;
        },
        [](Bounds a, const Bounds& b) {
            a.lo = glm::min(a.lo, b.lo);
            a.hi = glm::max(a.hi, b.hi);
            return a;
        });
    PlyWritten out;
    if (n) {
        out.lo = bounds.lo;
        out.hi = bounds.hi;
    }
    out.contentId = contentIdOf(ply.get(), plySize);
    WS_TRY(writeWhole(path, ply.get(), plySize, shown));
    return out;
}

/// model.json into `folder`: the model's record, `extra` merged in.
Status writeModelJson(const EnvironmentModel& m, const PlyWritten& ply, const std::filesystem::path& folder,
                      const nlohmann::json& extra, const std::filesystem::path& shown) {
    const size_t n = m.points.size();
    const glm::vec3 lo = ply.lo, hi = ply.hi;
    nlohmann::json j;
    j["format"] = FORMAT_NAME;
    j["format_version"] = FORMAT_VERSION;
    j["content_id"] = ply.contentId;
    j["files"] = {{"points", "points.ply"}, {"grid", "grid.vdb"}};
    j["origin"] = vec3Json(m.origin);
    j["bounds_m"] = {{"min", {lo.x, lo.y, lo.z}}, {"max", {hi.x, hi.y, hi.z}}};
    j["voxel_size"] = m.voxelSize;
    j["grid_origin"] = vec3Json(m.gridOrigin);
    j["device"] = m.device;
    j["parameters"] = {
        {"max_slope_deg", m.maxSlopeDeg},
        {"normal_radius_m", m.normalRadius},
        {"normal_wide_radius_m", m.normalWideRadius},
        {"voxel_size_m", m.voxelSize},
        {"voxel_from", m.voxelFrom},
        {"point_spacing_m", m.pointSpacing > 0 ? nlohmann::json(m.pointSpacing) : nlohmann::json(nullptr)}};
    if (m.latticePitch > 0)
        j["lattice"] = {{"pitch_m", m.latticePitch},
                        {"walk_height", "a floor whose points fill the cells on both sides of a cell boundary lies on "
                                        "the boundary; any other walk point on its cell's centre; a level patch "
                                        "whose heights lie within one pitch at the height most of its points have; "
                                        "a face's cells (three or more in a column) no walk points but its top and "
                                        "bottom beside a surface"},
                        {"contacts", "penetration and float are measured against these walk heights; the surface "
                                     "lies within walk_height_uncertainty_m of them"},
                        {"walk_height_uncertainty_m", 0.5 * m.latticePitch}};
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
    WS_TRY(writeWhole(folder / "model.json", text.data(), text.size(), shown / "model.json"));
    return Ok{};
}

/// A file's bytes mapped read-only (a model's points.ply, tens of megabytes: mapping the page cache's pages costs
/// far less than zeroing and filling a buffer of that size), else read whole.
class MappedFile {
  public:
    MappedFile() = default;
    MappedFile(const MappedFile&) = delete;
    MappedFile& operator=(const MappedFile&) = delete;
    MappedFile(MappedFile&& o) noexcept : m_map(o.m_map), m_size(o.m_size), m_copy(std::move(o.m_copy)) {
        o.m_map = nullptr;
        o.m_size = 0;
    }
    ~MappedFile() {
        if (m_map) ::munmap(m_map, m_size);
    }
    const uint8_t* data() const { return m_map ? static_cast<const uint8_t*>(m_map) : m_copy.data(); }
    size_t size() const { return m_map ? m_size : m_copy.size(); }

    friend Result<MappedFile> mapFile(const std::filesystem::path& path);

  private:
    void* m_map = nullptr;
    size_t m_size = 0;
    std::vector<uint8_t> m_copy;
};

Result<MappedFile> mapFile(const std::filesystem::path& path) {
    MappedFile f;
    std::error_code ec;
    const bool regular = std::filesystem::is_regular_file(path, ec);
    const auto size = regular ? std::filesystem::file_size(path, ec) : 0;
    if (regular && !ec && size > 0) {
        const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd >= 0) {
            void* at = ::mmap(nullptr, size_t(size), PROT_READ, MAP_PRIVATE, fd, 0);
            ::close(fd);
            if (at != MAP_FAILED) {
                f.m_map = at;
                f.m_size = size_t(size);
                return f;
            }
        }
    }
    auto buf = ioutil::readFile(path); // its errors name the file
    if (!buf) return buf.error();
    f.m_copy = std::move(*buf);
    return f;
}

/// points.ply's n records from `dataAt` into the model's points, normals, walk flags and surface ids; the first
/// record out of range is refused, naming it.
Status readPointRecords(const MappedFile& buf, size_t dataAt, size_t n, const std::filesystem::path& plyPath,
                        EnvironmentModel& m) {
    m.points.resize(n);
    m.normals.resize(n);
    m.isWalk.resize(n);
    m.surfaceId.resize(n);
    const uint8_t* p = buf.data() + dataAt;
    for (size_t i = 0; i < n; ++i, p += RECORD) {
        for (int a = 0; a < 3; ++a) m.points[i][a] = ioutil::loadScalar<float>(p + 4 * a, false);
        for (int a = 0; a < 3; ++a) m.normals[i][a] = ioutil::loadScalar<float>(p + 12 + 4 * a, false);
        m.isWalk[i] = p[24];
        m.surfaceId[i] = ioutil::loadScalar<int32_t>(p + 25, false);
        if (m.surfaceId[i] < -1 || m.surfaceId[i] >= int32_t(m.surfaces.size()))
            return Error::badInput(plyPath.string() + ": point " + std::to_string(i) + " has an unknown surface id");
        // NaN or absurd values would pass silently into the graph and the walk: refuse them, naming the value.
        for (int a = 0; a < 3; ++a)
            if (!(std::abs(m.points[i][a]) <= MAX_LOCAL_M))
                return Error::badInput(plyPath.string() + ": point " + std::to_string(i) + " has " + "xyz"[a] + " = " +
                                       std::to_string(m.points[i][a]) + " (not finite or beyond ±100 km)");
        const float len = glm::length(m.normals[i]);
        if (!(len == 0 || std::abs(len - 1) < 1e-3f))
            return Error::badInput(plyPath.string() + ": point " + std::to_string(i) + " has a normal of length " +
                                   std::to_string(len) + " (not finite, not unit and not 0)");
        if (m.isWalk[i] > 1)
            return Error::badInput(plyPath.string() + ": point " + std::to_string(i) + " has label " +
                                   std::to_string(m.isWalk[i]) + " (0 or 1)");
    }

    return Ok{};
}

} // namespace

std::string contentIdOf(const uint8_t* data, size_t size) {
    uint64_t h = 1469598103934665603ull; // FNV-1a, 64 bits
    for (size_t i = 0; i < size; ++i) h = (h ^ data[i]) * 1099511628211ull;
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
    return std::string("fnv1a64:") + hex;
}

Status checkModelFolder(const std::filesystem::path& given) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path dir = folderPath(given);
    const std::string what = given.string() + ": cannot write the model folder: ";
    if (fs::exists(dir, ec)) {
        if (!fs::is_directory(dir, ec)) return Error::badInput(what + "it exists and is not a folder");
        for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator(); it.increment(ec))
            if (!isModelFile(it->path().filename().string()))
                return Error::badInput(what + "it holds " + it->path().filename().string() +
                                       ", which is not part of a model (a model folder is replaced whole; give a "
                                       "new or empty folder)");
        if (ec) return Error::badInput(what + "cannot list it: " + ec.message());
    }
    // The folder is created (or replaced) in its parent: the nearest existing ancestor must be a writable folder.
    fs::path a = dir.parent_path();
    while (!a.empty() && a != a.root_path() && !fs::exists(a, ec)) a = a.parent_path();
    if (!a.empty() && !fs::is_directory(a, ec)) return Error::badInput(what + a.string() + " is not a folder");
    if (!a.empty() && ::access(a.c_str(), W_OK | X_OK) != 0)
        return Error::badInput(what + a.string() + " is not writable (" + std::strerror(errno) + ")");
    return Ok{};
}

struct ModelFolderWrite::Impl {
    std::shared_ptr<const EnvironmentModel> model;
    std::filesystem::path shown, target, tmp, old; ///< as given; the folder; its temporary and replaced siblings
    std::future<Result<PlyWritten>> ply;
    std::future<Status> vdb;
    bool finished = false;

    /// Joins the background writes (on every path: they write into `tmp`) and removes the temporary folder.
    void abandon() {
        if (ply.valid()) ply.wait();
        if (vdb.valid()) vdb.wait();
        std::error_code ec;
        std::filesystem::remove_all(tmp, ec);
    }
};

Result<std::unique_ptr<ModelFolderWrite>> ModelFolderWrite::begin(std::shared_ptr<const EnvironmentModel> model,
                                                                  const std::filesystem::path& dir) {
    namespace fs = std::filesystem;
    if (!model) return Error::runtime("saveModel: no model");
    const EnvironmentModel& m = *model;
    const size_t n = m.points.size();
    if (m.normals.size() != n || m.isWalk.size() != n || m.surfaceId.size() != n || m.voxels.size() != n)
        return Error::runtime("saveModel: the model's per-point arrays differ in length");
    WS_TRY(checkModelFolder(dir));
    auto impl = std::make_unique<Impl>();
    impl->model = std::move(model);
    impl->shown = dir;
    impl->target = folderPath(dir);
    const std::string pid = std::to_string(::getpid());
    impl->tmp = impl->target.parent_path() / ("." + impl->target.filename().string() + ".writing-" + pid);
    impl->old = impl->target.parent_path() / ("." + impl->target.filename().string() + ".old-" + pid);
    std::error_code ec;
    fs::create_directories(impl->target.parent_path(), ec);
    fs::remove_all(impl->tmp, ec);
    if (!fs::create_directory(impl->tmp, ec) || ec)
        return Error::runtime(dir.string() + ": cannot create the model folder: " + ec.message());
    // points.ply and grid.vdb in the background, each on its own thread (their parallel loops share the TBB
    // workers): neither needs anything the other files do, nor the graph the caller may build meanwhile. The grid
    // is the voxels of the points, value = point index; OpenVDB's tree building and compression are mostly serial,
    // so they overlap the PLY, its content id and the caller's work.
    const Impl& st = *impl;
    impl->ply = std::async(std::launch::async,
                           [&st] { return writePointsPly(*st.model, st.tmp / "points.ply", st.shown / "points.ply"); });
    impl->vdb = std::async(std::launch::async, [&st]() -> Status {
        const EnvironmentModel& mm = *st.model;
        std::vector<uint32_t> order;
        auto grid = gridFromVoxels(mm.voxelSize, mm.gridOrigin, mm.origin, mm.voxels, &order);
        if (!grid) return grid.error().withContext(st.shown.string() + ": grid");
        std::vector<int32_t> pointOfVoxel(order.begin(), order.end());
        return writeGridVdb(*grid, pointOfVoxel, st.tmp / "grid.vdb");
    });
    return std::unique_ptr<ModelFolderWrite>(new ModelFolderWrite(std::move(impl)));
}

ModelFolderWrite::ModelFolderWrite(std::unique_ptr<Impl> impl) : m_impl(std::move(impl)) {}

ModelFolderWrite::~ModelFolderWrite() {
    if (m_impl && !m_impl->finished) m_impl->abandon();
}

Status ModelFolderWrite::finish(const nlohmann::json& extra, const ModelFolderFiles& more) {
    namespace fs = std::filesystem;
    Impl& st = *m_impl;
    if (st.finished) return Error::runtime("ModelFolderWrite::finish: called twice");
    st.finished = true;
    auto fail = [&st](const Error& e) -> Status {
        st.abandon();
        return e;
    };
    // 1. Every file into the temporary folder: points.ply (its content id and bounds go into model.json),
    //    model.json, what the caller adds (the navigation graph, stamped with the content id), and the grid. On
    //    failure the folder goes, and the old folder stays as it was.
    auto ply = st.ply.get();
    if (!ply) return fail(ply.error());
    if (auto j = writeModelJson(*st.model, *ply, st.tmp, extra, st.shown); !j) return fail(j.error());
    if (more)
        if (auto w = more(st.tmp, ply->contentId); !w) return fail(w.error());
    if (auto v = st.vdb.get(); !v) return fail(v.error());
    // 2. The temporary folder replaces the old one (a rename cannot replace a folder that holds files).
    std::error_code ec;
    const bool replacing = fs::exists(st.target, ec);
    if (replacing) {
        fs::remove_all(st.old, ec);
        fs::rename(st.target, st.old, ec);
        if (ec)
            return fail(Error::runtime(st.shown.string() + ": cannot replace the old model folder: " + ec.message()));
    }
    fs::rename(st.tmp, st.target, ec);
    if (ec) {
        const std::string why = ec.message();
        if (replacing) fs::rename(st.old, st.target, ec);
        return fail(Error::runtime(st.shown.string() + ": cannot rename the new model into place: " + why));
    }
    if (replacing) fs::remove_all(st.old, ec);
    return Ok{};
}

Status saveModel(const EnvironmentModel& m, const std::filesystem::path& dir, const nlohmann::json& extra,
                 const ModelFolderFiles& more) {
    // The caller's model, not owned (the aliasing constructor): it outlives this call, which finishes the write.
    auto w = ModelFolderWrite::begin(std::shared_ptr<const EnvironmentModel>(std::shared_ptr<void>(), &m), dir);
    if (!w) return w.error();
    return (*w)->finish(extra, more);
}

Result<nlohmann::json> loadModelJson(const std::filesystem::path& dir) {
    const auto path = dir / "model.json";
    auto buf = ioutil::readFile(path);
    if (!buf) return Error::badInput(dir.string() + ": not a model folder (" + buf.error().message + ")");
    nlohmann::json j = nlohmann::json::parse(buf->begin(), buf->end(), nullptr, false);
    if (j.is_discarded()) return Error::badInput(path.string() + ": not valid JSON");
    // (A "format" that is no string is no model either: value() would throw on it.)
    if (!j.is_object() || !j.contains("format") || !j["format"].is_string() ||
        j["format"].get<std::string>() != FORMAT_NAME)
        return Error::badInput(path.string() + ": not a walkscan model (\"format\" is not \"" + FORMAT_NAME + "\")");
    if (!j.contains("format_version") || !j["format_version"].is_number_integer() ||
        j["format_version"].get<int>() != FORMAT_VERSION)
        return Error::badInput(path.string() + ": model from a different version (format_version " +
                               (j.contains("format_version") ? j["format_version"].dump() : std::string("missing")) +
                               "; this walkscan reads " + std::to_string(FORMAT_VERSION) + ")");
    return j;
}

Result<EnvironmentModel> loadModel(const std::filesystem::path& dir, bool withVoxels) {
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
        m.voxelFrom = j.at("parameters").value("voxel_from", "");
        if (const auto it = j.at("parameters").find("point_spacing_m");
            it != j.at("parameters").end() && it->is_number())
            m.pointSpacing = it->get<double>();
        if (const auto it = j.find("lattice"); it != j.end() && it->is_object())
            m.latticePitch = it->value("pitch_m", 0.0);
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
    // Every number the model's users rely on, in the ranges the model stage itself produces.
    WS_TRY(checkRange(jsonPath, "voxel_size", m.voxelSize, 1e-4, 10.0));
    WS_TRY(checkRange(jsonPath, "parameters.max_slope_deg", m.maxSlopeDeg, 0.0, 90.0));
    WS_TRY(checkRange(jsonPath, "parameters.normal_radius_m", m.normalRadius, 0.0, 100.0));
    WS_TRY(checkRange(jsonPath, "parameters.normal_wide_radius_m", m.normalWideRadius, 0.0, 100.0));
    for (size_t k = 0; k < m.surfaces.size(); ++k) {
        const WalkSurface& w = m.surfaces[k];
        const std::string at = "surfaces[" + std::to_string(k) + "]";
        if (w.id != int32_t(k)) return Error::badInput(jsonPath + ": " + at + " has id " + std::to_string(w.id));
        WS_TRY(checkRange(jsonPath, (at + ".area_m2").c_str(), w.area, 0.0, 1e10));
        WS_TRY(checkRange(jsonPath, (at + ".z_min").c_str(), w.zMin, -MAX_LOCAL_M, MAX_LOCAL_M));
        WS_TRY(checkRange(jsonPath, (at + ".z_max").c_str(), w.zMax, w.zMin, MAX_LOCAL_M));
        for (int a = 0; a < 3; ++a)
            WS_TRY(checkRange(jsonPath, (at + ".centroid").c_str(), w.centroid[a], -MAX_LOCAL_M, MAX_LOCAL_M));
    }
    if (j.contains("content_id")) {
        if (!j["content_id"].is_string()) return Error::badInput(jsonPath + ": content_id is not a string");
        m.contentId = j["content_id"].get<std::string>();
    }

    // points.ply, exactly as saveModel writes it.
    const auto plyPath = dir / "points.ply";
    auto buf = mapFile(plyPath);
    if (!buf) return buf.error();
    const std::string text(buf->data(), buf->data() + std::min<size_t>(buf->size(), 4096));
    const size_t end = text.find("end_header\n");
    const size_t at = text.find("element vertex ");
    if (end == std::string::npos || at == std::string::npos ||
        text.rfind("ply\nformat binary_little_endian 1.0\n", 0) != 0)
        return Error::badInput(plyPath.string() + ": not a walkscan points file");
    const size_t n = std::strtoull(text.c_str() + at + 15, nullptr, 10);
    if (n > buf->size() / RECORD || text.substr(0, end + 11) != plyHeader(n))
        return Error::badInput(plyPath.string() + ": unexpected properties");
    const size_t dataAt = end + 11;
    if (buf->size() != dataAt + n * RECORD)
        return Error::badInput(plyPath.string() + ": size does not match " + std::to_string(n) +
                               " points (truncated?)");
    // The content id model.json records is that of this points.ply: a folder that mixes two models is refused. The
    // hash (a serial pass over the file's bytes) is computed beside the records' reading, and checked first.
    std::string id;
    tbb::task_group hashing;
    if (!m.contentId.empty()) hashing.run([&] { id = contentIdOf(buf->data(), buf->size()); });
    const Status records = readPointRecords(*buf, dataAt, n, plyPath, m);
    hashing.wait();
    if (!m.contentId.empty() && id != m.contentId)
        return Error::badInput(plyPath.string() + ": content id " + id + " differs from " + m.contentId +
                               " in model.json: the folder mixes files of two models; rebuild it with "
                               "'walkscan model'");
    WS_TRY(records);

    // grid.vdb: each point's voxel.
    if (!withVoxels) return m;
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
