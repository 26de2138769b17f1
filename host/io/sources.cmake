# host/io: scan readers (PLY, PCD, XYZ/PTS/TXT, LAS, E57, PTX) and the merge of scans into one PointCloud; the PLY writer.
target_sources(walkscan_host PRIVATE
    io/ply_writer.cpp
    io/read_util.cpp
    io/ply_reader.cpp
    io/pcd_reader.cpp
    io/xyz_reader.cpp
    io/las_reader.cpp
    io/e57_pages.cpp
    io/e57_reader.cpp
    io/e57_writer.cpp
    io/ptx_reader.cpp
    io/scan_reader.cpp
)
