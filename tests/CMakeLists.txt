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
    set(props ENVIRONMENT "${WALKSCAN_TEST_VK_ENV}" TIMEOUT 600)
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

walkscan_add_test(test_host_io SOURCES host/io/test_scan_readers.cpp LIBS walkscan::host)
walkscan_add_test(test_host_io_data SOURCES host/io/test_scan_readers_data.cpp LIBS walkscan::host LABELS data)
walkscan_add_test(test_host_model SOURCES host/model/test_model_stages.cpp LIBS walkscan::host)
walkscan_add_test(test_host_model_io SOURCES host/model/test_model_io.cpp LIBS walkscan::host)
walkscan_add_test(test_host_model_data SOURCES host/model/test_model_data.cpp LIBS walkscan::host LABELS data)
walkscan_add_test(test_cmd_model SOURCES tools/test_cmd_model.cpp LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(test_cmd_model PRIVATE WALKSCAN_BIN="$<TARGET_FILE:walkscan>")
target_include_directories(test_cmd_model PRIVATE ${CMAKE_BINARY_DIR}/generated)
add_dependencies(test_cmd_model walkscan)
