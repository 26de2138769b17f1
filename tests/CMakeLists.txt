# Tests mirror the modules. Labels: gpu (lavapipe, validation layer on), data (reads ../shared/data, skips visibly
# when absent), ui (headless window and browser tests).
include(GoogleTest)

# The lavapipe ICD and the Khronos validation layer, pinned for every test that touches Vulkan.
set(WALKSCAN_TEST_VK_ENV
    "VK_DRIVER_FILES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json"
    "VK_ICD_FILENAMES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json"
    "VK_INSTANCE_LAYERS=VK_LAYER_KHRONOS_validation"
    "WALKSCAN_VALIDATION=1")

# walkscan_add_test(NAME SOURCES... LIBS ... LABELS ...)
function(walkscan_add_test name)
    cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS;FIXTURES" ${ARGN})
    add_executable(${name} ${T_SOURCES})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
    target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main walkscan::warnings)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    # The Vulkan pins go through `env` as the test launcher: gtest_discover_tests flattens PROPERTIES into one
    # argument list, so an ENVIRONMENT list there keeps only its first entry and reads the rest as property names.
    # The launcher also applies them to test discovery.
    set_target_properties(${name} PROPERTIES CROSSCOMPILING_EMULATOR "/usr/bin/env;${WALKSCAN_TEST_VK_ENV}")
    set(props TIMEOUT 600)
    if(T_LABELS)
        list(APPEND props LABELS "${T_LABELS}")
    endif()
    if(T_FIXTURES)
        list(APPEND props FIXTURES_REQUIRED "${T_FIXTURES}")
    endif()
    gtest_discover_tests(${name}
        DISCOVERY_MODE POST_BUILD
        WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
        PROPERTIES ${props})
    # walkscan_cpu_tests (CMakeLists.txt) leaves out the programs of label gpu or ui and those that read the output
    # of cli.demo (label gpu).
    if(NOT "gpu" IN_LIST T_LABELS AND NOT "ui" IN_LIST T_LABELS AND NOT "demo_output" IN_LIST T_FIXTURES)
        set_property(GLOBAL APPEND PROPERTY WALKSCAN_CPU_TESTS ${name})
    endif()
endfunction()

walkscan_add_test(test_host_core SOURCES host/test_core.cpp LIBS walkscan::host)
walkscan_add_test(test_cli SOURCES tools/test_cli.cpp LIBS walkscan::cli)
walkscan_add_test(test_route SOURCES host/test_route_search.cpp host/test_route_trajectory.cpp host/test_route_profile.cpp host/test_route_plan.cpp host/test_route_reasons.cpp host/test_route_free_space.cpp LIBS walkscan::host)
walkscan_add_test(test_report_image SOURCES host/test_report_image.cpp LIBS walkscan::host)

# The CLI itself, as a user runs it.
add_test(NAME cli.version COMMAND walkscan --version)
add_test(NAME cli.unknown_command COMMAND walkscan frobnicate)
set_tests_properties(cli.unknown_command PROPERTIES WILL_FAIL TRUE)

# The Vulkan compute core.
walkscan_add_test(test_gpu_split SOURCES gpu/test_split.cpp LIBS walkscan::gpu)
walkscan_add_test(test_gpu_context SOURCES gpu/test_context.cpp LIBS walkscan::gpu LABELS gpu)
walkscan_add_test(test_gpu_sequence SOURCES gpu/test_sequence.cpp LIBS walkscan::gpu LABELS gpu)
walkscan_add_test(test_gpu_shader_layout SOURCES gpu/test_shader_layout.cpp LIBS walkscan::gpu LABELS gpu)
walkscan_add_test(test_gpu_prefix_sum SOURCES gpu/test_prefix_sum.cpp LIBS walkscan::gpu LABELS gpu)

# walkscan_add_cli_test(NAME RC REGEX LABELS ENV COMMAND args...): runs build/bin/walkscan with args and checks its
# exit code and output. ENV replaces the Vulkan pins when given.
function(walkscan_add_cli_test name)
    cmake_parse_arguments(T "" "RC;REGEX" "LABELS;ENV;COMMAND" ${ARGN})
    add_test(NAME ${name}
        COMMAND ${CMAKE_COMMAND} -DEXPECT_RC=${T_RC} "-DEXPECT_REGEX=${T_REGEX}"
                -P ${CMAKE_CURRENT_SOURCE_DIR}/tools/expect_run.cmake -- $<TARGET_FILE:walkscan> ${T_COMMAND}
        WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
    if(T_ENV)
        set(env ${T_ENV})
    else()
        set(env ${WALKSCAN_TEST_VK_ENV})
    endif()
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "${env}" TIMEOUT 300)
    if(T_LABELS)
        set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
    endif()
endfunction()

# No usable Vulkan driver: a clear error saying what was tried, exit code 1, no crash.
walkscan_add_cli_test(cli.info_without_vulkan_driver RC 1
    REGEX "walkscan info: error: no usable Vulkan driver: vkCreateInstance.*VK_DRIVER_FILES=/nonexistent.json"
    ENV VK_DRIVER_FILES=/nonexistent.json VK_ICD_FILENAMES=/nonexistent.json WALKSCAN_VALIDATION=1
    COMMAND info)
walkscan_add_cli_test(cli.info_lists_devices RC 0 REGEX "\"chosen\".*llvmpipe.*max_storage_buffer_range_bytes"
    LABELS gpu COMMAND info --json)
walkscan_add_cli_test(cli.info_absent_device RC 1 REGEX "no suitable discrete device; devices found: 'llvmpipe"
    LABELS gpu COMMAND info --device discrete)
walkscan_add_cli_test(cli.demo_self_check RC 0 REGEX "self-check: prefix sum of 65536 values matches"
    LABELS gpu COMMAND demo --self-check-only -o ${CMAKE_BINARY_DIR}/test-output/demo-self-check)
walkscan_add_cli_test(cli.info_full_self_check RC 0 REGEX "self-check: prefix sum of 10000000 values matches"
    LABELS gpu COMMAND info --self-check)
# scenes: the simulated scanner, presets, truth, scene files and mesh scenes.
walkscan_add_test(test_ply_writer SOURCES host/test_ply_writer.cpp LIBS walkscan::host)
walkscan_add_test(test_scenes
    SOURCES scenes/test_scan.cpp scenes/test_truth.cpp scenes/test_scene_file.cpp scenes/test_station_coverage.cpp
    LIBS walkscan::scenes)
walkscan_add_test(test_mesh_scene SOURCES scenes/test_mesh_scene.cpp LIBS walkscan::scenes)
walkscan_add_test(test_stations_e57 SOURCES scenes/test_stations_e57.cpp LIBS walkscan::scenes)
walkscan_add_test(test_mesh_dungeon SOURCES scenes/test_mesh_dungeon.cpp LIBS walkscan::scenes LABELS data)
set(SCENE_DATA ${CMAKE_CURRENT_SOURCE_DIR}/scenes/data)
set(SCENE_OUT ${CMAKE_BINARY_DIR}/test-out/scene)
file(MAKE_DIRECTORY ${SCENE_OUT})
set(EXPECT_EXIT ${CMAKE_CURRENT_SOURCE_DIR}/scenes/expect_exit.sh)
add_test(NAME cli.scene.list COMMAND walkscan scene list)
set_tests_properties(cli.scene.list PROPERTIES PASS_REGULAR_EXPRESSION "office-small")
add_test(NAME cli.scene.office_small
    COMMAND walkscan scene office-small -o ${SCENE_OUT}/office-small.ply --offset 500000,5000000,100
            --stations-out ${SCENE_OUT}/office-small-stations --json)
set_tests_properties(cli.scene.office_small PROPERTIES PASS_REGULAR_EXPRESSION "\"points\": [0-9]+")
add_test(NAME cli.scene.points_noise_seed
    COMMAND walkscan scene narrow -o ${SCENE_OUT}/narrow.ply --points 30000 --noise 0.005 --seed 3
            --write-scene ${SCENE_OUT}/narrow.json)
add_test(NAME cli.scene.from_written_file COMMAND walkscan scene ${SCENE_OUT}/narrow.json -o ${SCENE_OUT}/narrow2.ply)
set_tests_properties(cli.scene.from_written_file PROPERTIES DEPENDS cli.scene.points_noise_seed)
add_test(NAME cli.scene.missing_file
    COMMAND ${EXPECT_EXIT} 2 "nonexistent.json" $<TARGET_FILE:walkscan> scene nonexistent.json -o ${SCENE_OUT}/x.ply)
add_test(NAME cli.scene.malformed_file
    COMMAND ${EXPECT_EXIT} 2 "bad_syntax.json: not valid JSON" $<TARGET_FILE:walkscan> scene ${SCENE_DATA}/bad_syntax.json -o ${SCENE_OUT}/x.ply)
add_test(NAME cli.scene.station_in_wall
    COMMAND ${EXPECT_EXIT} 2 "station 'in the wall' at 4.05,2.00,1.50 is inside wall 'east'" $<TARGET_FILE:walkscan> scene ${SCENE_DATA}/station_in_wall.json -o ${SCENE_OUT}/x.ply)
add_test(NAME cli.scene.mesh_no_triangles
    COMMAND ${EXPECT_EXIT} 2 "no_triangles.obj: the mesh has no triangles" $<TARGET_FILE:walkscan> scene --mesh ${SCENE_DATA}/no_triangles.obj -o ${SCENE_OUT}/x.ply)
add_test(NAME cli.scene.mesh_nan_vertex
    COMMAND ${EXPECT_EXIT} 2 "nan_vertex.obj: line 3:" $<TARGET_FILE:walkscan> scene --mesh ${SCENE_DATA}/nan_vertex.obj -o ${SCENE_OUT}/x.ply)
add_test(NAME cli.scene.unknown_preset
    COMMAND ${EXPECT_EXIT} 2 "unknown scene 'ofice'" $<TARGET_FILE:walkscan> scene ofice -o ${SCENE_OUT}/x.ply)
add_test(NAME cli.scene.dungeon
    COMMAND walkscan scene --mesh ${WALKSCAN_DATA_DIR}/meshes/recast_dungeon.obj --y-up --points 100000
            -o ${SCENE_OUT}/dungeon.ply)
set_tests_properties(cli.scene.dungeon PROPERTIES LABELS data)
# E57 through the CLI: a scene's stations written as one E57 file and built into a model; the broken reference files
# refused with exit 2 naming the file and the problem (label data; exit 77 = skipped when the data is absent).
add_test(NAME cli.scene.stations_e57
    COMMAND walkscan scene office-small --points 30000 -o ${SCENE_OUT}/e57-office-small.ply
            --e57 ${SCENE_OUT}/office-small.e57)
add_test(NAME cli.model.from_e57
    COMMAND walkscan model ${SCENE_OUT}/office-small.e57 --voxel 0.1 --device cpu -o ${SCENE_OUT}/e57-model)
set_tests_properties(cli.model.from_e57 PROPERTIES DEPENDS cli.scene.stations_e57
    PASS_REGULAR_EXPRESSION "points in [0-9]+, dropped 0, .* walk surfaces [1-9]")
set(E57_DATA ${WALKSCAN_DATA_DIR}/scans/e57)
foreach(bad "bad-crc.e57|page 0 (bytes 0-1023): bad CRC-32C" "empty.e57|no data3D scans"
        "InvalidCVHeader.e57|data3D 0: bad compressed-vector section header at byte 48" "ZeroPoints.e57|no points")
    string(REPLACE "|" ";" parts "${bad}")
    list(GET parts 0 file)
    list(GET parts 1 text)
    add_test(NAME cli.model.e57_refused.${file}
        COMMAND sh -c "[ -f \"$1\" ] || { echo \"shared data absent, skipping: $1\"; exit 77; }; shift; exec \"$@\""
                sh ${E57_DATA}/${file} ${EXPECT_EXIT} 2 "${file}: ${text}" $<TARGET_FILE:walkscan> model
                ${E57_DATA}/${file} -o ${SCENE_OUT}/e57-refused)
    set_tests_properties(cli.model.e57_refused.${file} PROPERTIES LABELS data SKIP_RETURN_CODE 77)
endforeach()
# walkscan register: one scan is refused (exit 2, saying why); PCL's two room scans register and model (label data).
add_test(NAME cli.register.one_scan
    COMMAND ${EXPECT_EXIT} 2 "registration needs at least two scans, got 1" $<TARGET_FILE:walkscan> register
            ${SCENE_OUT}/office-small.e57 -o ${SCENE_OUT}/register-one)
set(PCL_ROOM ${WALKSCAN_DATA_DIR}/scans/pcl_room)
add_test(NAME cli.register.pcl_room
    COMMAND sh -c "[ -f \"$1\" ] || { echo \"shared data absent, skipping: $1\"; exit 77; }; shift; exec \"$@\""
            sh ${PCL_ROOM}/room_scan1.pcd $<TARGET_FILE:walkscan> register ${PCL_ROOM}/room_scan1.pcd
            ${PCL_ROOM}/room_scan2.pcd -o ${SCENE_OUT}/register-pcl-room)
set_tests_properties(cli.register.pcl_room PROPERTIES LABELS data SKIP_RETURN_CODE 77
    PASS_REGULAR_EXPRESSION "room_scan2.pcd: overlap [0-9.]+ %, rms")
add_test(NAME cli.model.register_pcl_room
    COMMAND sh -c "[ -f \"$1\" ] || { echo \"shared data absent, skipping: $1\"; exit 77; }; shift; exec \"$@\""
            sh ${PCL_ROOM}/room_scan1.pcd $<TARGET_FILE:walkscan> model --register --device cpu
            ${PCL_ROOM}/room_scan1.pcd ${PCL_ROOM}/room_scan2.pcd -o ${SCENE_OUT}/register-pcl-room-model)
set_tests_properties(cli.model.register_pcl_room PROPERTIES LABELS data SKIP_RETURN_CODE 77
    PASS_REGULAR_EXPRESSION "walk surfaces [1-9]")
# --approximate-poses: only with --register; PCL's pair is turned by 40 deg, no approximate pose: refused, not guessed.
add_test(NAME cli.model.approximate_poses_needs_register
    COMMAND ${EXPECT_EXIT} 2 "--approximate-poses needs --register" $<TARGET_FILE:walkscan> model --approximate-poses
            ${SCENE_OUT}/office-small.e57 -o ${SCENE_OUT}/approximate-no-register)
add_test(NAME cli.register.pcl_room_approximate_refused
    COMMAND sh -c "[ -f \"$1\" ] || { echo \"shared data absent, skipping: $1\"; exit 77; }; shift; exec \"$@\""
            sh ${PCL_ROOM}/room_scan1.pcd ${EXPECT_EXIT} 2 "not every scan registered" $<TARGET_FILE:walkscan> register
            --approximate-poses ${PCL_ROOM}/room_scan1.pcd ${PCL_ROOM}/room_scan2.pcd
            -o ${SCENE_OUT}/register-pcl-room-approximate)
set_tests_properties(cli.register.pcl_room_approximate_refused PROPERTIES LABELS data SKIP_RETURN_CODE 77)
add_test(NAME cli.scene.max_stations_not_for_presets
    COMMAND ${EXPECT_EXIT} 2 "--y-up, --station and --max-stations apply to --mesh only" $<TARGET_FILE:walkscan> scene office-small --max-stations 30 -o ${SCENE_OUT}/x.ply)
add_test(NAME cli.scene.max_stations_range
    COMMAND ${EXPECT_EXIT} 2 "--max-stations" $<TARGET_FILE:walkscan> scene --mesh ${SCENE_DATA}/no_triangles.obj --max-stations 0 -o ${SCENE_OUT}/x.ply)
# A scan snapped to a 5 cm lattice, then modelled: the model takes its voxel from the lattice's spacing and says so.
add_test(NAME cli.scene.lattice
    COMMAND walkscan scene narrow --points 30000 --lattice 0.05 -o ${SCENE_OUT}/narrow-lattice.ply --json)
set_tests_properties(cli.scene.lattice PROPERTIES PASS_REGULAR_EXPRESSION "\"lattice_m\": 0.05"
    FIXTURES_SETUP lattice_scan)
add_test(NAME cli.model.voxel_from_spacing
    COMMAND walkscan model ${SCENE_OUT}/narrow-lattice.ply -o ${CMAKE_BINARY_DIR}/test-output/model-lattice --json)
set_tests_properties(cli.model.voxel_from_spacing PROPERTIES FIXTURES_REQUIRED lattice_scan
    PASS_REGULAR_EXPRESSION "\"voxel_from\": \"spacing\"")
# Out of core through the CLI: the lattice scan in tiles of two bricks gives the voxels of the in-memory model above;
# a bound the model itself cannot fit in is refused with exit 2.
add_test(NAME cli.model.out_of_core
    COMMAND walkscan model ${SCENE_OUT}/narrow-lattice.ply --max-memory 1 --tile-bricks 2
            -o ${CMAKE_BINARY_DIR}/test-output/model-lattice-ooc --json)
set_tests_properties(cli.model.out_of_core PROPERTIES FIXTURES_REQUIRED lattice_scan
    PASS_REGULAR_EXPRESSION "\"voxel_from\": \"spacing\"")
add_test(NAME cli.model.out_of_core_too_small
    COMMAND ${EXPECT_EXIT} 2 "too small for the model itself" $<TARGET_FILE:walkscan> model
            ${SCENE_OUT}/narrow-lattice.ply --max-memory 0.2001 --tile-bricks 1 -o ${SCENE_OUT}/x-model)
set_tests_properties(cli.model.out_of_core_too_small PROPERTIES FIXTURES_REQUIRED lattice_scan)
add_test(NAME cli.scene.lattice_range
    COMMAND ${EXPECT_EXIT} 2 "--lattice must be in 0.001..10 m" $<TARGET_FILE:walkscan> scene narrow --lattice 0 -o ${SCENE_OUT}/x.ply)
# Digital human, motion clips and gait (readers, DHM, retargeting, analysis, database, export). The *_data tests read
# ../shared/data and carry the label `data`.
walkscan_add_test(test_host_motion_io SOURCES host/io/test_bvh.cpp host/io/test_c3d.cpp LIBS walkscan::host)
walkscan_add_test(test_host_dhm SOURCES host/dhm/test_dhm.cpp host/dhm/test_retarget.cpp LIBS walkscan::host)
walkscan_add_test(test_host_gait SOURCES host/gait/test_gait.cpp host/gait/test_database.cpp host/gait/test_speed_norms.cpp
    LIBS walkscan::host)
walkscan_add_test(test_host_motion_data
    SOURCES host/io/test_motion_io_data.cpp host/dhm/test_retarget_data.cpp host/gait/test_gait_data.cpp
    LIBS walkscan::host LABELS data)
target_compile_definitions(test_host_motion_data PRIVATE WALKSCAN_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
walkscan_add_test(test_cmd_subjects SOURCES tools/test_cmd_subjects.cpp LIBS walkscan::host)
walkscan_add_test(test_cmd_subjects_data SOURCES tools/test_cmd_subjects_data.cpp LIBS walkscan::host LABELS data)
foreach(t test_cmd_subjects test_cmd_subjects_data)
    target_compile_definitions(${t} PRIVATE WALKSCAN_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                                            WALKSCAN_BIN="$<TARGET_FILE:walkscan>")
    add_dependencies(${t} walkscan)
endforeach()
# The environment model.
walkscan_add_test(test_host_io SOURCES host/io/test_scan_readers.cpp host/io/test_scan_readers_bad.cpp host/io/test_e57.cpp LIBS walkscan::host)
walkscan_add_test(test_host_io_data SOURCES host/io/test_scan_readers_data.cpp host/io/test_e57_data.cpp LIBS walkscan::host LABELS data)
walkscan_add_test(test_host_model SOURCES host/model/test_model_stages.cpp host/model/test_normals_paths.cpp LIBS walkscan::host)
walkscan_add_test(test_host_model_io SOURCES host/model/test_model_io.cpp LIBS walkscan::host)
walkscan_add_test(test_host_model_data SOURCES host/model/test_model_data.cpp LIBS walkscan::host LABELS data)
walkscan_add_test(test_register SOURCES host/register/test_register.cpp LIBS walkscan::scenes walkscan::host)
walkscan_add_test(test_cmd_model SOURCES tools/test_cmd_model.cpp LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(test_cmd_model PRIVATE WALKSCAN_BIN="$<TARGET_FILE:walkscan>")
target_include_directories(test_cmd_model PRIVATE ${CMAKE_BINARY_DIR}/generated)
add_dependencies(test_cmd_model walkscan)
walkscan_add_test(test_gpu_voxel_model SOURCES gpu/test_voxel_model.cpp LIBS walkscan::gpu LABELS gpu)
walkscan_add_test(test_gpu_voxel_model_data SOURCES gpu/test_voxel_model_data.cpp LIBS walkscan::gpu LABELS gpu data)
walkscan_add_test(test_cmd_model_gpu SOURCES tools/test_cmd_model_gpu.cpp LIBS nlohmann_json::nlohmann_json LABELS gpu)
target_compile_definitions(test_cmd_model_gpu PRIVATE WALKSCAN_BIN="$<TARGET_FILE:walkscan>")
target_include_directories(test_cmd_model_gpu PRIVATE ${CMAKE_BINARY_DIR}/generated)
add_dependencies(test_cmd_model_gpu walkscan)
# Navigation graph: analytic buildings (tests/support/synthetic_model.h) against their truth; storage; bad input.
walkscan_add_test(test_navgraph
    SOURCES host/navgraph/test_navgraph.cpp host/navgraph/test_navgraph_slopes.cpp host/navgraph/test_navgraph_io.cpp
    LIBS walkscan::host)
# The graph through the whole pipeline on the built-in scenes (simulated scan, CPU model), against their truth.
walkscan_add_test(test_navgraph_scenes SOURCES host/navgraph/test_navgraph_scenes.cpp LIBS walkscan::host walkscan::scenes)
walkscan_add_test(test_navgraph_data SOURCES host/navgraph/test_navgraph_data.cpp LIBS walkscan::host walkscan::scenes
    LABELS data)
walkscan_add_test(test_cmd_graph SOURCES tools/test_cmd_graph.cpp LIBS walkscan::host)
target_compile_definitions(test_cmd_graph PRIVATE WALKSCAN_BIN="$<TARGET_FILE:walkscan>")
target_include_directories(test_cmd_graph PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/host/navgraph)
add_dependencies(test_cmd_graph walkscan)
# Bad input over every command (a table of input, command line, exit code, message), and a lying header's memory.
walkscan_add_test(test_bad_input SOURCES tools/test_bad_input.cpp LIBS walkscan::host nlohmann_json::nlohmann_json)
target_compile_definitions(test_bad_input PRIVATE WALKSCAN_BIN="$<TARGET_FILE:walkscan>")
add_dependencies(test_bad_input walkscan)
# The micro level (host/walk): footprints, splines, synthesis and the flat-ground validation.
walkscan_add_test(test_walk_points SOURCES host/walk/test_walk_points.cpp LIBS walkscan::host)
walkscan_add_test(test_walk_synthesis SOURCES host/walk/test_walk_synthesis.cpp LIBS walkscan::host LABELS data)
walkscan_add_test(test_walk_builtin SOURCES host/walk/test_walk_builtin.cpp LIBS walkscan::host)
walkscan_add_test(test_walk_stairs SOURCES host/walk/test_walk_stairs.cpp LIBS walkscan::host)
walkscan_add_test(test_walk_stair_peaks SOURCES host/walk/test_walk_stair_peaks.cpp LIBS walkscan::host)
walkscan_add_test(test_walk_stair_turns SOURCES host/walk/test_walk_stair_turns.cpp LIBS walkscan::host)
walkscan_add_test(test_walk_ramps SOURCES host/walk/test_walk_ramps.cpp LIBS walkscan::host)
walkscan_add_test(test_walk_building SOURCES host/walk/test_walk_building.cpp LIBS walkscan::host LABELS data)
target_include_directories(test_walk_building PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/host/navgraph)
walkscan_add_cli_test(cli.walk_help RC 0 REGEX "--subject ID\\|FILE --start X,Y,Z --goal X,Y,Z" COMMAND walk --help)
walkscan_add_cli_test(cli.walk_needs_start RC 2 REGEX "--start and --goal are required" COMMAND walk nomodel -o x)
walkscan_add_cli_test(cli.walk_bad_stride RC 2 REGEX "--stride 3 m is outside" COMMAND walk nomodel --start 0,0,0
    --goal 1,1,0 --stride 3 -o x)
walkscan_add_cli_test(cli.walk_twist_and_no_twist RC 2 REGEX "--twist and --no-twist exclude each other"
    COMMAND walk nomodel --start 0,0,0 --goal 1,1,0 --twist --no-twist -o x)
walkscan_add_cli_test(cli.validate_help RC 0 REGEX "--reference CLIP --target CLIP" COMMAND validate --help)
walkscan_add_cli_test(cli.validate_help_heel_settle RC 0 REGEX "--no-heel-settle" COMMAND validate --help)
walkscan_add_cli_test(cli.walk_help_heel_settle RC 0 REGEX "--heel-settle" COMMAND walk --help)
walkscan_add_cli_test(cli.validate_needs_clips RC 2 REGEX "--reference and --target are required" COMMAND validate)
walkscan_add_cli_test(cli.validate_missing_clip RC 2 REGEX "walkscan validate: error: .*nonexistent.bvh"
    COMMAND validate --reference nonexistent.bvh --target nonexistent.bvh)
walkscan_add_cli_test(cli.validate_bandai RC 0 REGEX "\"by_events\".*\"event_offsets_ms\".*\"heel_strike_left\".*\"dhm_minus_replay\".*\"replay\".*\"toe_off_offset_ms\"" LABELS data
    COMMAND validate --reference ${WALKSCAN_DATA_DIR}/mocap/bandai/dataset-2_walk_normal_001.bvh
            --target ${WALKSCAN_DATA_DIR}/mocap/bandai/dataset-2_walk_normal_001.bvh --json
            -o ${CMAKE_BINARY_DIR}/test-output/validate)
# The acceptance matrix's tool on the Bandai normal trials: its table's summaries, the event offsets' over the clips
# and the pairs' mean difference to replay among them (it exits 1 while rows fail the acceptance, so the output
# decides), skipped visibly without the data.
add_test(NAME tools.validate_matrix_normal COMMAND validate_matrix ${WALKSCAN_DATA_DIR} --only dataset-2_walk_normal_00)
set_tests_properties(tools.validate_matrix_normal PROPERTIES LABELS data
    PASS_REGULAR_EXPRESSION "reference = target: [0-9]+ of 4 clips.*reference = target events: mean \\|offset\\| [0-9.]+ ms.*heel strikes [0-9.]+, toe-offs [0-9.]+.*within 1 frame on [0-9]+ of 4 clips.*cross-trial: [0-9]+ of 12 pairs.*mean DHM - replay [-+][0-9.]+ deg"
    SKIP_REGULAR_EXPRESSION "no \\.bvh or \\.c3d clips")
# Its options come from one table: --help lists each with its argument; an unknown one exits 2 with the usage.
add_test(NAME tools.validate_matrix_help COMMAND ${CMAKE_COMMAND} -DEXPECT_RC=0
    "-DEXPECT_REGEX=usage: validate_matrix.*--pairs-only.*--only TEXT.*--speed-model"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/tools/expect_run.cmake -- $<TARGET_FILE:validate_matrix> --help)
add_test(NAME tools.validate_matrix_unknown_option COMMAND ${CMAKE_COMMAND} -DEXPECT_RC=2
    "-DEXPECT_REGEX=unknown option --no-such-option.*usage: validate_matrix"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/tools/expect_run.cmake -- $<TARGET_FILE:validate_matrix> --no-such-option)
walkscan_add_test(test_model_scenes SOURCES host/model/test_model_scenes.cpp LIBS walkscan::host walkscan::scenes)
# Out of core: the model streamed and built tile by tile is the in-memory one (voxels, normals, labels, surfaces).
walkscan_add_test(test_out_of_core SOURCES host/model/test_out_of_core.cpp LIBS walkscan::host walkscan::scenes)
# Real floors: the voxel from the point spacing, gap bridging, no phantom passages, a 5 cm lattice export.
walkscan_add_test(test_real_floors SOURCES host/model/test_real_floors.cpp LIBS walkscan::host walkscan::scenes)
# The pipeline end to end on built-in scenes: scan → model → graph → route, against the scenes' truth.
walkscan_add_test(test_pipeline_route SOURCES pipeline/test_route_scenes.cpp LIBS walkscan::host walkscan::scenes)
# The ramps preset at its default density walked end to end, every truth pair both ways.
walkscan_add_test(test_walk_ramps_scene SOURCES pipeline/test_walk_ramps_scene.cpp LIBS walkscan::host walkscan::scenes)
# office-small walked end to end, every truth pair and each stair pair back, against #17's contact bounds (disabled).
walkscan_add_test(test_walk_office_small SOURCES pipeline/test_walk_office_small.cpp LIBS walkscan::host walkscan::scenes)
# host/pipeline, the orchestration the CLI and the viewer share: refusals, a failed graph, several walks, world files.
walkscan_add_test(test_pipeline_stages SOURCES pipeline/test_pipeline_stages.cpp LIBS walkscan::host walkscan::scenes)
walkscan_add_test(test_batch_scripts SOURCES pipeline/test_batch_scripts.cpp LIBS walkscan::host)

# The main job: `walkscan demo` on the built-in office (the README's first command), then its report, files and the
# report in a headless browser (label ui; skips visibly without chromium).
set(WALKSCAN_DEMO_DIR ${CMAKE_BINARY_DIR}/test-output/demo)
walkscan_add_cli_test(cli.demo RC 0 REGEX "report: .*report.html" LABELS gpu COMMAND demo -o ${WALKSCAN_DEMO_DIR})
set_tests_properties(cli.demo PROPERTIES FIXTURES_SETUP demo_output)
walkscan_add_test(test_demo_report SOURCES tools/test_demo_report.cpp LIBS walkscan::host FIXTURES demo_output)
walkscan_add_test(test_report_browser SOURCES tools/test_report_browser.cpp LIBS walkscan::host LABELS ui
    FIXTURES demo_output)
foreach(t test_demo_report test_report_browser)
    target_compile_definitions(${t} PRIVATE WALKSCAN_DEMO_DIR="${WALKSCAN_DEMO_DIR}")
endforeach()
# The viewer (ui/): pure parts without a window, then the renderer and the program on a private Xvfb (label ui).
if(WALKSCAN_UI)
    walkscan_add_test(test_ui_views SOURCES ui/test_ui_views.cpp LIBS walkscan::ui)
    walkscan_add_test(test_ui_renderer SOURCES ui/test_ui_renderer.cpp LIBS walkscan::ui LABELS ui)
    walkscan_add_test(test_ui_app SOURCES ui/test_ui_app.cpp LIBS walkscan::host nlohmann_json::nlohmann_json
        LABELS ui)
    target_compile_definitions(test_ui_app PRIVATE WALKSCAN_UI_EXE="$<TARGET_FILE:walkscan-ui>"
                                               WALKSCAN_BIN="$<TARGET_FILE:walkscan>")
    add_dependencies(test_ui_app walkscan-ui walkscan)
endif()
# Bad input late in the chain stops `walkscan run` with that stage's error and keeps what the stages before wrote.
walkscan_add_cli_test(cli.run_stops_at_the_bad_stage RC 2 REGEX "start 1.000,1.000,30.000 is more than 0.50 m from any walk surface"
    COMMAND run ${SCENE_OUT}/narrow.ply --start 1,1,30 --goal 2,2,0 -o ${CMAKE_BINARY_DIR}/test-output/run-bad)
set_tests_properties(cli.run_stops_at_the_bad_stage PROPERTIES DEPENDS cli.scene.points_noise_seed)
add_test(NAME cli.run_keeps_the_model_it_built
    COMMAND ${CMAKE_COMMAND} -E md5sum ${CMAKE_BINARY_DIR}/test-output/run-bad/model/points.ply
            ${CMAKE_BINARY_DIR}/test-output/run-bad/model/graph.bin ${CMAKE_BINARY_DIR}/test-output/run-bad/report.html)
set_tests_properties(cli.run_keeps_the_model_it_built PROPERTIES DEPENDS cli.run_stops_at_the_bad_stage)
# A step height below the stair riser height is refused before the model is built (host::checkGraphConfig), as in
# the viewer; no threshold is lowered to fit it.
walkscan_add_cli_test(cli.model_refuses_a_step_below_the_stair_riser RC 2
    REGEX "step height 0.05 m is below the stair riser height 0.1 m"
    COMMAND model ${SCENE_OUT}/narrow.ply --step-height 0.05 -o ${CMAKE_BINARY_DIR}/test-output/model-low-step)
set_tests_properties(cli.model_refuses_a_step_below_the_stair_riser PROPERTIES DEPENDS cli.scene.points_noise_seed)

# libFuzzer harnesses of every reader (WALKSCAN_FUZZ, clang; run by tools/ci_checks.sh).
if(WALKSCAN_FUZZ)
    add_subdirectory(fuzz)
endif()

# walkscan batch (host/pipeline/batch.h) on the built-in narrow scene: three profiles, a resumed run that walks only
# the missing row, bad rows reported with their reasons, a malformed manifest refused with its line.
add_test(NAME cli.batch COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_batch.sh $<TARGET_FILE:walkscan>
                                ${CMAKE_BINARY_DIR}/test-output/batch)
set_tests_properties(cli.batch PROPERTIES ENVIRONMENT "${WALKSCAN_TEST_VK_ENV}" TIMEOUT 120)
walkscan_add_cli_test(cli.batch_help RC 0 REGEX "model \\(or scan\\), subject, profile, start, goal" COMMAND batch --help)
# walkscan batch --slurm through a real one-node Slurm on localhost (munged, slurmctld, slurmd in a temporary folder):
# a 3-row manifest as a model job, a walk job array and a summary job. Skips visibly (77) where Slurm cannot start.
add_test(NAME cli.batch_slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_batch_slurm.sh
                                      $<TARGET_FILE:walkscan> ${CMAKE_BINARY_DIR}/test-output/batch-slurm)
set_tests_properties(cli.batch_slurm PROPERTIES ENVIRONMENT "${WALKSCAN_TEST_VK_ENV}" TIMEOUT 180 SKIP_RETURN_CODE 77
    LABELS slurm)
# ctest -j starts the tests of the highest COST first. Without an earlier run's cost data (a clean clone) these, the
# longest of the tests declared here (seconds in the sanitized build; cli.batch_slurm mostly waits on Slurm), would
# start last and the run would end waiting on them alone.
set_tests_properties(cli.batch_slurm PROPERTIES COST 19)
set_tests_properties(cli.register.pcl_room cli.model.register_pcl_room PROPERTIES COST 42)
set_tests_properties(cli.register.pcl_room_approximate_refused PROPERTIES COST 27)
# The accessibility audit (host/audit): the built-in scenes against their truth, standards and the BCF archive read
# back (minizip, libxml2), and the real room scan's plan (label data).
find_package(LibXml2 REQUIRED)
walkscan_add_test(test_audit_scenes SOURCES host/audit/test_audit_scenes.cpp LIBS walkscan::host walkscan::scenes)
# The office at its default density, on the demo's model (fixture cli.demo).
walkscan_add_test(test_audit_office SOURCES host/audit/test_audit_office.cpp LIBS walkscan::host walkscan::scenes
    FIXTURES demo_output)
target_compile_definitions(test_audit_office PRIVATE WALKSCAN_DEMO_DIR="${WALKSCAN_DEMO_DIR}")
walkscan_add_test(test_audit_outputs SOURCES host/audit/test_audit_outputs.cpp
    LIBS walkscan::host walkscan::scenes LibXml2::LibXml2 PkgConfig::MINIZIP)
walkscan_add_test(test_audit_data SOURCES host/audit/test_audit_data.cpp LIBS walkscan::host LABELS data)
walkscan_add_test(test_audit_space SOURCES host/audit/test_audit_space.cpp LIBS walkscan::host)
walkscan_add_cli_test(cli.audit_help RC 0 REGEX "--standard ada2010\\|din18040\\|japan-bf\\|FILE.json" COMMAND audit --help)
walkscan_add_cli_test(cli.audit_unknown_standard RC 2 REGEX "standard 'bs8300' is neither a shipped standard"
    COMMAND audit nomodel --standard bs8300 -o ${CMAKE_BINARY_DIR}/test-output/audit-bad)
walkscan_add_cli_test(cli.audit_unknown_key RC 2 REGEX "bad_key.json: unknown key 'door_width'"
    COMMAND audit nomodel --standard ${CMAKE_CURRENT_SOURCE_DIR}/host/audit/data/bad_key.json
            -o ${CMAKE_BINARY_DIR}/test-output/audit-bad)
walkscan_add_cli_test(cli.audit_non_numeric RC 2 REGEX "not_a_number.json: 'threshold_max' must be a number"
    COMMAND audit nomodel --standard ${CMAKE_CURRENT_SOURCE_DIR}/host/audit/data/not_a_number.json
            -o ${CMAKE_BINARY_DIR}/test-output/audit-bad)
