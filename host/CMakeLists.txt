# walkscan::host — the CPU pipeline: readers and writers, grid, surfaces, navigation graph, routes, digital human, gait.
# No Vulkan, no ImGui. Each room lists its own sources in <room>/sources.cmake.
add_library(walkscan_host STATIC)
add_library(walkscan::host ALIAS walkscan_host)

include(core/sources.cmake)
include(io/sources.cmake)
include(grid/sources.cmake)
include(model/sources.cmake)
include(route/sources.cmake)
include(report/sources.cmake)
include(dhm/sources.cmake)
include(gait/sources.cmake)
include(navgraph/sources.cmake)
include(walk/sources.cmake)
include(pipeline/sources.cmake)
include(audit/sources.cmake)
include(register/sources.cmake)

target_include_directories(walkscan_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
# The repository root, privately, for the constants the CPU reference shares with the kernels
# ("shaders/shared/voxel_model.h": plain C++ constants, no Vulkan).
target_include_directories(walkscan_host PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(walkscan_host
    PUBLIC glm::glm nlohmann_json::nlohmann_json Threads::Threads TBB::tbb
    PRIVATE OpenVDB::openvdb pugixml::pugixml
    PRIVATE walkscan::warnings)
