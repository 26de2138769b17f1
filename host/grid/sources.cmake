# host/grid: the sparse voxel grid (OpenVDB on the host, a brick table of its 8³ leaves) and its .vdb file.
target_sources(walkscan_host PRIVATE
    grid/sparse_grid.cpp
    grid/point_spacing.cpp
    grid/vdb_io.cpp
)
