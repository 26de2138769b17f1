# walkscan::scenes — scene descriptions, procedural buildings, the simulated laser scanner, presets, ground truth,
# and OBJ mesh scenes. Depends on walkscan::host and Embree 3.
add_library(walkscan_scenes STATIC
    build_scene.cpp
    lattice.cpp
    mesh_builder.cpp
    mesh_scene.cpp
    obj_reader.cpp
    presets.cpp
    scanner.cpp
    scene_io.cpp
    scene_json.cpp
    truth.cpp
    truth_json.cpp
)
add_library(walkscan::scenes ALIAS walkscan_scenes)
target_include_directories(walkscan_scenes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(walkscan_scenes PUBLIC walkscan::host PRIVATE embree TBB::tbb walkscan::warnings)
