# tools/: the walkscan CLI (thin subcommands over the libraries) and the benchmarks.
add_library(walkscan_cli STATIC walkscan/cli.cpp)
add_library(walkscan::cli ALIAS walkscan_cli)
target_include_directories(walkscan_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/walkscan)
target_link_libraries(walkscan_cli PUBLIC walkscan::host PRIVATE walkscan::warnings)

add_executable(walkscan
    walkscan/main.cpp
    walkscan/cmd_info.cpp
    walkscan/cmd_demo.cpp
    walkscan/cmd_scene.cpp
    walkscan/cmd_subjects.cpp
    walkscan/cmd_model.cpp
    walkscan/cmd_graph.cpp
    walkscan/cmd_route.cpp
    walkscan/versions.cpp
    walkscan/gpu_report.cpp
)
target_link_libraries(walkscan PRIVATE walkscan::cli walkscan::gpu walkscan::host walkscan::warnings OpenVDB::openvdb embree)

# Benchmarks: programs in build/bin, each comparing against a baseline run in the same invocation.
add_executable(bench_gpu bench_gpu.cpp)
target_link_libraries(bench_gpu PRIVATE walkscan::cli walkscan::gpu walkscan::warnings)
target_link_libraries(walkscan PRIVATE walkscan::cli walkscan::scenes walkscan::host walkscan::warnings OpenVDB::openvdb Vulkan::Headers embree)
# Benchmarks (programs, never timed tests).
add_executable(bench_scene bench_scene.cpp)
target_link_libraries(bench_scene PRIVATE walkscan::scenes walkscan::host walkscan::warnings)
add_executable(bench_model bench_model.cpp)
target_link_libraries(bench_model PRIVATE walkscan::cli walkscan::host walkscan::warnings)
target_link_libraries(walkscan PRIVATE walkscan::cli walkscan::host walkscan::warnings OpenVDB::openvdb Vulkan::Headers embree)
# Benchmarks (never timed assertions in tests). bench_graph builds its synthetic office from the tests' geometry helper.
add_executable(bench_graph bench_graph.cpp)
target_include_directories(bench_graph PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
target_link_libraries(bench_graph PRIVATE walkscan::host walkscan::warnings)
