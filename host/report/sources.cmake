target_sources(walkscan_host PRIVATE
    report/image.cpp
    report/canvas.cpp
    report/views.cpp
    report/report_html.cpp
)
find_package(ZLIB REQUIRED)
target_link_libraries(walkscan_host PRIVATE ZLIB::ZLIB)
