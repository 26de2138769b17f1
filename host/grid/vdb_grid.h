#pragma once
// Internal to host/grid: the OpenVDB side of SparseGrid. Only grid sources include OpenVDB.
#include "grid/sparse_grid.h"

#include <openvdb/openvdb.h>

namespace host {

struct VdbGridHolder {
    openvdb::Int32Grid::Ptr grid;  ///< value = voxel index, background EMPTY_SLOT, index space = walkscan voxel coords
};

/// openvdb::initialize(), once per process.
void ensureOpenVdb();

} // namespace host
