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
