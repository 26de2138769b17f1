cmake_minimum_required(VERSION 3.22)
project(walkscan VERSION 0.1.0 DESCRIPTION "Scans of buildings to walkable models and digital-human walks" LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)

# Where tests and benchmarks look for the third-party data (never copied into the repository).
set(WALKSCAN_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the shared third-party data")

include(cmake/Warnings.cmake)
include(cmake/Sanitizers.cmake)

find_package(Threads REQUIRED)
find_package(glm REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenVDB REQUIRED COMPONENTS openvdb)
find_package(Vulkan REQUIRED)
find_package(embree 3 REQUIRED)
find_package(GTest REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(pugixml REQUIRED) # the XML section of E57 files

configure_file(cmake/version.h.in ${CMAKE_BINARY_DIR}/generated/walkscan/version.h @ONLY)

enable_testing()

add_subdirectory(host)
add_subdirectory(shaders)
add_subdirectory(gpu)
add_subdirectory(scenes)
if(WALKSCAN_UI)
    add_subdirectory(ui)
endif()
add_subdirectory(tools)
add_subdirectory(tests)

# walkscan_cpu_tests: the test programs, but for those of label gpu or ui and those reading cli.demo's output (which
# needs Vulkan; tests/CMakeLists.txt picks them), and the programs their tests run. The sanitized build
# (tools/ci_checks.sh) builds only these and the fuzzers, not the benchmarks or the Vulkan tests it does not run. A
# test program left out shows in ctest as <program>_NOT_BUILT.
get_property(WALKSCAN_CPU_TESTS GLOBAL PROPERTY WALKSCAN_CPU_TESTS)
add_custom_target(walkscan_cpu_tests)
add_dependencies(walkscan_cpu_tests ${WALKSCAN_CPU_TESTS} walkscan validate_matrix)
