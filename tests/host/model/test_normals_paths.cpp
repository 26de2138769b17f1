// Stage "normals" as the pipeline runs it (estimateNormals: neighbours found through row bitmasks) against its
// straightforward form (estimateNormalsReference: every offset of the sphere looked up one by one). Both run the same
// arithmetic over the neighbours in the same order, so they must agree bit for bit: any difference means the fast
// path visited another neighbour set or another order. Each cloud exercises a part of it: the two PCA scales and the
// edge repair, the free-space orientation (also on a lattice), the wide fallback sphere, radii from 1 to 8 voxels (8:
// the rows reach the neighbour bricks' far side) and negative voxel coordinates (the room's centre is the cloud's
// origin).
#include "model/model_build.h"

#include "core/context.h"
#include "synthetic_room.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <set>
#include <tuple>

namespace {

struct Comparison {
    size_t voxels = 0, defined = 0, differing = 0;
};

Comparison compareNormals(const host::PointCloud& cloud, double voxel, const host::NormalsConfig& ncfg) {
    Comparison out;
    host::Context ctx;
    host::GridConfig gcfg;
    gcfg.voxelSize = voxel;
    auto grid = host::buildSparseGrid(ctx, gcfg, cloud);
    EXPECT_TRUE(grid.ok()) << grid.error().message;
    if (!grid.ok()) return out;
    auto down = host::downsampleVoxels(ctx, {}, *grid, cloud);
    EXPECT_TRUE(down.ok());
    if (!down.ok()) return out;
    auto ref = host::estimateNormalsReference(ctx, ncfg, *grid, *down, cloud.scannerOrigins);
    EXPECT_TRUE(ref.ok());
    if (!ref.ok()) return out;
    out.voxels = ref->size();
    for (size_t v = 0; v < out.voxels; ++v) out.defined += (*ref)[v] != glm::vec3(0.f);
    // Both forms of steps 1 and 2: eight voxels at a time (AVX2, where the CPU has it) and one at a time.
    for (const bool vector : {true, false}) {
        const bool was = host::normals_detail::setVectorPath(vector);
        auto fast = host::estimateNormals(ctx, ncfg, *grid, *down, cloud.scannerOrigins);
        host::normals_detail::setVectorPath(was);
        EXPECT_TRUE(fast.ok());
        if (!fast.ok()) return out;
        EXPECT_EQ(fast->size(), ref->size());
        size_t differing = 0;
        for (size_t v = 0; v < out.voxels && v < fast->size(); ++v)
            differing += std::memcmp(&(*ref)[v], &(*fast)[v], sizeof(glm::vec3)) != 0;
        std::cout << cloud.source << " at " << voxel << " m, "
                  << (vector && host::normals_detail::vectorPathEnabled() ? "vector" : "scalar")
                  << " steps 1-2: " << out.voxels << " voxels, " << out.defined << " normals, " << differing
                  << " differ\n";
        out.differing += differing;
    }
    return out;
}

void expectSame(const host::PointCloud& cloud, double voxel, const host::NormalsConfig& ncfg) {
    const Comparison c = compareNormals(cloud, voxel, ncfg);
    EXPECT_GT(c.voxels, 1000u);
    EXPECT_GT(double(c.defined), 0.9 * double(c.voxels)) << "most voxels have a normal to compare";
    EXPECT_EQ(c.differing, 0u) << "normals that differ in any bit";
}

} // namespace

TEST(NormalsPaths, RowBitmasksGiveTheReferenceNormalsOnARoomWithAScanner) {
    const auto room = synth::makeRoom(1500);
    host::NormalsConfig cfg;
    expectSame(room.cloud, 0.04, cfg);
    cfg.refinedEdges = false; // one PCA scale, the flattest candidate's plane
    expectSame(room.cloud, 0.04, cfg);
}

TEST(NormalsPaths, RowBitmasksGiveTheReferenceNormalsWithoutAScannerFarFromTheOrigin) {
    const auto room = synth::makeRoom(1000, {1e6, -1e6, 0}, false);
    expectSame(room.cloud, 0.04, {});
}

TEST(NormalsPaths, RowBitmasksGiveTheReferenceNormalsWithoutAScannerInTwoRoomsFarApart) {
    // Two rooms 80 m apart across and 40 m in height: their voxel box holds far more bricks than the scan, so the
    // free-space rays find their bricks through the hash index and step over one empty brick at a time.
    auto cloud = synth::makeRoom(1000, {0, 0, 0}, false).cloud;
    const auto far = synth::makeRoom(1000, {80, -80, 40}, false, 11).cloud;
    for (const glm::vec3& p : far.positions)
        cloud.positions.emplace_back(glm::vec3(glm::dvec3(p) + far.origin - cloud.origin));
    cloud.source = "two rooms";
    expectSame(cloud, 0.04, {});
}

TEST(NormalsPaths, RowBitmasksGiveTheReferenceNormalsWithoutAScannerOnALattice) {
    // The room snapped to the centres of a 5 cm lattice, one point per cell, no scanner (an occupancy map's export)
    // and 5 cm voxels: every voxel is oriented by the free-space rays, an axis-aligned ray's samples fall on voxel
    // faces every other sample (where the voxel is the quotient's, not the product's) and the rays run beside the
    // lattice's floors and walls, where the samples' voxels are computed four at a time.
    const double h = 0.05;
    const auto room = synth::makeRoom(1500, {0, 0, 0}, false).cloud;
    host::PointCloud cloud; // positions only
    cloud.origin = room.origin;
    std::set<std::tuple<int, int, int>> seen;
    for (const glm::vec3& p : room.positions) {
        const glm::dvec3 w = glm::dvec3(p) + room.origin;
        const int x = int(std::floor(w.x / h)), y = int(std::floor(w.y / h)), z = int(std::floor(w.z / h));
        if (!seen.insert({x, y, z}).second) continue;
        const glm::dvec3 c = (glm::dvec3(x, y, z) + 0.5) * h - room.origin;
        cloud.positions.emplace_back(glm::vec3(c));
    }
    cloud.source = "lattice room";
    expectSame(cloud, h, {});
}

TEST(NormalsPaths, RowBitmasksGiveTheReferenceNormalsThroughTheWideSphere) {
    const auto cloud = synth::makeRingFloor();
    expectSame(cloud, 0.05, {});
}

TEST(NormalsPaths, RowBitmasksGiveTheReferenceNormalsAtRadiiFromOneToEightVoxels) {
    const auto room = synth::makeRoom(1500);
    const double h = 0.05;
    for (double rVox : {1.0, 2.5, 4.0, 8.0}) { // 4 voxels: the wide sphere reaches 8, across the neighbour bricks
        host::NormalsConfig cfg;
        cfg.radius = rVox * h;
        cfg.minNeighbours = 4;
        expectSame(room.cloud, h, cfg);
    }
}
