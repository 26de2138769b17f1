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
    cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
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
    gtest_discover_tests(${name}
        DISCOVERY_MODE PRE_TEST
        WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
        PROPERTIES ${props})
endfunction()

walkscan_add_test(test_host_core SOURCES host/test_core.cpp LIBS walkscan::host)
walkscan_add_test(test_cli SOURCES tools/test_cli.cpp LIBS walkscan::cli)
walkscan_add_test(test_route SOURCES host/test_route_search.cpp host/test_route_trajectory.cpp host/test_route_profile.cpp LIBS walkscan::host)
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
walkscan_add_cli_test(cli.demo_self_check RC 0 REGEX "self-check: prefix sum of 10000000 values matches"
    LABELS gpu COMMAND demo -o ${CMAKE_BINARY_DIR}/test-output/demo)

# The viewer (ui/): pure parts without a window, then the renderer and the program on a private Xvfb (label ui).
walkscan_add_test(test_ui_views SOURCES ui/test_ui_views.cpp LIBS walkscan::ui)
walkscan_add_test(test_ui_renderer SOURCES ui/test_ui_renderer.cpp LIBS walkscan::ui LABELS ui)
walkscan_add_test(test_ui_app SOURCES ui/test_ui_app.cpp LIBS walkscan::host nlohmann_json::nlohmann_json LABELS ui)
target_compile_definitions(test_ui_app PRIVATE WALKSCAN_UI_EXE="$<TARGET_FILE:walkscan-ui>")
add_dependencies(test_ui_app walkscan-ui)
