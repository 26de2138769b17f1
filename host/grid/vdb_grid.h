#pragma once
// Internal to host/grid: the OpenVDB side of SparseGrid (its .vdb file). Only grid sources include OpenVDB.
#include "grid/sparse_grid.h"

#include <openvdb/openvdb.h>

namespace host {

/// openvdb::initialize(), once per process.
void ensureOpenVdb();

} // namespace host
