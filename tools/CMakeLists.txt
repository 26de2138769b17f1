# tools/: the walkscan CLI (thin subcommands over the libraries) and the benchmarks.
add_library(walkscan_cli STATIC walkscan/cli.cpp)
add_library(walkscan::cli ALIAS walkscan_cli)
target_include_directories(walkscan_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/walkscan)
target_link_libraries(walkscan_cli PUBLIC walkscan::host PRIVATE walkscan::warnings)

add_executable(walkscan
    walkscan/main.cpp
    walkscan/cmd_info.cpp
    walkscan/cmd_demo.cpp
    walkscan/versions.cpp
    walkscan/gpu_report.cpp
)
target_link_libraries(walkscan PRIVATE walkscan::cli walkscan::gpu walkscan::host walkscan::warnings OpenVDB::openvdb embree)

# Benchmarks: programs in build/bin, each comparing against a baseline run in the same invocation.
add_executable(bench_gpu bench_gpu.cpp)
target_link_libraries(bench_gpu PRIVATE walkscan::cli walkscan::gpu walkscan::warnings)
