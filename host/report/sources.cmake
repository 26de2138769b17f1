target_sources(walkscan_host PRIVATE
    report/image.cpp
    report/canvas.cpp
)
find_package(ZLIB REQUIRED)
target_link_libraries(walkscan_host PRIVATE ZLIB::ZLIB)
