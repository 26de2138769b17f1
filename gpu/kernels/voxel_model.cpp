#include "gpu/kernels/voxel_model.h"

#include "gpu/sequence.h"
#include "gpu/split.h"
#include "shaders/shared/voxel_model.h"

#include "core/context.h"

#include <algorithm>
#include <cmath>
#include <span>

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
        std::vector<float> pos(np * 3);
        std::vector<std::uint32_t> st(np, shaders::VOXEL_NO_STATION);
        for (std::size_t k = 0; k < np; ++k) {
            const std::uint32_t i = grid.pointOrder[p0 + k];
            for (int a = 0; a < 3; ++a) pos[3 * k + std::size_t(a)] = cloud.positions[i][a];
            if (haveStations) st[k] = cloud.station[i];
        }
        std::vector<std::uint32_t> start(cv + 1);
        for (std::size_t v = 0; v <= cv; ++v) start[v] = grid.voxelStart[v0 + v] - p0;
        std::vector<std::int32_t> coords(cv * 3);
        for (std::size_t v = 0; v < cv; ++v)
            for (int a = 0; a < 3; ++a) coords[3 * v + std::size_t(a)] = grid.voxels[v0 + v][a];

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
    const auto layout = host::makeBrickLayout(grid);
    const std::size_t nb = grid.bricks.origins.size();
    const std::uint64_t limit = maxBinding();
    if (std::uint64_t(nv) * 12 > limit || std::uint64_t(nb) * 27 * 4 > limit)
        return host::Error::runtime("normals on the GPU: " + std::to_string(nv) +
                                    " voxels exceed one storage-buffer binding (" + std::to_string(limit) +
                                    " bytes); use --device cpu or a larger --voxel");
    std::vector<float> cent(nv * 3);
    for (std::size_t v = 0; v < nv; ++v)
        for (int a = 0; a < 3; ++a) cent[3 * v + std::size_t(a)] = pts.centroids[v][a];
    std::vector<std::uint32_t> station(pts.station.begin(), pts.station.end());
    for (auto& s : station)
        if (s == host::NO_STATION) s = shaders::VOXEL_NO_STATION;
    std::vector<shaders::vec4> scanners;
    for (const auto& s : scannerOrigins) {
        const glm::dvec3 l = s - grid.cloudOrigin;
        scanners.push_back({float(l.x), float(l.y), float(l.z), 0.f});
    }
    if (scanners.empty()) scanners.push_back({0, 0, 0, 0});

    Buffer* b[10] = {};
    std::vector<Buffer> owned;
    owned.reserve(10);
    const std::uint64_t sizes[10] = {
        nv * 12, nb * 64, nb * 64, nb * 108, nv * 4, nv * 12, nv * 4, nv * 4, scanners.size() * 16, nv * 12};
    const char* names[10] = {"centroids",         "brick masks", "brick word bases",  "brick neighbours",
                             "voxel brick slots", "raw normals", "surface variation", "voxel stations",
                             "scanners",          "normals"};
    for (int i = 0; i < 10; ++i) {
        auto buf = deviceBuffer(*m_ctx, sizes[i], std::string("normals ") + names[i]);
        if (!buf) return buf.error();
        owned.push_back(std::move(buf).value());
        b[i] = &owned.back();
    }
    std::vector<float> result(nv * 3);
    Sequence seq(*m_ctx);
    seq.upload(*b[0], view(cent))
        .upload(*b[1], view(layout.masks))
        .upload(*b[2], view(layout.wordBase))
        .upload(*b[3], view(layout.neighbours))
        .upload(*b[4], view(layout.voxelBrickSlot))
        .upload(*b[7], view(station))
        .upload(*b[8], std::span<const shaders::vec4>(scanners));
    const auto sphere = host::sphereOffsets(rVox); // the CPU reference's neighbourhood, in its order
    std::vector<shaders::ivec4> offsets;
    for (const auto& d : sphere) offsets.push_back({d.x, d.y, d.z, 0});
    auto bOff = deviceBuffer(*m_ctx, offsets.size() * 16, "normals sphere offsets");
    if (!bOff) return bOff.error();
    seq.upload(*bOff, std::span<const shaders::ivec4>(offsets));
    const shaders::VoxelNormalsPush base{std::uint32_t(nv),
                                         0,
                                         std::uint32_t(offsets.size()),
                                         int(std::floor(rVox + 1e-9)),
                                         std::uint32_t(cfg.minNeighbours),
                                         float(cfg.minSpread),
                                         float(0.5 * h),
                                         std::uint32_t(scannerOrigins.size())};
    WS_TRY(forEachDispatch(*m_ctx, nv, m_config.maxGroupsPerDispatch, [&](std::uint32_t first, std::uint32_t groups) {
        auto push = base;
        push.first_group = first;
        seq.dispatch(m_pca,
                     {BufferRange(*b[0]), BufferRange(*b[1]), BufferRange(*b[2]), BufferRange(*b[3]),
                      BufferRange(*b[4]), BufferRange(*b[5]), BufferRange(*b[6]), BufferRange(*bOff)},
                     push, groups, "voxel pca");
    }));
    WS_TRY(forEachDispatch(*m_ctx, nv, m_config.maxGroupsPerDispatch, [&](std::uint32_t first, std::uint32_t groups) {
        auto push = base;
        push.first_group = first;
        seq.dispatch(m_orient,
                     {BufferRange(*b[0]), BufferRange(*b[1]), BufferRange(*b[2]), BufferRange(*b[3]),
                      BufferRange(*b[4]), BufferRange(*b[5]), BufferRange(*b[6]), BufferRange(*b[7]),
                      BufferRange(*b[8]), BufferRange(*b[9]), BufferRange(*bOff)},
                     push, groups, "voxel orient");
    }));
    seq.download(*b[9], std::span<float>(result));
    WS_TRY(seq.run());
    m_lastGpuSeconds = seq.gpuSeconds();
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
    if (std::uint64_t(nv) * 12 > maxBinding())
        return host::Error::runtime("classify on the GPU: too many voxels for one storage-buffer binding");
    std::vector<float> flat(nv * 3);
    for (std::size_t v = 0; v < nv; ++v)
        for (int a = 0; a < 3; ++a) flat[3 * v + std::size_t(a)] = normals[v][a];
    auto bN = deviceBuffer(*m_ctx, nv * 12, "classify normals");
    auto bW = deviceBuffer(*m_ctx, nv * 4, "classify walk flags");
    if (!bN) return bN.error();
    if (!bW) return bW.error();
    std::vector<std::uint32_t> walk(nv);
    Sequence seq(*m_ctx);
    seq.upload(*bN, view(flat));
    const float cosMax = float(std::cos(cfg.maxSlopeDeg * M_PI / 180.0));
    WS_TRY(forEachDispatch(*m_ctx, nv, m_config.maxGroupsPerDispatch, [&](std::uint32_t first, std::uint32_t groups) {
        const shaders::VoxelClassifyPush push{std::uint32_t(nv), first, cosMax, 0};
        seq.dispatch(m_classify, {BufferRange(*bN), BufferRange(*bW)}, push, groups, "voxel classify");
    }));
    seq.download(*bW, std::span<std::uint32_t>(walk));
    WS_TRY(seq.run());
    m_lastGpuSeconds = seq.gpuSeconds();
    for (std::size_t v = 0; v < nv; ++v) out[v] = walk[v] ? 1 : 0;
    ctx.progress("classify", 1.0);
    return out;
}

} // namespace gpu
