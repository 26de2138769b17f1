# Instrumented builds, for CI (tools/ci_checks.sh) and for hunting a bug by hand; each in a build folder of its own.
#
# WALKSCAN_SANITIZE: a -fsanitize= list for every walkscan target, e.g. "address,undefined". Reports abort the
#   program (-fno-sanitize-recover=all), so a sanitizer finding fails the test that triggered it.
# WALKSCAN_FUZZ: builds the libFuzzer harnesses of tests/fuzz (clang only) and compiles every walkscan target with
#   libFuzzer's coverage instrumentation (-fsanitize=fuzzer-no-link), so the same build folder holds the sanitized
#   tests and the fuzzers.
# WALKSCAN_UI: OFF leaves the viewer (ui/, walkscan-ui) and its tests out, for builds that do not test it.
set(WALKSCAN_SANITIZE "" CACHE STRING "Sanitizers for every walkscan target (-fsanitize= list, e.g. address,undefined)")
option(WALKSCAN_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang)" OFF)
option(WALKSCAN_UI "Build the viewer (ui/) and its tests" ON)

if(WALKSCAN_SANITIZE)
    add_compile_options(-fsanitize=${WALKSCAN_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
    add_link_options(-fsanitize=${WALKSCAN_SANITIZE} -fno-sanitize-recover=all)
endif()

if(WALKSCAN_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
        message(FATAL_ERROR "WALKSCAN_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ "
                            "-DCMAKE_C_COMPILER=clang")
    endif()
    if(NOT WALKSCAN_SANITIZE MATCHES "address")
        message(FATAL_ERROR "WALKSCAN_FUZZ needs WALKSCAN_SANITIZE with address (its runtime serves the coverage hooks "
                            "of the non-fuzzer programs)")
    endif()
    add_compile_options(-fsanitize=fuzzer-no-link)
endif()
