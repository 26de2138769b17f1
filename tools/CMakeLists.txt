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
    walkscan/cmd_validate.cpp
    walkscan/stages.cpp
    walkscan/cmd_run.cpp
    walkscan/cmd_walk.cpp
    walkscan/cmd_batch.cpp
    walkscan/cmd_audit.cpp
    walkscan/cmd_register.cpp
    walkscan/versions.cpp
    walkscan/gpu_report.cpp
    walkscan/large_pages.cpp
)
target_link_libraries(walkscan PRIVATE walkscan::cli walkscan::gpu walkscan::scenes walkscan::host walkscan::warnings
    OpenVDB::openvdb embree)

# Benchmarks: programs in build/bin (never timed assertions in tests), each comparing against a baseline run in the
# same invocation. Some build synthetic buildings from the tests' geometry helpers.
function(walkscan_add_bench name)
    cmake_parse_arguments(B "" "" "LIBS" ${ARGN})
    add_executable(${name} ${name}.cpp)
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
    target_link_libraries(${name} PRIVATE ${B_LIBS} walkscan::warnings)
endfunction()

walkscan_add_bench(bench_gpu LIBS walkscan::cli walkscan::gpu)
walkscan_add_bench(bench_scene LIBS walkscan::scenes walkscan::host)
walkscan_add_bench(bench_model LIBS walkscan::cli walkscan::gpu walkscan::host walkscan::scenes)
walkscan_add_bench(bench_graph LIBS walkscan::host)
walkscan_add_bench(bench_gait LIBS walkscan::host)
walkscan_add_bench(bench_route LIBS walkscan::host)
walkscan_add_bench(bench_e57 LIBS walkscan::host)
walkscan_add_bench(bench_walk LIBS walkscan::scenes walkscan::host)
target_sources(bench_walk PRIVATE bench_walk_dhms.cpp)
walkscan_add_bench(bench_register LIBS walkscan::scenes walkscan::host)
# The acceptance matrix of the flat-ground validation over every clip of the data folder (issue 18).
walkscan_add_bench(validate_matrix LIBS walkscan::host)

# The PCL baseline of bench_model (tools/bench_model_compare builds and runs it): only where PCL 1.13 is installed,
# and not part of `all`, so PCL's heavy headers never slow the main build. Found through pkg-config, not
# find_package(PCL): PCLConfig.cmake pulls in VTK, whose FindTBB redefines the TBB targets this project already has.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
    pkg_check_modules(PCL QUIET IMPORTED_TARGET pcl_common>=1.13 pcl_kdtree pcl_search pcl_filters pcl_features
        pcl_segmentation)
endif()
if(PCL_FOUND)
    add_executable(bench_model_pcl EXCLUDE_FROM_ALL bench_model_pcl.cpp)
    find_package(OpenMP QUIET)
    target_link_libraries(bench_model_pcl PRIVATE PkgConfig::PCL $<$<BOOL:${OpenMP_CXX_FOUND}>:OpenMP::OpenMP_CXX>)
endif()
# The PCL baseline of the registration (FPFH, RANSAC, GICP; docs/design/register.md), the same way.
if(PkgConfig_FOUND)
    pkg_check_modules(PCL_REG QUIET IMPORTED_TARGET pcl_common>=1.13 pcl_io pcl_registration pcl_features
        pcl_filters pcl_kdtree pcl_search)
endif()
if(PCL_REG_FOUND)
    add_executable(bench_register_pcl EXCLUDE_FROM_ALL bench_register_pcl.cpp)
    find_package(OpenMP QUIET)
    target_link_libraries(bench_register_pcl PRIVATE PkgConfig::PCL_REG
        $<$<BOOL:${OpenMP_CXX_FOUND}>:OpenMP::OpenMP_CXX>)
endif()
