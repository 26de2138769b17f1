# libFuzzer harnesses, one per reader (WALKSCAN_FUZZ=ON with clang; tools/ci_checks.sh builds and runs them), and
# fuzz_seeds, which writes tiny seed inputs with walkscan's own writers. Programs land in <build>/fuzz/.
set(WALKSCAN_FUZZERS fuzz_ply fuzz_pcd fuzz_las fuzz_xyz fuzz_e57 fuzz_ptx fuzz_bvh fuzz_c3d fuzz_scene_json fuzz_model_folder)
foreach(name IN LISTS WALKSCAN_FUZZERS)
    add_executable(${name} ${name}.cpp)
    target_link_libraries(${name} PRIVATE walkscan::host walkscan::warnings)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
target_link_libraries(fuzz_scene_json PRIVATE walkscan::scenes)

add_executable(fuzz_seeds fuzz_seeds.cpp)
target_include_directories(fuzz_seeds PRIVATE ${CMAKE_SOURCE_DIR}/tests/host/io)
target_link_libraries(fuzz_seeds PRIVATE walkscan::host walkscan::warnings)
set_target_properties(fuzz_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)

add_custom_target(fuzzers DEPENDS ${WALKSCAN_FUZZERS} fuzz_seeds)
