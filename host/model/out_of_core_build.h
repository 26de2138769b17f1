#pragma once
// What the passes of the out-of-core build share (out_of_core.cpp, out_of_core_passes.cpp): the spill files, the
// message helpers and the build's state (OutOfCoreBuild), and the passes themselves. Internal to host/model.

#include "model/out_of_core.h"

#include "core/context.h"
#include "grid/point_spacing.h"
#include "io/scan_stream.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <unordered_map>

namespace host {

namespace fs = std::filesystem;

namespace out_of_core_detail {

/// A point as the spill files hold it: local position and station (NO_STATION where none).
struct SpillPoint {
    glm::vec3 p;
    uint32_t station;
};
static_assert(sizeof(SpillPoint) == 16);

/// Memory figures of the bound (bytes): per point of the tile being gridded and down-sampled (its position and
/// station, the grid's keys, sort buffers and point order), per voxel of the model while it is built (grid, brick
/// table, OpenVDB tree, centroids, normals, the normals' scratch and the walk surfaces), and what the process holds
/// whatever the input (libraries, read chunks, spill buffers). Measured on the office (docs/design/measurements.md).
inline constexpr double BYTES_PER_TILE_POINT = 80;
inline constexpr double BYTES_PER_VOXEL = 400;
inline constexpr double BYTES_FIXED = 200e6;

/// An anonymous temporary file, unlinked as soon as it is made (nothing is left behind, even on a crash), read and
/// written by point offset.
class SpillFile {
  public:
    static Result<SpillFile> create(const fs::path& dir) {
        std::string name = (dir / "walkscan-spill-XXXXXX").string();
        SpillFile f;
        f.m_fd = ::mkstemp(name.data());
        if (f.m_fd < 0)
            return Error::runtime("cannot make a temporary file in " + dir.string() + ": " + std::strerror(errno));
        ::unlink(name.c_str());
        f.m_where = dir.string();
        return f;
    }
    SpillFile() = default;
    SpillFile(SpillFile&& o) noexcept : m_fd(o.m_fd), m_where(std::move(o.m_where)) { o.m_fd = -1; }
    SpillFile& operator=(SpillFile&& o) noexcept {
        std::swap(m_fd, o.m_fd);
        std::swap(m_where, o.m_where);
        return *this;
    }
    SpillFile(const SpillFile&) = delete;
    SpillFile& operator=(const SpillFile&) = delete;
    ~SpillFile() {
        if (m_fd >= 0) ::close(m_fd);
    }

    Status write(uint64_t at, const SpillPoint* p, size_t n) const {
        const char* b = reinterpret_cast<const char*>(p);
        size_t left = n * sizeof(SpillPoint);
        off_t off = off_t(at * sizeof(SpillPoint));
        while (left > 0) {
            const ssize_t w = ::pwrite(m_fd, b, left, off);
            if (w < 0 && errno == EINTR) continue;
            if (w <= 0)
                return Error::runtime("cannot write the temporary file in " + m_where + ": " + std::strerror(errno) +
                                      " (is the disk full? --temp-dir chooses another folder)");
            b += w;
            off += w;
            left -= size_t(w);
        }
        return Ok{};
    }
    Status read(uint64_t at, SpillPoint* p, size_t n) const {
        char* b = reinterpret_cast<char*>(p);
        size_t left = n * sizeof(SpillPoint);
        off_t off = off_t(at * sizeof(SpillPoint));
        while (left > 0) {
            const ssize_t r = ::pread(m_fd, b, left, off);
            if (r < 0 && errno == EINTR) continue;
            if (r <= 0) return Error::runtime("cannot read back the temporary file in " + m_where);
            b += r;
            off += r;
            left -= size_t(r);
        }
        return Ok{};
    }

  private:
    int m_fd = -1;
    std::string m_where;
};

/// Appends points to a spill file through a buffer.
class SpillWriter {
  public:
    SpillWriter(const SpillFile& f, uint64_t at, size_t buffer) : m_file(&f), m_at(at) { m_buf.reserve(buffer); }
    Status push(const SpillPoint& p) {
        m_buf.push_back(p);
        return m_buf.size() == m_buf.capacity() ? flush() : Status(Ok{});
    }
    Status flush() {
        WS_TRY(m_file->write(m_at, m_buf.data(), m_buf.size()));
        m_at += m_buf.size();
        m_buf.clear();
        return Ok{};
    }

  private:
    const SpillFile* m_file;
    uint64_t m_at;
    std::vector<SpillPoint> m_buf;
};

/// Calls fn(points, count) for the points [begin, end) of a spill file, in blocks.
template <class Fn> Status forEachBlock(const SpillFile& f, uint64_t begin, uint64_t end, Fn&& fn) {
    constexpr size_t BLOCK = size_t(1) << 20;
    std::vector<SpillPoint> buf(size_t(std::min<uint64_t>(BLOCK, end - begin)));
    for (uint64_t at = begin; at < end; at += BLOCK) {
        const size_t n = size_t(std::min<uint64_t>(BLOCK, end - at));
        WS_TRY(f.read(at, buf.data(), n));
        WS_TRY(fn(buf.data(), n));
    }
    return Ok{};
}

/// A number for a message: three significant digits ("4", "0.81", "0.0316").
inline std::string num(double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", x);
    return b;
}

/// Bytes for a message, in GB or MB.
inline std::string bytes(double x) {
    return x >= 1e9 ? num(x / 1e9) + " GB" : num(x / 1e6) + " MB";
}

inline int64_t floorDiv(int64_t a, int64_t b) {
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

/// A context for the stages run per tile: no log lines or progress of their own (the tiles report), cancelled with
/// the outer one between tiles.
struct QuietContext {
    Context ctx{[](LogLevel, std::string_view) {}, [](std::string_view, double) {}};
};

/// One scan as pass 1 found it.
struct ScanPlan {
    RawScan head;                      ///< its own fields (stations, viewpoint, warnings, dropped)
    std::optional<glm::dvec3> station; ///< given or VIEWPOINT, in the common frame
    bool perPointStations = true;      ///< every chunk carried a station per point
    size_t records = 0;                ///< in the file (non-finite included)
    uint16_t stationOf = NO_STATION;   ///< the one station of all its points, or NO_STATION
    size_t firstStation = SIZE_MAX;    ///< where its own stations start in the merged list
};

/// Streams one scan, its points in the common frame (the scan's transform applied in double, as readScans does).
inline Status streamScan(const ScanInput& in, size_t chunkPoints, RawScan& head,
                         const std::function<Status(RawScan&)>& fn) {
    return streamScanRaw(in.path, chunkPoints, head, [&](RawScan& chunk) {
        if (in.transform) {
            const glm::dmat4& m = *in.transform;
            for (auto& p : chunk.xyz) p = glm::dvec3(m * glm::dvec4(p, 1.0));
        }
        return fn(chunk);
    });
}

inline bool finite(const glm::dvec3& p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

/// What the stages of the out-of-core build share: the inputs, then what each stage finds for the ones after it.
struct OutOfCoreBuild {
    OutOfCoreBuild(Context& c, const ModelConfig& m, const OutOfCoreConfig& o, const std::vector<ScanInput>& in,
                   ModelAccelerator* g, size_t chunk, fs::path temp)
        : ctx(c), cfg(m), ooc(o), inputs(in), gpu(g), chunkPoints(chunk), tempDir(std::move(temp)) {}
    Context& ctx;
    const ModelConfig& cfg;
    const OutOfCoreConfig& ooc;
    const std::vector<ScanInput>& inputs;
    ModelAccelerator* gpu;
    size_t chunkPoints;
    fs::path tempDir;
    OutOfCoreStats st;
    // 1. read
    std::vector<ScanPlan> plans;
    size_t kept = 0;
    std::string source;
    glm::dvec3 origin{0.0};
    std::vector<glm::dvec3> scannerOrigins;
    // 2. spill
    bool wantSpacing = false;
    SpillFile spill;
    // 3. voxel
    double h = 0;
    std::string voxelFrom;
    double pointSpacing = 0;
    double rVox = 0;
    GridConfig gridCfg;
    // 4. tiles
    double usable = 0;
    int tileBricks = 0;
    std::vector<uint64_t> tileStart; // per tile (dense over the tiles' box), then its end
    // Tiles are anchored at the lowest brick column: tile (tx, ty) holds the columns colLo + [tx, tx + 1) · edge.
    glm::i64vec2 colLo{INT64_MAX}, colHi{INT64_MIN}, tileN{1};
    SpillFile binned;
    const SpillFile* tilesFile = nullptr;
    // 5. downsample
    std::vector<glm::ivec3> voxels;
    Downsampled flat; // in tile order
};

/// 1. Pass 1 over the scans: bounds, counts and stations; the local origin and the merged scanner stations.
Status readPass(OutOfCoreBuild& ob, ReadReport* report);
/// 2. Pass 2: the points, local and in float, into the spill file; the point spacing's coverage on the way.
Status spillPass(OutOfCoreBuild& ob, PointSpacingEstimator& spacing);
/// 3. The voxel size (ob.h comes in as the config gives it) and the normal radius it makes.
Status voxelPass(OutOfCoreBuild& ob, PointSpacingEstimator& spacing);
/// 4. Tiles: the points per column of bricks, the tile edge that fits the bound, the points binned by tile.
Status tilesPass(OutOfCoreBuild& ob);

} // namespace out_of_core_detail

} // namespace host
