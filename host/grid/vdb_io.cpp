// The grid as a .vdb file (openvdb::io::File): catches OpenVDB's exceptions and turns them into errors.
#include "grid/vdb_grid.h"

#include <openvdb/tools/Prune.h>

namespace host {

Status writeGridVdb(const SparseGrid& g, const std::vector<int32_t>& pointOfVoxel, const std::filesystem::path& path) {
    if (!g.vdb || !g.vdb->grid) return Error::runtime("writeGridVdb: the grid has no OpenVDB tree");
    if (pointOfVoxel.size() != g.voxels.size()) return Error::runtime("writeGridVdb: one value per voxel expected");
    try {
        ensureOpenVdb();
        auto index = g.vdb->grid->deepCopy();
        for (auto leaf = index->tree().beginLeaf(); leaf; ++leaf)
            for (auto v = leaf->beginValueOn(); v; ++v) v.setValue(pointOfVoxel[size_t(*v)]);
        index->setName("voxel_index");
        index->setGridClass(openvdb::GRID_UNKNOWN);
        auto densityTree = std::make_shared<openvdb::FloatTree>(index->tree(), 0.f, 1.f, openvdb::TopologyCopy());
        auto density = openvdb::FloatGrid::create(densityTree);
        density->setTransform(index->transform().copy());
        density->setName("density");
        density->setGridClass(openvdb::GRID_FOG_VOLUME);
        for (auto* grid : {static_cast<openvdb::GridBase*>(index.get()), static_cast<openvdb::GridBase*>(density.get())}) {
            grid->insertMeta("walkscan_origin", openvdb::Vec3DMetadata(openvdb::Vec3d(g.cloudOrigin.x, g.cloudOrigin.y, g.cloudOrigin.z)));
            grid->insertMeta("walkscan_grid_origin", openvdb::Vec3DMetadata(openvdb::Vec3d(g.gridOrigin.x, g.gridOrigin.y, g.gridOrigin.z)));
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
