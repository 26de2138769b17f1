#include "gpu/kernels/voxel_model.h"

#include "gpu/sequence.h"
#include "gpu/split.h"
#include "shaders/shared/voxel_model.h"

#include "core/context.h"

#include <algorithm>
#include <cmath>
#include <span>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace gpu {

namespace {

template <class T> std::span<const T> view(const std::vector<T>& v) {
    return std::span<const T>(v);
}

host::Result<Buffer> deviceBuffer(const Context& ctx, std::uint64_t bytes, const std::string& label) {
    return Buffer::create(ctx, std::max<std::uint64_t>(bytes, 16), MemoryUse::DeviceLocal, label);
}

// Records `fn(push.first_group, groups)` dispatches covering `items` invocations in parts the device allows.
template <class Fn>
host::Status forEachDispatch(const Context& ctx, std::uint64_t items, std::uint32_t maxGroups, Fn&& fn) {
    const std::uint64_t groups = (items + shaders::VOXEL_WORKGROUP - 1) / shaders::VOXEL_WORKGROUP;
    auto parts = splitDispatch(ctx.limits(), groups, maxGroups);
    if (!parts) return parts.error();
    for (const Chunk& p : *parts) fn(std::uint32_t(p.first), std::uint32_t(p.count));
    return host::Ok{};
}

} // namespace

host::Result<std::unique_ptr<VoxelModelKernels>> VoxelModelKernels::create(const Context& ctx,
                                                                           const VoxelModelConfig& cfg) {
    std::unique_ptr<VoxelModelKernels> k(new VoxelModelKernels());
    k->m_ctx = &ctx;
    k->m_config = cfg;
    const std::uint32_t wg = shaders::VOXEL_WORKGROUP;
    if (wg > ctx.limits().maxWorkGroupInvocations || wg > ctx.limits().maxWorkGroupSize[0])
        return host::Error::runtime("voxel kernels: the device allows fewer than 64 invocations per workgroup");
    auto ds = ComputePipeline::create(ctx, {"voxel_downsample", 6, sizeof(shaders::VoxelDownsamplePush), {wg}});
    if (!ds) return ds.error();
    auto pca = ComputePipeline::create(ctx, {"voxel_pca", 8, sizeof(shaders::VoxelNormalsPush), {wg}});
    if (!pca) return pca.error();
    auto orient = ComputePipeline::create(ctx, {"voxel_orient", 11, sizeof(shaders::VoxelNormalsPush), {wg}});
    if (!orient) return orient.error();
    auto cls = ComputePipeline::create(ctx, {"voxel_classify", 2, sizeof(shaders::VoxelClassifyPush), {wg}});
    if (!cls) return cls.error();
    k->m_downsample = std::move(ds).value();
    k->m_pca = std::move(pca).value();
    k->m_orient = std::move(orient).value();
    k->m_classify = std::move(cls).value();
    return k;
}

std::string VoxelModelKernels::deviceName() const {
    return "gpu: " + m_ctx->chosen().name;
}

std::uint64_t VoxelModelKernels::normalsBinding() const {
    const std::uint64_t dev = m_ctx->limits().maxStorageBufferRange;
    return m_config.normalsBindingBytes ? std::min(m_config.normalsBindingBytes, dev) : dev;
}

std::uint64_t VoxelModelKernels::downsampleBinding() const {
    const std::uint64_t dev = m_ctx->limits().maxStorageBufferRange;
    return m_config.downsampleBindingBytes ? std::min(m_config.downsampleBindingBytes, dev) : dev;
}

host::Result<host::Downsampled> VoxelModelKernels::downsample(host::Context& ctx, const host::DownsampleConfig&,
                                                              const host::SparseGrid& grid,
                                                              const host::PointCloud& cloud) {
    host::ScopedTimer timer(ctx, "downsample");
    const std::size_t nv = grid.voxelCount();
    const bool haveStations = cloud.station.size() == cloud.size();
    host::Downsampled out;
    out.centroids.assign(nv, glm::vec3(0.f));
    out.station.assign(nv, host::NO_STATION);
    out.pointCount.resize(nv);
    for (std::size_t v = 0; v < nv; ++v) out.pointCount[v] = grid.voxelStart[v + 1] - grid.voxelStart[v];

    // Chunks of whole voxels: points (12 + 4 bytes) and voxel arrays (12 + 4 + 12 + 4 bytes) within one binding.
    const std::uint64_t limit = downsampleBinding();
    m_lastGpuSeconds = 0;
    std::size_t v0 = 0;
    while (v0 < nv) {
        std::size_t v1 = v0;
        while (v1 < nv && std::uint64_t(grid.voxelStart[v1 + 1] - grid.voxelStart[v0]) * 12 <= limit &&
               std::uint64_t(v1 + 2 - v0) * 12 <= limit)
            ++v1;
        if (v1 == v0)
            return host::Error::runtime("downsample: one voxel holds more points than a storage-buffer binding");
        const std::uint32_t p0 = grid.voxelStart[v0], p1 = grid.voxelStart[v1];
        const std::size_t np = p1 - p0, cv = v1 - v0;
        // The points grouped by voxel (a gather over the whole cloud: in parallel, as the CPU reference reads it).
        std::vector<float> pos(np * 3);
        std::vector<std::uint32_t> st(np, shaders::VOXEL_NO_STATION);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, np, 1 << 16),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                              for (std::size_t k = r.begin(); k < r.end(); ++k) {
                                  const std::uint32_t i = grid.pointOrder[p0 + k];
                                  for (int a = 0; a < 3; ++a) pos[3 * k + std::size_t(a)] = cloud.positions[i][a];
                                  if (haveStations) st[k] = cloud.station[i];
                              }
                          });
        std::vector<std::uint32_t> start(cv + 1);
        std::vector<std::int32_t> coords(cv * 3);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cv, 1 << 16),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                              for (std::size_t v = r.begin(); v < r.end(); ++v) {
                                  start[v] = grid.voxelStart[v0 + v] - p0;
                                  for (int a = 0; a < 3; ++a) coords[3 * v + std::size_t(a)] = grid.voxels[v0 + v][a];
                              }
                          });
        start[cv] = grid.voxelStart[v0 + cv] - p0;

        auto bPos = deviceBuffer(*m_ctx, np * 12, "downsample positions");
        auto bStart = deviceBuffer(*m_ctx, (cv + 1) * 4, "downsample voxel starts");
        auto bCoords = deviceBuffer(*m_ctx, cv * 12, "downsample voxel coordinates");
        auto bSt = deviceBuffer(*m_ctx, np * 4, "downsample point stations");
        auto bCent = deviceBuffer(*m_ctx, cv * 12, "downsample centroids");
        auto bVst = deviceBuffer(*m_ctx, cv * 4, "downsample voxel stations");
        for (auto* b : {&bPos, &bStart, &bCoords, &bSt, &bCent, &bVst})
            if (!b->ok()) return b->error();
        std::vector<float> cent(cv * 3);
        std::vector<std::uint32_t> vst(cv);
        Sequence seq(*m_ctx);
        seq.upload(*bPos, view(pos)).upload(*bStart, view(start)).upload(*bCoords, view(coords)).upload(*bSt, view(st));
        WS_TRY(
            forEachDispatch(*m_ctx, cv, m_config.maxGroupsPerDispatch, [&](std::uint32_t first, std::uint32_t groups) {
                const shaders::VoxelDownsamplePush push{std::uint32_t(cv), first, float(grid.voxelSize), 0};
                seq.dispatch(m_downsample,
                             {BufferRange(*bPos), BufferRange(*bStart), BufferRange(*bCoords), BufferRange(*bSt),
                              BufferRange(*bCent), BufferRange(*bVst)},
                             push, groups, "voxel downsample");
            }));
        seq.download(*bCent, std::span<float>(cent)).download(*bVst, std::span<std::uint32_t>(vst));
        WS_TRY(seq.run());
        m_lastGpuSeconds += seq.gpuSeconds();
        for (std::size_t v = 0; v < cv; ++v) {
            out.centroids[v0 + v] = {cent[3 * v], cent[3 * v + 1], cent[3 * v + 2]};
            out.station[v0 + v] = std::uint16_t(std::min<std::uint32_t>(vst[v], host::NO_STATION));
        }
        v0 = v1;
        ctx.progress("downsample", double(v0) / double(nv));
        if (ctx.isCancelled()) return host::Error::cancelled();
    }
    return out;
}

namespace {

// One chunk of the normal kernels: the voxels of bricks [b0, b1) (global voxel range [v0, v1)), and the windows
// its bindings hold: per-voxel outputs and brick slots from ownVoxel, brick neighbours from ownBrick, centroids (and
// the orient kernel's raw normals and variations) over [winVoxel, winVoxelEnd), brick masks and word bases over
// [winBrick, winBrickEnd). Window starts are rounded down to `align` elements for the binding offset alignment.
struct NormalsChunk {
    std::uint32_t b0, b1, v0, v1;
    std::uint32_t ownVoxel, ownBrick, winVoxel, winVoxelEnd, winBrick, winBrickEnd;
};

// Greedy chunks of whole bricks whose windows each fit `limit` bytes. Voxels are brick-major and bricks sorted by
// (x, y, z), so a chunk's 27-neighbourhood spans its own bricks and about one x-slab of bricks on either side.
host::Result<std::vector<NormalsChunk>> planNormalsChunks(const host::BrickLayout& layout, std::size_t nv,
                                                          std::size_t nb, std::uint64_t limit, std::uint32_t align) {
    std::vector<std::uint32_t> brickFirst(nb + 1, std::uint32_t(nv));
    for (std::size_t v = nv; v-- > 0;) brickFirst[layout.voxelBrickSlot[v] >> 9] = std::uint32_t(v);
    for (std::size_t b = nb; b-- > 0;) brickFirst[b] = std::min(brickFirst[b], brickFirst[b + 1]);
    auto down = [align](std::uint32_t i) { return i / align * align; };
    std::vector<NormalsChunk> out;
    std::uint32_t b0 = 0;
    while (b0 < nb) {
        std::uint32_t lo = UINT32_MAX, hi = 0, b1 = b0;
        NormalsChunk c{};
        while (b1 < nb) {
            std::uint32_t nlo = lo, nhi = hi;
            for (int k = 0; k < 27; ++k) {
                const std::int32_t n = layout.neighbours[std::size_t(b1) * 27 + std::size_t(k)];
                if (n < 0) continue;
                nlo = std::min(nlo, std::uint32_t(n));
                nhi = std::max(nhi, std::uint32_t(n));
            }
            NormalsChunk t{b0,
                           b1 + 1,
                           brickFirst[b0],
                           brickFirst[b1 + 1],
                           down(brickFirst[b0]),
                           down(b0),
                           down(brickFirst[nlo]),
                           brickFirst[nhi + 1],
                           down(nlo),
                           nhi + 1};
            const bool fits = std::uint64_t(t.winVoxelEnd - t.winVoxel) * 12 <= limit &&
                              std::uint64_t(t.winBrickEnd - t.winBrick) * 64 <= limit &&
                              std::uint64_t(t.b1 - t.ownBrick) * 108 <= limit &&
                              std::uint64_t(t.v1 - t.ownVoxel) * 12 <= limit;
            if (!fits) break;
            c = t;
            lo = nlo;
            hi = nhi;
            ++b1;
        }
        if (b1 == b0)
            return host::Error::runtime("normals on the GPU: the neighbourhood of one brick exceeds a storage-buffer "
                                        "binding (" +
                                        std::to_string(limit) + " bytes)");
        out.push_back(c);
        b0 = b1;
    }
    return out;
}

} // namespace

host::Result<std::vector<glm::vec3>> VoxelModelKernels::normals(host::Context& ctx, const host::NormalsConfig& cfg,
                                                                const host::SparseGrid& grid,
                                                                const host::Downsampled& pts,
                                                                const std::vector<glm::dvec3>& scannerOrigins) {
    host::ScopedTimer timer(ctx, "normals");
    const double h = grid.voxelSize;
    const double rVox = host::normalRadiusVoxels(cfg, h);
    if (!(rVox >= 1 && rVox <= 8))
        return host::Error::badInput("--normal-radius " + std::to_string(rVox * h) + " m is " + std::to_string(rVox) +
                                     " voxels; it must lie in [1, 8] voxels");
    const std::size_t nv = grid.voxelCount();
    if (nv == 0) return std::vector<glm::vec3>{};
    const auto layout = host::makeBrickLayout(grid);
    const std::size_t nb = grid.bricks.origins.size();
    const std::uint64_t align = std::max<std::uint64_t>(1, m_ctx->limits().minStorageBufferOffsetAlignment / 4);
    auto chunks = planNormalsChunks(layout, nv, nb, normalsBinding(), std::uint32_t(align));
    if (!chunks) return chunks.error();
    if (chunks->size() > 1)
        ctx.info("normals on the GPU: " + std::to_string(nv) + " voxels in " + std::to_string(chunks->size()) +
                 " chunks below the " + std::to_string(normalsBinding()) + "-byte storage-buffer binding limit");
    std::vector<float> cent(nv * 3);
    for (std::size_t v = 0; v < nv; ++v)
        for (int a = 0; a < 3; ++a) cent[3 * v + std::size_t(a)] = pts.centroids[v][a];
    std::vector<std::uint32_t> station(pts.station.begin(), pts.station.end());
    for (auto& st : station)
        if (st == host::NO_STATION) st = shaders::VOXEL_NO_STATION;
    std::vector<shaders::vec4> scanners;
    for (const auto& sc : scannerOrigins) {
        const glm::dvec3 l = sc - grid.cloudOrigin;
        scanners.push_back({float(l.x), float(l.y), float(l.z), 0.f});
    }
    if (scanners.empty()) scanners.push_back({0, 0, 0, 0});

    // Whole arrays on the device (a buffer may exceed one binding); each chunk binds windows of them.
    enum { CENT, MASKS, WBASE, NEIGH, SLOT, RAW, VAR, STATION, SCANNERS, NORMALS, OFFSETS, COUNT };
    std::size_t inner = 0, whole = 0; // the CPU reference's neighbourhoods, in its order
    const auto sphere = host::normalOffsets(cfg, rVox, inner, whole);
    std::vector<shaders::ivec4> offsets;
    for (const auto& d : sphere) offsets.push_back({d.x, d.y, d.z, 0});
    const std::uint64_t sizes[COUNT] = {nv * 12,
                                        nb * 64,
                                        nb * 64,
                                        nb * 108,
                                        nv * 4,
                                        nv * 12,
                                        nv * 4,
                                        nv * 4,
                                        scanners.size() * 16,
                                        nv * 12,
                                        offsets.size() * 16};
    const std::uint64_t elem[COUNT] = {12, 64, 64, 108, 4, 12, 4, 4, 16, 12, 16}; // bytes per voxel / brick / entry
    const char* names[COUNT] = {"centroids",         "brick masks", "brick word bases",  "brick neighbours",
                                "voxel brick slots", "raw normals", "surface variation", "voxel stations",
                                "scanners",          "normals",     "sphere offsets"};
    std::vector<Buffer> buf;
    buf.reserve(COUNT);
    for (int i = 0; i < COUNT; ++i) {
        auto made = deviceBuffer(*m_ctx, sizes[i], std::string("normals ") + names[i]);
        if (!made) return made.error();
        buf.push_back(std::move(made).value());
    }
    // A window [first, end) of array i as a binding.
    auto window = [&](int i, std::uint64_t first, std::uint64_t end) {
        return BufferRange(buf[std::size_t(i)], first * elem[i], std::max<std::uint64_t>(end - first, 1) * elem[i]);
    };
    std::vector<float> result(nv * 3);
    Sequence seq(*m_ctx);
    seq.upload(buf[CENT], view(cent))
        .upload(buf[MASKS], view(layout.masks))
        .upload(buf[WBASE], view(layout.wordBase))
        .upload(buf[NEIGH], view(layout.neighbours))
        .upload(buf[SLOT], view(layout.voxelBrickSlot))
        .upload(buf[STATION], view(station))
        .upload(buf[SCANNERS], std::span<const shaders::vec4>(scanners))
        .upload(buf[OFFSETS], std::span<const shaders::ivec4>(offsets));
    const shaders::VoxelNormalsPush base{0,
                                         0,
                                         std::uint32_t(whole),
                                         std::uint32_t(inner),
                                         std::uint32_t(cfg.minNeighbours),
                                         float(cfg.minSpread),
                                         float(0.5 * h),
                                         std::uint32_t(scannerOrigins.size())};
    auto pushFor = [&](const NormalsChunk& c, std::uint32_t firstGroup) {
        auto push = base;
        push.distance_weight = cfg.refinedEdges ? 1.f / float(0.5 * h) : 0.f; // the CPU's, to the bit
        push.fill_undefined = cfg.refinedEdges ? 1u : 0u;
        push.wide_count = std::uint32_t(offsets.size());
        push.voxel_count = c.v1;
        push.first_group = firstGroup;
        push.first_voxel = c.v0;
        push.own_voxel = c.ownVoxel;
        push.own_brick = c.ownBrick;
        push.window_voxel = c.winVoxel;
        push.window_brick = c.winBrick;
        return push;
    };
    // All PCA chunks, then all orient chunks (the orient windows read raw normals that other chunks wrote).
    for (const NormalsChunk& c : *chunks)
        WS_TRY(forEachDispatch(
            *m_ctx, c.v1 - c.v0, m_config.maxGroupsPerDispatch, [&](std::uint32_t first, std::uint32_t groups) {
                seq.dispatch(m_pca,
                             {window(CENT, c.winVoxel, c.winVoxelEnd), window(MASKS, c.winBrick, c.winBrickEnd),
                              window(WBASE, c.winBrick, c.winBrickEnd), window(NEIGH, c.ownBrick, c.b1),
                              window(SLOT, c.ownVoxel, c.v1), window(RAW, c.ownVoxel, c.v1),
                              window(VAR, c.ownVoxel, c.v1), BufferRange(buf[OFFSETS])},
                             pushFor(c, first), groups, "voxel pca");
            }));
    for (const NormalsChunk& c : *chunks)
        WS_TRY(forEachDispatch(
            *m_ctx, c.v1 - c.v0, m_config.maxGroupsPerDispatch, [&](std::uint32_t first, std::uint32_t groups) {
                seq.dispatch(m_orient,
                             {window(CENT, c.winVoxel, c.winVoxelEnd), window(MASKS, c.winBrick, c.winBrickEnd),
                              window(WBASE, c.winBrick, c.winBrickEnd), window(NEIGH, c.ownBrick, c.b1),
                              window(SLOT, c.ownVoxel, c.v1), window(RAW, c.winVoxel, c.winVoxelEnd),
                              window(VAR, c.winVoxel, c.winVoxelEnd), window(STATION, c.ownVoxel, c.v1),
                              BufferRange(buf[SCANNERS]), window(NORMALS, c.ownVoxel, c.v1), BufferRange(buf[OFFSETS])},
                             pushFor(c, first), groups, "voxel orient");
            }));
    seq.download(buf[NORMALS], std::span<float>(result));
    WS_TRY(seq.run());
    m_lastGpuSeconds = seq.gpuSeconds();
    m_lastNormalChunks = chunks->size();
    std::vector<glm::vec3> normals(nv);
    for (std::size_t v = 0; v < nv; ++v) normals[v] = {result[3 * v], result[3 * v + 1], result[3 * v + 2]};
    host::orientByFreeSpace(cfg, grid, pts, normals); // voxels without a scanner: the host's free-space rule
    ctx.progress("normals", 1.0);
    return normals;
}

host::Result<std::vector<std::uint8_t>> VoxelModelKernels::classify(host::Context& ctx, const host::ClassifyConfig& cfg,
                                                                    const std::vector<glm::vec3>& normals) {
    host::ScopedTimer timer(ctx, "classify");
    if (!(cfg.maxSlopeDeg > 0 && cfg.maxSlopeDeg < 90))
        return host::Error::badInput("--max-slope " + std::to_string(cfg.maxSlopeDeg) +
                                     ": it must lie in (0, 90) degrees");
    const std::size_t nv = normals.size();
    std::vector<std::uint8_t> out(nv);
    if (nv == 0) return out;
    const float cosMax = float(std::cos(cfg.maxSlopeDeg * M_PI / 180.0));
    // Chunks of voxels whose normals fit one binding.
    const std::size_t perChunk = std::max<std::size_t>(1, std::size_t(normalsBinding() / 12) / 64 * 64);
    m_lastGpuSeconds = 0;
    for (std::size_t v0 = 0; v0 < nv; v0 += perChunk) {
        const std::size_t cv = std::min(perChunk, nv - v0);
        std::vector<float> flat(cv * 3);
        for (std::size_t v = 0; v < cv; ++v)
            for (int a = 0; a < 3; ++a) flat[3 * v + std::size_t(a)] = normals[v0 + v][a];
        auto bN = deviceBuffer(*m_ctx, cv * 12, "classify normals");
        auto bW = deviceBuffer(*m_ctx, cv * 4, "classify walk flags");
        if (!bN) return bN.error();
        if (!bW) return bW.error();
        std::vector<std::uint32_t> walk(cv);
        Sequence seq(*m_ctx);
        seq.upload(*bN, view(flat));
        WS_TRY(
            forEachDispatch(*m_ctx, cv, m_config.maxGroupsPerDispatch, [&](std::uint32_t first, std::uint32_t groups) {
                const shaders::VoxelClassifyPush push{std::uint32_t(cv), first, cosMax, 0};
                seq.dispatch(m_classify, {BufferRange(*bN), BufferRange(*bW)}, push, groups, "voxel classify");
            }));
        seq.download(*bW, std::span<std::uint32_t>(walk));
        WS_TRY(seq.run());
        m_lastGpuSeconds += seq.gpuSeconds();
        for (std::size_t v = 0; v < cv; ++v) out[v0 + v] = walk[v] ? 1 : 0;
    }
    ctx.progress("classify", 1.0);
    return out;
}

host::Result<std::unique_ptr<VoxelModelKernels>> modelKernelsFor(const Context& ctx, host::Device device,
                                                                 host::Context& log) {
    if (device == host::Device::Cpu) return std::unique_ptr<VoxelModelKernels>();
    if (device == host::Device::Auto && ctx.chosen().type == DeviceType::Cpu) {
        log.info("the Vulkan device is the CPU (" + ctx.chosen().name +
                 "); the model stages use the CPU reference (device gpu runs the Vulkan kernels there)");
        return std::unique_ptr<VoxelModelKernels>();
    }
    auto kernels = VoxelModelKernels::create(ctx);
    if (!kernels && device == host::Device::Auto) {
        log.info("no GPU kernels for the model stages (" + kernels.error().message + "); using the CPU reference");
        return std::unique_ptr<VoxelModelKernels>();
    }
    return kernels;
}

} // namespace gpu
