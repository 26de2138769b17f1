// bench_grid_layout: the two GPU layouts of the sparse grid measured on the same PCA normal kernel.
//   build/bin/bench_grid_layout [--points N] [--voxel M] [--reps R]
// "bricks": host::BrickLayout (leaf masks, per-word voxel bases, 27 neighbour bricks per brick found on the host);
// "nanovdb": the same OpenVDB grid converted to NanoVDB and read through PNanoVDB's read accessor, one tree lookup
// per neighbour voxel. Both kernels visit the same sphere of offsets and must produce the same normals (up to sign and
// rounding: it counts those more than 2.6° apart). Prints the median GPU time (timestamps) of R runs after one
// warm-up, the ratio, and the layouts' sizes.
#include "bench_clouds.h"
#include "cli.h"

#include "gpu/context.h"
#include "gpu/resources.h"
#include "gpu/sequence.h"
#include "gpu/split.h"
#include "shaders/shared/voxel_model.h"

#include "core/context.h"
#include "grid/vdb_grid.h"
#include "model/model_build.h"

#include <glm/geometric.hpp>
#include <nanovdb/util/OpenToNanoVDB.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

int main(int argc, char** argv) {
    static const cli::CommandSpec SPEC{"bench_grid_layout",
                                       "[--points N] [--voxel M] [--reps R]",
                                       "PCA normals on the GPU through the leaf-brick table vs through NanoVDB.",
                                       "",
                                       {{"points", "N", "points of the generated building (default 1000000)"},
                                        {"voxel", "M", "voxel size in metres (default 0.05)"},
                                        {"reps", "R", "timed runs after one warm-up (default 3)"}},
                                       0,
                                       0};
    std::vector<std::string> args(argv + 1, argv + argc);
    int code = cli::EXIT_OK;
    auto parsed = cli::parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    auto points = parsed->number("points", 1e6);
    auto voxel = parsed->number("voxel", 0.05);
    auto reps = parsed->number("reps", 3);
    for (auto* r : {&points, &voxel, &reps})
        if (!r->ok()) return cli::fail("bench_grid_layout", r->error());

    // The grid and the centroids on the host.
    const auto cloud = bench::generateBuilding(size_t(*points));
    host::Context hc;
    host::GridConfig gc;
    gc.voxelSize = *voxel;
    auto grid = host::buildSparseGrid(hc, gc, cloud);
    if (!grid) return cli::fail("bench_grid_layout", grid.error());
    auto down = host::downsampleVoxels(hc, {}, *grid, cloud);
    if (!down) return cli::fail("bench_grid_layout", down.error());
    const size_t nv = grid->voxelCount();
    const auto layout = host::makeBrickLayout(*grid);
    nanovdb::GridHandle<nanovdb::HostBuffer> nano;
    try {
        nano = nanovdb::openToNanoVDB(*grid->vdb->grid);
    } catch (const std::exception& e) {
        return cli::fail("bench_grid_layout", host::Error::runtime(std::string("NanoVDB: ") + e.what()));
    }
    std::vector<float> cent(nv * 3);
    std::vector<int32_t> coords(nv * 3);
    for (size_t v = 0; v < nv; ++v)
        for (int a = 0; a < 3; ++a) {
            cent[3 * v + size_t(a)] = down->centroids[v][a];
            coords[3 * v + size_t(a)] = grid->voxels[v][a];
        }
    std::vector<uint32_t> nanoWords((nano.size() + 3) / 4, 0);
    std::memcpy(nanoWords.data(), nano.data(), nano.size());
    std::vector<shaders::ivec4> offsets;
    for (const auto& d : host::sphereOffsets(3.0)) offsets.push_back({d.x, d.y, d.z, 0});

    auto vk = gpu::Context::create();
    if (!vk) return cli::fail("bench_grid_layout", vk.error());
    const gpu::Context& ctx = **vk;
    const uint32_t wg = shaders::VOXEL_WORKGROUP;
    auto brickPca = gpu::ComputePipeline::create(ctx, {"voxel_pca", 8, sizeof(shaders::VoxelNormalsPush), {wg}});
    auto nanoPca = gpu::ComputePipeline::create(ctx, {"voxel_pca_nanovdb", 8, sizeof(shaders::VoxelNormalsPush), {wg}});
    if (!brickPca) return cli::fail("bench_grid_layout", brickPca.error());
    if (!nanoPca) return cli::fail("bench_grid_layout", nanoPca.error());

    auto make = [&](uint64_t bytes, const char* name) {
        return gpu::Buffer::create(ctx, std::max<uint64_t>(bytes, 16), gpu::MemoryUse::DeviceLocal, name);
    };
    auto bCent = make(nv * 12, "centroids"), bMasks = make(layout.masks.size() * 4, "masks"),
         bBase = make(layout.wordBase.size() * 4, "word bases"), bNb = make(layout.neighbours.size() * 4, "neighbours"),
         bSlot = make(nv * 4, "brick slots"), bNano = make(nanoWords.size() * 4, "nanovdb"),
         bCoords = make(nv * 12, "coords"), bRaw = make(nv * 12, "raw"), bVar = make(nv * 4, "variation"),
         bOff = make(offsets.size() * 16, "offsets");
    for (auto* b : {&bCent, &bMasks, &bBase, &bNb, &bSlot, &bNano, &bCoords, &bRaw, &bVar, &bOff})
        if (!b->ok()) return cli::fail("bench_grid_layout", b->error());
    {
        gpu::Sequence seq(ctx);
        seq.upload(*bCent, std::span<const float>(cent))
            .upload(*bMasks, std::span<const uint32_t>(layout.masks))
            .upload(*bBase, std::span<const uint32_t>(layout.wordBase))
            .upload(*bNb, std::span<const int32_t>(layout.neighbours))
            .upload(*bSlot, std::span<const uint32_t>(layout.voxelBrickSlot))
            .upload(*bNano, std::span<const uint32_t>(nanoWords))
            .upload(*bCoords, std::span<const int32_t>(coords))
            .upload(*bOff, std::span<const shaders::ivec4>(offsets));
        if (auto s = seq.run(); !s) return cli::fail("bench_grid_layout", s.error());
    }
    shaders::VoxelNormalsPush base{}; // one chunk: every window starts at 0; one PCA scale (inner = whole sphere)
    base.voxel_count = uint32_t(nv);
    base.offset_count = base.inner_count = uint32_t(offsets.size());
    base.min_neighbours = 4;
    base.min_spread = 0.05f;
    base.tau = float(0.5 * *voxel);
    auto groups = gpu::splitDispatch(ctx.limits(), (nv + wg - 1) / wg);
    if (!groups) return cli::fail("bench_grid_layout", groups.error());

    auto timeKernel = [&](const gpu::ComputePipeline& p, bool isNano, std::vector<float>& raw) -> double {
        std::vector<double> t;
        for (int rep = 0; rep <= int(*reps); ++rep) {
            gpu::Sequence seq(ctx);
            for (const auto& g : *groups) {
                auto push = base;
                push.first_group = uint32_t(g.first);
                if (isNano)
                    seq.dispatch(p,
                                 {gpu::BufferRange(*bCent), gpu::BufferRange(*bNano), gpu::BufferRange(*bCoords),
                                  gpu::BufferRange(*bMasks), gpu::BufferRange(*bSlot), gpu::BufferRange(*bRaw),
                                  gpu::BufferRange(*bVar), gpu::BufferRange(*bOff)},
                                 push, uint32_t(g.count), "pca nanovdb");
                else
                    seq.dispatch(p,
                                 {gpu::BufferRange(*bCent), gpu::BufferRange(*bMasks), gpu::BufferRange(*bBase),
                                  gpu::BufferRange(*bNb), gpu::BufferRange(*bSlot), gpu::BufferRange(*bRaw),
                                  gpu::BufferRange(*bVar), gpu::BufferRange(*bOff)},
                                 push, uint32_t(g.count), "pca bricks");
            }
            seq.download(*bRaw, std::span<float>(raw));
            if (auto s = seq.run(); !s) {
                std::fprintf(stderr, "%s\n", s.error().message.c_str());
                return -1;
            }
            if (rep > 0) t.push_back(seq.gpuSeconds());
        }
        std::sort(t.begin(), t.end());
        return t[t.size() / 2];
    };
    std::vector<float> rawBricks(nv * 3), rawNano(nv * 3);
    const double tb = timeKernel(*brickPca, false, rawBricks);
    const double tn = timeKernel(*nanoPca, true, rawNano);
    // Normals agree up to sign (an eigenvector's is arbitrary; the brick kernel aligns its fits' signs, the NanoVDB
    // variant writes the eigenvector as it comes) and up to float rounding.
    size_t differ = 0, oneSided = 0, defined = 0;
    for (size_t v = 0; v < nv; ++v) {
        const glm::vec3 a(rawBricks[3 * v], rawBricks[3 * v + 1], rawBricks[3 * v + 2]),
            b(rawNano[3 * v], rawNano[3 * v + 1], rawNano[3 * v + 2]);
        const bool da = glm::dot(a, a) > 0.5f, db = glm::dot(b, b) > 0.5f;
        if (da != db) ++oneSided;
        if (!da || !db) continue;
        ++defined;
        differ += std::abs(glm::dot(glm::normalize(a), glm::normalize(b))) < 0.999f;
    }
    std::printf("bench_grid_layout: %zu points, %zu voxels (%.3f m), %zu bricks, device %s\n", cloud.size(), nv, *voxel,
                grid->bricks.origins.size(), ctx.chosen().name.c_str());
    std::printf("  layout    pca GPU s (median of %d)   bytes on the device\n", int(*reps));
    std::printf("  bricks    %10.4f               %zu (masks, word bases, neighbours) + %zu (voxel brick slots)\n", tb,
                (layout.masks.size() + layout.wordBase.size() + layout.neighbours.size()) * 4, nv * 4);
    std::printf("  nanovdb   %10.4f               %zu (NanoVDB int32 grid) + %zu (voxel coordinates)\n", tn,
                size_t(nano.size()), nv * 12);
    std::printf("  nanovdb / bricks: %.2f; normals: %zu of %zu defined on both differ by more than 2.6 deg "
                "(|dot| < 0.999), %zu defined on one only\n",
                tb > 0 ? tn / tb : 0.0, differ, defined, oneSided);
    return 0;
}
