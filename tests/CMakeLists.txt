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
walkscan_add_test(test_route SOURCES host/test_route_search.cpp host/test_route_trajectory.cpp host/test_route_profile.cpp LIBS walkscan::host)
walkscan_add_test(test_report_image SOURCES host/test_report_image.cpp LIBS walkscan::host)

# The CLI itself, as a user runs it.
add_test(NAME cli.version COMMAND walkscan --version)
add_test(NAME cli.unknown_command COMMAND walkscan frobnicate)
set_tests_properties(cli.unknown_command PROPERTIES WILL_FAIL TRUE)

# The viewer (ui/): pure parts without a window, then the renderer and the program on a private Xvfb (label ui).
walkscan_add_test(test_ui_views SOURCES ui/test_ui_views.cpp LIBS walkscan::ui)
walkscan_add_test(test_ui_renderer SOURCES ui/test_ui_renderer.cpp LIBS walkscan::ui LABELS ui)
walkscan_add_test(test_ui_app SOURCES ui/test_ui_app.cpp LIBS walkscan::host nlohmann_json::nlohmann_json LABELS ui)
target_compile_definitions(test_ui_app PRIVATE WALKSCAN_UI_EXE="$<TARGET_FILE:walkscan-ui>")
add_dependencies(test_ui_app walkscan-ui)
