# tools/: the walkscan CLI (thin subcommands over the libraries) and the benchmarks.
add_library(walkscan_cli STATIC walkscan/cli.cpp)
add_library(walkscan::cli ALIAS walkscan_cli)
target_include_directories(walkscan_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/walkscan)
target_link_libraries(walkscan_cli PUBLIC walkscan::host PRIVATE walkscan::warnings)

add_executable(walkscan
    walkscan/main.cpp
    walkscan/cmd_info.cpp
    walkscan/cmd_demo.cpp
    walkscan/cmd_subjects.cpp
    walkscan/versions.cpp
)
target_link_libraries(walkscan PRIVATE walkscan::cli walkscan::host walkscan::warnings OpenVDB::openvdb Vulkan::Headers embree)

# Benchmarks (programs, never timed tests): build/bin/bench_<name>.
add_executable(bench_gait bench_gait.cpp)
target_link_libraries(bench_gait PRIVATE walkscan::host walkscan::warnings)
