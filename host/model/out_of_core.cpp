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
#include "model/out_of_core_build.h"

namespace host {

namespace {

using namespace out_of_core_detail;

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
