// Passes 1-4 of the out-of-core build (out_of_core.cpp): the scans read for their bounds, the points spilled in the
// local frame, the voxel size, and the points binned by tile.
#include "model/out_of_core_build.h"

namespace host {

namespace out_of_core_detail {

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

} // namespace out_of_core_detail

} // namespace host
