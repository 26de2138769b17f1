// The grid as a .vdb file (openvdb::io::File): catches OpenVDB's exceptions and turns them into errors.
#include "grid/vdb_grid.h"

#include <openvdb/tools/Prune.h>
#include <tbb/parallel_for.h>

#include <memory>

namespace host {

Status writeGridVdb(const SparseGrid& g, const std::vector<int32_t>& pointOfVoxel, const std::filesystem::path& path) {
    if (pointOfVoxel.size() != g.voxels.size()) return Error::runtime("writeGridVdb: one value per voxel expected");
    try {
        ensureOpenVdb();
        // The tree leaf by leaf from the bricks (a brick is an OpenVDB leaf, slot = leaf offset), the leaves filled in
        // parallel and added in brick order: no per-voxel tree insertions and no copy of a voxel-index tree.
        using Leaf = openvdb::Int32Tree::LeafNodeType;
        static_assert(Leaf::DIM == BRICK_DIM, "bricks are OpenVDB leaf nodes");
        const BrickTable& bt = g.bricks;
        std::vector<std::unique_ptr<Leaf>> leaves(bt.origins.size());
        tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size(), 64), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t b = r.begin(); b < r.end(); ++b) {
                const glm::ivec3 o = bt.origins[b];
                auto leaf = std::make_unique<Leaf>(openvdb::Coord(o.x, o.y, o.z), EMPTY_SLOT, false);
                const int32_t* s = bt.brickSlots(int32_t(b));
                for (int k = 0; k < BRICK_VOXELS; ++k)
                    if (s[k] != EMPTY_SLOT) leaf->setValueOn(openvdb::Index(k), pointOfVoxel[size_t(s[k])]);
                leaves[b] = std::move(leaf);
            }
        });
        auto index = openvdb::Int32Grid::create(EMPTY_SLOT);
        for (auto& leaf : leaves) index->tree().addLeaf(leaf.release()); // the tree owns it from here
        // Index space = walkscan voxel coordinates; OpenVDB puts voxel centres at integer coordinates, ours at +½.
        const double h = g.voxelSize;
        auto xf = openvdb::math::Transform::createLinearTransform(h);
        const glm::dvec3 t = g.gridOrigin - g.cloudOrigin + glm::dvec3(0.5 * h);
        xf->postTranslate(openvdb::Vec3d(t.x, t.y, t.z));
        index->setTransform(xf);
        index->setName("voxel_index");
        index->setGridClass(openvdb::GRID_UNKNOWN);
        auto densityTree = std::make_shared<openvdb::FloatTree>(index->tree(), 0.f, 1.f, openvdb::TopologyCopy());
        auto density = openvdb::FloatGrid::create(densityTree);
        density->setTransform(index->transform().copy());
        density->setName("density");
        density->setGridClass(openvdb::GRID_FOG_VOLUME);
        for (auto* grid :
             {static_cast<openvdb::GridBase*>(index.get()), static_cast<openvdb::GridBase*>(density.get())}) {
            grid->insertMeta("walkscan_origin",
                             openvdb::Vec3DMetadata(openvdb::Vec3d(g.cloudOrigin.x, g.cloudOrigin.y, g.cloudOrigin.z)));
            grid->insertMeta("walkscan_grid_origin",
                             openvdb::Vec3DMetadata(openvdb::Vec3d(g.gridOrigin.x, g.gridOrigin.y, g.gridOrigin.z)));
            grid->insertMeta("walkscan_voxel_size", openvdb::DoubleMetadata(g.voxelSize));
            grid->setSaveFloatAsHalf(false);
        }
        openvdb::GridPtrVec grids{index, density};
        openvdb::io::File file(path.string());
        file.write(grids);
        file.close();
    } catch (const std::exception& e) {
        return Error::runtime(path.string() + ": cannot write the grid: " + e.what());
    }
    return Ok{};
}

Result<VdbVoxels> readGridVdb(const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return Error::badInput(path.string() + ": no such file");
    try {
        ensureOpenVdb();
        openvdb::io::File file(path.string());
        file.open();
        auto base = file.readGrid("voxel_index");
        file.close();
        auto grid = openvdb::gridPtrCast<openvdb::Int32Grid>(base);
        if (!grid) return Error::badInput(path.string() + ": grid 'voxel_index' is not an int32 grid");
        VdbVoxels out;
        auto vs = grid->metaValue<double>("walkscan_voxel_size");
        auto go = grid->metaValue<openvdb::Vec3d>("walkscan_grid_origin");
        out.voxelSize = vs;
        out.gridOrigin = {go.x(), go.y(), go.z()};
        for (auto v = grid->cbeginValueOn(); v; ++v) {
            if (!v.isVoxelValue()) return Error::badInput(path.string() + ": 'voxel_index' holds tiles, not voxels");
            const auto c = v.getCoord();
            out.coords.emplace_back(c.x(), c.y(), c.z());
            out.values.push_back(*v);
        }
        return out;
    } catch (const std::exception& e) {
        return Error::badInput(path.string() + ": cannot read the grid: " + e.what());
    }
}

} // namespace host
