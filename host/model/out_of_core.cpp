// The environment model out of core: the scans streamed from their files in chunks, never held whole, and the model
// built tile by tile (docs/design/model.md, "Out of core"):
//   1. read: the scans streamed once for their bounds (the local origin, as readScans chooses it), counts and stations;
//   2. spill: streamed again, shifted to the local origin in float exactly as readScans does and written to a
//      temporary file in cloud order (16 bytes a point), the point spacing's coverage cells and samples on the way;
//   3. point spacing: its nearest-neighbour passes over the spill file (only where the voxel comes from it);
//   4. tiles: the points of each column of 8×8-voxel bricks counted, the tile edge (in bricks) chosen so the largest
//      tile fits the memory bound, and the points binned by tile into a second temporary file, each tile's points in
//      cloud order;
//   5. downsample: tile by tile, the tile's grid and centroids (a voxel lies in one tile; its points keep their order,
//      so its centroid is the in-memory one to the bit);
//   6. normals: tile by tile on the voxels of the tile and a halo of the normal radius plus the wide radius, so every
//      neighbour whose plane the tile's voxels read has its own whole neighbourhood; the orientation by free space,
//      which looks up to 10 m away, then on the whole voxel grid, which is the output and fits;
//   7. classify and walk surfaces on the whole voxel grid, as in memory.
// So the memory follows the largest tile and the output (the voxels), not the input.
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

namespace {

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
constexpr double BYTES_PER_TILE_POINT = 80;
constexpr double BYTES_PER_VOXEL = 400;
constexpr double BYTES_FIXED = 200e6;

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
std::string num(double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", x);
    return b;
}

/// Bytes for a message, in GB or MB.
std::string bytes(double x) {
    return x >= 1e9 ? num(x / 1e9) + " GB" : num(x / 1e6) + " MB";
}

int64_t floorDiv(int64_t a, int64_t b) {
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
Status streamScan(const ScanInput& in, size_t chunkPoints, RawScan& head, const std::function<Status(RawScan&)>& fn) {
    return streamScanRaw(in.path, chunkPoints, head, [&](RawScan& chunk) {
        if (in.transform) {
            const glm::dmat4& m = *in.transform;
            for (auto& p : chunk.xyz) p = glm::dvec3(m * glm::dvec4(p, 1.0));
        }
        return fn(chunk);
    });
}

bool finite(const glm::dvec3& p) {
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
Status readPass(OutOfCoreBuild& ob, ReadReport* report) {
    Context& ctx = ob.ctx;
    const std::vector<ScanInput>& inputs = ob.inputs;
    const size_t chunkPoints = ob.chunkPoints;
    std::vector<ScanPlan>& plans = ob.plans;
    size_t& kept = ob.kept;
    std::string& source = ob.source;
    glm::dvec3& origin = ob.origin;
    std::vector<glm::dvec3>& scannerOrigins = ob.scannerOrigins;
    OutOfCoreStats& st = ob.st;

    // 1. Pass 1: bounds, counts and stations, as readScans and shiftToLocal find them.
    ReadReport rep;
    plans.resize(inputs.size());
    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    size_t nan = 0, inf = 0;
    {
        ScopedTimer timer(ctx, "read");
        for (size_t s = 0; s < inputs.size(); ++s) {
            if (ctx.isCancelled()) return Error::cancelled();
            const ScanInput& in = inputs[s];
            ScanPlan& plan = plans[s];
            WS_TRY(streamScan(in, chunkPoints, plan.head, [&](RawScan& chunk) -> Status {
                const RawScan& head = plan.head;
                plan.perPointStations = plan.perPointStations && chunk.stationOfPoint.size() == chunk.xyz.size();
                if (!head.stations.empty() && chunk.stationOfPoint.size() == chunk.xyz.size())
                    for (size_t i = 0; i < chunk.xyz.size(); ++i)
                        if (chunk.stationOfPoint[i] >= head.stations.size())
                            return Error::badInput(head.source + ": point " + std::to_string(plan.records + i) +
                                                   " names station " + std::to_string(chunk.stationOfPoint[i]) +
                                                   " but the file lists " + std::to_string(head.stations.size()) +
                                                   " scanner origins");
                for (const auto& p : chunk.xyz) {
                    if (std::isnan(p.x) || std::isnan(p.y) || std::isnan(p.z)) {
                        ++nan;
                    } else if (std::isinf(p.x) || std::isinf(p.y) || std::isinf(p.z)) {
                        ++inf;
                    } else {
                        lo = glm::min(lo, p);
                        hi = glm::max(hi, p);
                        ++kept;
                    }
                }
                plan.records += chunk.xyz.size();
                ctx.progress("read", 0.5 * double(s) / double(inputs.size()));
                return ctx.isCancelled() ? Status(Error::cancelled()) : Status(Ok{});
            }));
            RawScan& head = plan.head;
            plan.station = in.scannerOrigin ? in.scannerOrigin : head.viewpoint;
            for (const auto& w : head.warnings) ctx.warn(w);
            if (head.viewpoint)
                ctx.info(in.path.string() + (in.scannerOrigin ? ": its VIEWPOINT is overridden by --origin"
                                                              : ": the scanner position is its VIEWPOINT"));
            if (in.transform) {
                const glm::dmat4& m = *in.transform;
                if (plan.station) plan.station = glm::dvec3(m * glm::dvec4(*plan.station, 1.0));
                for (auto& o : head.stations) o = glm::dvec3(m * glm::dvec4(o, 1.0));
            }
            ctx.info(in.path.string() + ": " + std::to_string(plan.records) + " points (streamed)");
            rep.pointsRead += plan.records;
            for (const auto& [reason, count] : head.dropped) {
                rep.pointsRead += count;
                rep.dropped[reason] += count;
            }
            rep.warnings.insert(rep.warnings.end(), head.warnings.begin(), head.warnings.end());
            source += (source.empty() ? "" : ", ") + head.source;
        }
    }
    if (std::isfinite(lo.x)) origin = glm::round((lo + hi) * 0.5 / 1.0) * 1.0; // ReadScansConfig's rounding
    const glm::dvec3 extent = std::isfinite(lo.x) ? hi - lo : glm::dvec3(0);
    if (extent.x > 1e5 || extent.y > 1e5 || extent.z > 1e5)
        return Error::badInput(source + ": the cloud spans more than 100 km (" +
                               std::to_string(glm::max(extent.x, glm::max(extent.y, extent.z))) +
                               " m); wrong units or a stray point?");
    for (auto& plan : plans) {
        if (plan.station) {
            plan.stationOf = uint16_t(scannerOrigins.size());
            scannerOrigins.push_back(*plan.station);
        } else if (!plan.head.stations.empty() && plan.perPointStations) {
            plan.firstStation = scannerOrigins.size();
            scannerOrigins.insert(scannerOrigins.end(), plan.head.stations.begin(), plan.head.stations.end());
        }
    }
    if (scannerOrigins.size() >= UINT16_MAX) return Error::badInput(source + ": more than 65534 scanner stations");
    if (nan) rep.dropped["nan"] += nan;
    if (inf) rep.dropped["inf"] += inf;
    rep.pointsKept = kept;
    if (report) report->add(rep);
    if (rep.droppedTotal() > 0) {
        std::string reasons;
        for (const auto& [reason, count] : rep.dropped)
            reasons += (reasons.empty() ? "" : ", ") + std::to_string(count) + " " + reason;
        ctx.warn("dropped " + std::to_string(rep.droppedTotal()) + " points without valid coordinates (" + reasons +
                 ")");
    }
    if (kept == 0) return Error::badInput("the scans hold no valid points");
    st.points = kept;
    return Ok{};
}

/// 2. Pass 2: the points, local and in float, into the spill file; the point spacing's coverage on the way.
Status spillPass(OutOfCoreBuild& ob, PointSpacingEstimator& spacing) {
    Context& ctx = ob.ctx;
    const std::vector<ScanInput>& inputs = ob.inputs;
    const size_t chunkPoints = ob.chunkPoints;
    const std::vector<ScanPlan>& plans = ob.plans;
    const size_t kept = ob.kept;
    const std::string& source = ob.source;
    const glm::dvec3 origin = ob.origin;
    const bool wantSpacing = ob.wantSpacing;
    OutOfCoreStats& st = ob.st;
    const fs::path& tempDir = ob.tempDir;

    // 2. Pass 2: the local float positions and stations into the spill file, in cloud order; the point spacing's
    //    coverage and samples on the way.
    auto spillR = SpillFile::create(tempDir);
    if (!spillR) return spillR.error();
    ob.spill = std::move(*spillR);
    const SpillFile& spill = ob.spill;
    {
        ScopedTimer timer(ctx, "spill");
        SpillWriter out(spill, 0, size_t(1) << 16);
        std::vector<glm::vec3> local;
        size_t written = 0;
        for (size_t s = 0; s < inputs.size(); ++s) {
            const ScanPlan& plan = plans[s];
            RawScan head;
            WS_TRY(streamScan(inputs[s], chunkPoints, head, [&](RawScan& chunk) -> Status {
                local.clear();
                for (size_t i = 0; i < chunk.xyz.size(); ++i) {
                    const glm::dvec3& p = chunk.xyz[i];
                    if (!finite(p)) continue;
                    const glm::vec3 q(p - origin);
                    const uint16_t sta = plan.firstStation != SIZE_MAX
                                             ? uint16_t(plan.firstStation + chunk.stationOfPoint[i])
                                             : plan.stationOf;
                    if (auto w = out.push({q, sta}); !w) return w;
                    if (wantSpacing) local.push_back(q);
                }
                written += chunk.xyz.size();
                if (wantSpacing) spacing.addCoverage(local.data(), local.size());
                ctx.progress("read", 0.5 + 0.5 * double(s) / double(inputs.size()));
                return ctx.isCancelled() ? Status(Error::cancelled()) : Status(Ok{});
            }));
        }
        WS_TRY(out.flush());
        size_t records = 0;
        for (const auto& plan : plans) records += plan.records;
        if (written != records)
            return Error::badInput(source + ": the scans changed while they were read (" + std::to_string(records) +
                                   " points, then " + std::to_string(written) + ")");
        st.spillBytes += uint64_t(kept) * sizeof(SpillPoint);
    }
    return Ok{};
}

/// 3. The voxel size (ob.h comes in as the config gives it) and the normal radius it makes.
Status voxelPass(OutOfCoreBuild& ob, PointSpacingEstimator& spacing) {
    Context& ctx = ob.ctx;
    const ModelConfig& cfg = ob.cfg;
    const size_t kept = ob.kept;
    const bool wantSpacing = ob.wantSpacing;
    const SpillFile& spill = ob.spill;
    double& h = ob.h;
    std::string& voxelFrom = ob.voxelFrom;
    double& pointSpacing = ob.pointSpacing;

    // 3. The voxel: given, from the density, or from the scan's point spacing (its nearest-neighbour passes over the
    //    spill file).
    voxelFrom = cfg.grid.voxelSize > 0 ? "voxel" : "density";
    if (wantSpacing) {
        ScopedTimer timer(ctx, "point spacing");
        std::vector<glm::vec3> pos;
        while (spacing.beginPass()) {
            WS_TRY(forEachBlock(spill, 0, kept, [&](const SpillPoint* p, size_t n) -> Status {
                pos.resize(n);
                for (size_t i = 0; i < n; ++i) pos[i] = p[i].p;
                spacing.addNearest(pos.data(), n);
                return ctx.isCancelled() ? Status(Error::cancelled()) : Status(Ok{});
            }));
            spacing.endPass();
        }
        const PointSpacing sp = spacing.result();
        pointSpacing = sp.spacing();
        h = voxelForSpacing(ctx, cfg, h, sp, voxelFrom);
    }
    spacing = PointSpacingEstimator(0);
    ob.rVox = normalRadiusVoxels(cfg.normals, h);
    const double rVox = ob.rVox;
    if (!(rVox >= 1 && rVox <= 8))
        return Error::badInput("--normal-radius " + std::to_string(rVox * h) + " m is " + std::to_string(rVox) +
                               " voxels of " + std::to_string(h) + " m; it must lie in [1, 8] voxels");
    ob.gridCfg = cfg.grid;
    ob.gridCfg.voxelSize = h;
    return Ok{};
}

/// 4. Tiles: the points per column of bricks, the tile edge that fits the bound, the points binned by tile.
Status tilesPass(OutOfCoreBuild& ob) {
    Context& ctx = ob.ctx;
    const OutOfCoreConfig& ooc = ob.ooc;
    const size_t kept = ob.kept;
    const std::string& source = ob.source;
    const SpillFile& spill = ob.spill;
    const double h = ob.h;
    const fs::path& tempDir = ob.tempDir;
    OutOfCoreStats& st = ob.st;

    ob.usable = ooc.maxMemory - BYTES_FIXED;
    const double usable = ob.usable;
    if (!(usable > 0))
        return Error::badInput("--max-memory " + num(ooc.maxMemory / 1e9) + " GB: walkscan itself takes about " +
                               bytes(BYTES_FIXED));
    const double tileCapacity = 0.5 * usable / BYTES_PER_TILE_POINT; // points
    int& tileBricks = ob.tileBricks;
    tileBricks = ooc.tileBricks;
    std::vector<uint64_t>& tileStart = ob.tileStart;
    glm::i64vec2 &colLo = ob.colLo, &colHi = ob.colHi, &tileN = ob.tileN;
    auto brickColumn = [&](const glm::vec3& p, glm::i64vec2& col) {
        const glm::dvec3 q = glm::floor(glm::dvec3(p) / h); // as buildSparseGrid: the grid's corner is the origin
        col = {int64_t(q.x) >> BRICK_LOG2, int64_t(q.y) >> BRICK_LOG2};
        return std::abs(q.x) <= double(1 << 20) && std::abs(q.y) <= double(1 << 20) && std::abs(q.z) <= double(1 << 20);
    };
    auto tileOf = [&](glm::i64vec2 col) {
        const int64_t tx = (col.x - colLo.x) / tileBricks, ty = (col.y - colLo.y) / tileBricks;
        return size_t(tx * tileN.y + ty);
    };
    SpillFile& binned = ob.binned;
    ob.tilesFile = &spill;
    {
        ScopedTimer timer(ctx, "tiles");
        std::unordered_map<uint64_t, uint64_t> columns; // brick column → points
        bool outOfRange = false;
        WS_TRY(forEachBlock(spill, 0, kept, [&](const SpillPoint* p, size_t n) -> Status {
            glm::i64vec2 last(INT64_MIN);
            uint64_t run = 0;
            for (size_t i = 0; i < n; ++i) {
                glm::i64vec2 c;
                if (!brickColumn(p[i].p, c)) outOfRange = true;
                if (c != last) {
                    if (run) columns[uint64_t(last.x) << 32 ^ uint64_t(uint32_t(last.y))] += run;
                    last = c;
                    run = 0;
                    colLo = glm::min(colLo, c);
                    colHi = glm::max(colHi, c);
                }
                ++run;
            }
            if (run) columns[uint64_t(last.x) << 32 ^ uint64_t(uint32_t(last.y))] += run;
            return Ok{};
        }));
        if (outOfRange)
            return Error::badInput(source + ": the cloud reaches more than 2^20 voxels (" +
                                   std::to_string(std::ldexp(h, 20)) + " m) from its origin; use a larger --voxel");
        // The points of each tile for a tile edge of tb bricks: the largest one, and the tiles' box.
        auto tilePoints = [&](int tb, uint64_t& largest) {
            std::unordered_map<uint64_t, uint64_t> perTile;
            largest = 0;
            for (const auto& [key, count] : columns) {
                const int64_t cx = int64_t(key) >> 32, cy = int32_t(uint32_t(key));
                uint64_t& n = perTile[uint64_t((cx - colLo.x) / tb) << 32 ^ uint64_t((cy - colLo.y) / tb)];
                n += count;
                largest = std::max(largest, n);
            }
        };
        if (tileBricks == 0) {
            // The largest power of two whose largest tile fits; one column of bricks at least.
            tileBricks = 1;
            for (int tb = 1 << 12; tb >= 1; tb /= 2) {
                uint64_t largest = 0;
                tilePoints(tb, largest);
                if (double(largest) <= tileCapacity) {
                    tileBricks = tb;
                    break;
                }
                if (tb == 1)
                    return Error::badInput("--max-memory " + num(ooc.maxMemory / 1e9) +
                                           " GB: one column of 8×8 voxels (" + num(8 * h) + " m square) holds " +
                                           std::to_string(largest) + " points, more than the bound lets a tile hold (" +
                                           std::to_string(size_t(tileCapacity)) +
                                           "); give more memory or a larger --voxel");
            }
        }
        tileN = (colHi - colLo) / int64_t(tileBricks) + int64_t(1);
        const size_t nTiles = size_t(tileN.x * tileN.y);
        std::vector<uint64_t> count(nTiles, 0);
        for (const auto& [key, n] : columns) count[tileOf({int64_t(key) >> 32, int32_t(uint32_t(key))})] += n;
        tileStart.assign(nTiles + 1, 0);
        for (size_t t = 0; t < nTiles; ++t) tileStart[t + 1] = tileStart[t] + count[t];
        for (size_t t = 0; t < nTiles; ++t)
            if (count[t]) {
                ++st.tiles;
                st.maxTilePoints = std::max<size_t>(st.maxTilePoints, count[t]);
            }
        st.tileBricks = size_t(tileBricks);
        if (st.tiles > 1) {
            // Binned: each tile's points, in cloud order, at its offset in a second file.
            auto b = SpillFile::create(tempDir);
            if (!b) return b.error();
            binned = std::move(*b);
            ob.tilesFile = &binned;
            const size_t buffer = std::clamp<size_t>(
                size_t(0.1 * usable / double(sizeof(SpillPoint)) / double(st.tiles)), 256, size_t(1) << 16);
            std::vector<std::unique_ptr<SpillWriter>> writers(nTiles);
            for (size_t t = 0; t < nTiles; ++t)
                if (count[t]) writers[t] = std::make_unique<SpillWriter>(binned, tileStart[t], buffer);
            WS_TRY(forEachBlock(spill, 0, kept, [&](const SpillPoint* p, size_t n) -> Status {
                for (size_t i = 0; i < n; ++i) {
                    glm::i64vec2 c;
                    brickColumn(p[i].p, c);
                    if (auto w = writers[tileOf(c)]->push(p[i]); !w) return w;
                }
                return ctx.isCancelled() ? Status(Error::cancelled()) : Status(Ok{});
            }));
            for (auto& w : writers)
                if (w) WS_TRY(w->flush());
            st.spillBytes += uint64_t(kept) * sizeof(SpillPoint);
        }
        ctx.info("out of core: " + std::to_string(kept) + " points in " + std::to_string(st.tiles) + " tiles of " +
                 std::to_string(tileBricks) + "×" + std::to_string(tileBricks) + " bricks (" + num(tileBricks * 8 * h) +
                 " m square), the largest " + std::to_string(st.maxTilePoints) + " points; bound " +
                 num(ooc.maxMemory / 1e9) + " GB");
    }
    return Ok{};
}

/// 5. Grid and down-sampling, tile by tile, into ob.voxels and ob.flat (in tile order).
Status downsamplePass(OutOfCoreBuild& ob) {
    Context& ctx = ob.ctx;
    const ModelConfig& cfg = ob.cfg;
    const OutOfCoreConfig& ooc = ob.ooc;
    ModelAccelerator* gpu = ob.gpu;
    const std::vector<uint64_t>& tileStart = ob.tileStart;
    const SpillFile* tilesFile = ob.tilesFile;
    const glm::dvec3 origin = ob.origin;
    const std::string& source = ob.source;
    const std::vector<glm::dvec3>& scannerOrigins = ob.scannerOrigins;
    const GridConfig& gridCfg = ob.gridCfg;
    const double usable = ob.usable;
    const double h = ob.h;
    std::vector<glm::ivec3>& voxels = ob.voxels;
    Downsampled& flat = ob.flat;

    double gridSeconds = 0, downSeconds = 0;
    {
        QuietContext quiet;
        std::vector<SpillPoint> buf;
        const size_t nTiles = tileStart.size() - 1;
        for (size_t t = 0; t < nTiles; ++t) {
            const uint64_t b = tileStart[t], e = tileStart[t + 1];
            if (b == e) continue;
            if (ctx.isCancelled()) return Error::cancelled();
            buf.resize(size_t(e - b));
            WS_TRY(tilesFile->read(b, buf.data(), buf.size()));
            PointCloud tile;
            tile.origin = origin;
            tile.source = source;
            tile.scannerOrigins = scannerOrigins;
            tile.positions.resize(buf.size());
            if (!scannerOrigins.empty()) tile.station.resize(buf.size());
            for (size_t i = 0; i < buf.size(); ++i) {
                tile.positions[i] = buf[i].p;
                if (!scannerOrigins.empty()) tile.station[i] = uint16_t(buf[i].station);
            }
            buf = {};
            const double t0 = nowSeconds();
            auto grid = buildSparseGrid(quiet.ctx, gridCfg, tile);
            if (!grid) return grid.error();
            const double t1 = nowSeconds();
            auto down = gpu ? gpu->downsample(quiet.ctx, cfg.downsample, *grid, tile)
                            : downsampleVoxels(quiet.ctx, cfg.downsample, *grid, tile);
            if (!down) return down.error();
            gridSeconds += t1 - t0;
            downSeconds += nowSeconds() - t1;
            voxels.insert(voxels.end(), grid->voxels.begin(), grid->voxels.end());
            flat.centroids.insert(flat.centroids.end(), down->centroids.begin(), down->centroids.end());
            flat.station.insert(flat.station.end(), down->station.begin(), down->station.end());
            flat.pointCount.insert(flat.pointCount.end(), down->pointCount.begin(), down->pointCount.end());
            if (double(voxels.size()) * BYTES_PER_VOXEL > usable)
                return Error::badInput("--max-memory " + num(ooc.maxMemory / 1e9) +
                                       " GB is too small for the model itself: its voxels (more than " +
                                       std::to_string(voxels.size()) + " of " + num(h) + " m) take about " +
                                       bytes(double(voxels.size()) * BYTES_PER_VOXEL) + " beside the " +
                                       bytes(BYTES_FIXED) +
                                       " walkscan takes itself; give more memory or a larger --voxel");
            ctx.progress("downsample", double(t + 1) / double(nTiles));
        }
    }
    ctx.addTiming("grid", gridSeconds);
    ctx.addTiming("downsample", downSeconds);
    return Ok{};
}

/// The whole voxel grid (the output), in the in-memory order: brick-major, slot order inside a brick.
Status wholeGrid(OutOfCoreBuild& ob, SparseGrid& grid, Downsampled& down) {
    Context& ctx = ob.ctx;
    const double h = ob.h;
    const glm::dvec3 origin = ob.origin;
    std::vector<glm::ivec3>& voxels = ob.voxels;
    Downsampled& flat = ob.flat;

    {
        ScopedTimer timer(ctx, "grid: voxels");
        std::vector<uint32_t> order;
        auto g = gridFromVoxels(h, origin, origin, voxels, &order);
        if (!g) return g.error();
        grid = std::move(*g);
        voxels = {};
        const size_t nv = order.size();
        down.centroids.resize(nv);
        down.station.resize(nv);
        down.pointCount.resize(nv);
        for (size_t v = 0; v < nv; ++v) {
            down.centroids[v] = flat.centroids[order[v]];
            down.station[v] = flat.station[order[v]];
            down.pointCount[v] = flat.pointCount[order[v]];
        }
        flat = {};
    }
    return Ok{};
}

/// 6. Normals, tile by tile with a halo, into normals (one per voxel of grid, zero where none); then oriented.
Status normalsPass(OutOfCoreBuild& ob, const SparseGrid& grid, const Downsampled& down,
                   std::vector<glm::vec3>& normals) {
    Context& ctx = ob.ctx;
    const ModelConfig& cfg = ob.cfg;
    ModelAccelerator* gpu = ob.gpu;
    const double rVox = ob.rVox;
    const double h = ob.h;
    const glm::dvec3 origin = ob.origin;
    const std::vector<glm::dvec3>& scannerOrigins = ob.scannerOrigins;
    const glm::i64vec2 colLo = ob.colLo;
    const int tileBricks = ob.tileBricks;

    // 6. Normals, tile by tile with a halo of the normal radius plus the wide radius (so each neighbour whose plane a
    //    tile voxel reads has its whole neighbourhood); the orientation by free space on the whole grid after.
    {
        ScopedTimer timer(ctx, "normals");
        const BrickTable& bt = grid.bricks;
        const size_t nb = bt.origins.size();
        std::vector<uint32_t> brickStart(nb + 1, uint32_t(grid.voxelCount()));
        for (size_t v = grid.voxelCount(); v-- > 0;) {
            const int32_t b = bt.findBrick(grid.voxels[v] >> BRICK_LOG2);
            brickStart[size_t(b)] = uint32_t(v);
        }
        const int R = int(std::floor(rVox + 1e-9));
        const int wideR = int(std::floor(wideRadiusVoxels(cfg.normals, rVox) + 1e-9));
        const int64_t haloBricks = (R + wideR + BRICK_DIM - 1) / BRICK_DIM;
        // The bricks of each tile.
        std::unordered_map<uint64_t, std::vector<int32_t>> tileBricksOf;
        auto tileKey = [](int64_t tx, int64_t ty) { return uint64_t(tx) << 32 ^ uint64_t(uint32_t(ty)); };
        for (size_t b = 0; b < nb; ++b) {
            const glm::ivec3 c = bt.origins[b] >> BRICK_LOG2;
            tileBricksOf[tileKey(floorDiv(c.x - colLo.x, tileBricks), floorDiv(c.y - colLo.y, tileBricks))].push_back(
                int32_t(b));
        }
        NormalsConfig tileCfg = cfg.normals;
        tileCfg.freeSpaceReach = 0; // oriented on the whole grid below
        QuietContext quiet;
        const int64_t haloTiles = (haloBricks + tileBricks - 1) / tileBricks;
        size_t done = 0;
        std::vector<char> isOwn(nb, 0);
        for (const auto& [key, own] : tileBricksOf) {
            if (ctx.isCancelled()) return Error::cancelled();
            if (tileBricksOf.size() == 1) { // one tile: the whole grid is its own, no halo to add
                auto n = gpu ? gpu->normals(quiet.ctx, tileCfg, grid, down, scannerOrigins)
                             : estimateNormals(quiet.ctx, tileCfg, grid, down, scannerOrigins);
                if (!n) return n.error();
                normals = std::move(*n);
                break;
            }
            const int64_t tx = int64_t(key) >> 32, ty = int32_t(uint32_t(key));
            const int64_t x0 = colLo.x + tx * tileBricks - haloBricks; // the tile and its halo: bricks [x0, x1)
            const int64_t x1 = colLo.x + (tx + 1) * tileBricks + haloBricks;
            const int64_t y0 = colLo.y + ty * tileBricks - haloBricks,
                          y1 = colLo.y + (ty + 1) * tileBricks + haloBricks;
            std::vector<int32_t> bricks;
            for (int64_t dx = -haloTiles; dx <= haloTiles; ++dx)
                for (int64_t dy = -haloTiles; dy <= haloTiles; ++dy) {
                    auto it = tileBricksOf.find(tileKey(tx + dx, ty + dy));
                    if (it == tileBricksOf.end()) continue;
                    for (const int32_t b : it->second) {
                        const glm::ivec3 c = bt.origins[size_t(b)] >> BRICK_LOG2;
                        if (c.x >= x0 && c.x < x1 && c.y >= y0 && c.y < y1) bricks.push_back(b);
                    }
                }
            std::sort(bricks.begin(), bricks.end()); // the global voxel order, kept in the tile's grid
            std::vector<glm::ivec3> coords;
            std::vector<uint32_t> global;
            Downsampled sub;
            for (const int32_t b : bricks)
                for (uint32_t v = brickStart[size_t(b)]; v < brickStart[size_t(b) + 1]; ++v) {
                    coords.push_back(grid.voxels[v]);
                    global.push_back(v);
                    sub.centroids.push_back(down.centroids[v]);
                    sub.station.push_back(down.station[v]);
                    sub.pointCount.push_back(down.pointCount[v]);
                }
            std::vector<uint32_t> order;
            auto subGrid = gridFromVoxels(h, origin, origin, coords, &order);
            if (!subGrid) return subGrid.error();
            for (size_t i = 0; i < order.size(); ++i)
                if (order[i] != i) return Error::runtime("out of core: a tile's voxels are not in the grid's order");
            auto n = gpu ? gpu->normals(quiet.ctx, tileCfg, *subGrid, sub, scannerOrigins)
                         : estimateNormals(quiet.ctx, tileCfg, *subGrid, sub, scannerOrigins);
            if (!n) return n.error();
            for (const int32_t b : own) isOwn[size_t(b)] = 1;
            size_t k = 0;
            for (const int32_t b : bricks)
                for (uint32_t v = brickStart[size_t(b)]; v < brickStart[size_t(b) + 1]; ++v, ++k)
                    if (isOwn[size_t(b)]) normals[v] = (*n)[k];
            for (const int32_t b : own) isOwn[size_t(b)] = 0;
            ctx.progress("normals", double(++done) / double(tileBricksOf.size()));
        }
        orientByFreeSpace(cfg.normals, grid, down, normals);
    }
    return Ok{};
}

} // namespace

Result<ModelBuild> buildEnvironmentModelOutOfCore(Context& ctx, const ModelConfig& cfg, const OutOfCoreConfig& ooc,
                                                  const std::vector<ScanInput>& inputs, ReadReport* report,
                                                  OutOfCoreStats* stats, ModelAccelerator* accelerator) {
    // 0. Device and parameters, before the first long stage.
    if (cfg.device == Device::Gpu && !accelerator)
        return Error::runtime("--device gpu: no GPU (Vulkan compute) device is available; use --device cpu or auto");
    ModelAccelerator* gpu = cfg.device == Device::Cpu ? nullptr : accelerator;
    auto h0 = voxelSizeFor(cfg.grid);
    if (!h0) return h0.error();
    if (!(ooc.maxMemory > 0)) return Error::badInput("--max-memory must be positive");
    if (ooc.tileBricks < 0) return Error::badInput("the tile size must be ≥ 0 bricks");
    if (!(cfg.classify.maxSlopeDeg > 0 && cfg.classify.maxSlopeDeg < 90))
        return Error::badInput("--max-slope " + std::to_string(cfg.classify.maxSlopeDeg) +
                               ": it must lie in (0, 90) degrees");
    if (inputs.empty()) return Error::badInput("no scan files given");
    OutOfCoreBuild ob(ctx, cfg, ooc, inputs, gpu, std::max<size_t>(1024, ooc.chunkPoints),
                      ooc.tempDir.empty() ? fs::temp_directory_path() : ooc.tempDir);
    // 1. Pass 1: bounds, counts and stations, as readScans and shiftToLocal find them.
    WS_TRY(readPass(ob, report));

    // 2. Pass 2: the local float positions and stations into the spill file, in cloud order; the point spacing's
    //    coverage and samples on the way.
    ob.wantSpacing = cfg.grid.voxelSize <= 0 && cfg.voxelFromSpacing;
    PointSpacingEstimator spacing(ob.kept);
    WS_TRY(spillPass(ob, spacing));

    // 3. The voxel: given, from the density, or from the scan's point spacing.
    ob.h = *h0;
    WS_TRY(voxelPass(ob, spacing));

    // 4. Tiles: the points per column of bricks, the tile edge that fits the bound, the points binned by tile.
    WS_TRY(tilesPass(ob));

    // 5. Grid and down-sampling, tile by tile.
    WS_TRY(downsamplePass(ob));
    ob.binned = SpillFile();
    ob.spill = SpillFile();

    // The whole voxel grid (the output), in the in-memory order.
    SparseGrid grid;
    Downsampled down;
    WS_TRY(wholeGrid(ob, grid, down));

    // 6. Normals, tile by tile with a halo; the orientation by free space on the whole grid after.
    std::vector<glm::vec3> normals(grid.voxelCount(), glm::vec3(0.f));
    WS_TRY(normalsPass(ob, grid, down, normals));
    const std::vector<glm::dvec3>& scannerOrigins = ob.scannerOrigins;
    const glm::dvec3 origin = ob.origin;
    const double rVox = ob.rVox;

    // 7. Classification and walk surfaces on the whole voxel grid.
    auto walk = gpu ? gpu->classify(ctx, cfg.classify, normals) : classifyWalk(ctx, cfg.classify, normals);
    if (!walk) return walk.error();
    // Stair treads the normals' spheres blurred into a slope (at a voxel as coarse as a tread): walk, facing up.
    {
        auto treads = findLevelTreads(ctx, cfg.treads, cfg.classify.maxSlopeDeg, rVox * grid.voxelSize, grid,
                                      down.centroids, normals, *walk);
        if (!treads) return treads.error();
        for (const uint32_t v : *treads) {
            (*walk)[v] = 1;
            normals[v] = glm::vec3(0.f, 0.f, 1.f);
        }
    }
    // A lattice scan's floors split by a cell boundary: their walk points on the boundary (one level surface).
    auto lattice = levelLatticeWalkSurfaces(ctx, cfg.lattice, grid, down.centroids, normals, *walk);
    if (!lattice) return lattice.error();
    for (const auto& [v, z] : lattice->heights) down.centroids[v].z = z;
    for (const uint32_t v : lattice->stacked) (*walk)[v] = 0;
    for (const uint32_t v : lattice->edges) {
        (*walk)[v] = 1;
        normals[v] = glm::vec3(0.f, 0.f, 1.f);
    }
    std::vector<glm::vec3> stations;
    for (const auto& o : scannerOrigins) stations.emplace_back(o - origin);
    auto surfaces = growWalkSurfaces(ctx, cfg.surfaces, grid, down.centroids, *walk, stations);
    if (!surfaces) return surfaces.error();

    ModelBuild out;
    EnvironmentModel& m = out.model;
    m.origin = origin;
    m.voxelSize = grid.voxelSize;
    m.gridOrigin = grid.gridOrigin;
    m.points = std::move(down.centroids);
    m.voxels = grid.voxels;
    m.normals = std::move(normals);
    m.isWalk = std::move(walk).value();
    m.surfaceId = std::move(surfaces->surfaceId);
    m.surfaces = std::move(surfaces->surfaces);
    m.scannerOrigins = scannerOrigins;
    m.maxSlopeDeg = cfg.classify.maxSlopeDeg;
    m.normalRadius = rVox * grid.voxelSize;
    m.normalWideRadius = wideRadiusVoxels(cfg.normals, rVox) * grid.voxelSize;
    m.device = gpu ? gpu->deviceName() : "cpu";
    m.voxelFrom = ob.voxelFrom;
    m.pointSpacing = ob.pointSpacing;
    m.latticePitch = lattice->pitch;
    out.droppedFragments = surfaces->droppedFragments;
    out.grid = std::move(grid);
    if (stats) *stats = ob.st;
    return out;
}

} // namespace host
