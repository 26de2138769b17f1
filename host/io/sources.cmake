target_sources(walkscan_host PRIVATE
    io/ply_writer.cpp
)
