# -Wnull-dereference is left out: GCC 12 reports false positives inside libstdc++ stream iterators at -O2.
# One interface target carries the project's warning flags; every walkscan target links it.
add_library(walkscan_warnings INTERFACE)
add_library(walkscan::warnings ALIAS walkscan_warnings)
target_compile_options(walkscan_warnings INTERFACE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual
    -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough>)

# WALKSCAN_WERROR turns the warnings above into errors (CI sets it: .ci/run). Off by default, so a newer compiler's
# new warning does not stop a user's build.
option(WALKSCAN_WERROR "Treat compiler warnings as errors" OFF)
# GCC 12's -Wrestrict stays a warning: it reports std::string concatenation ("S" + std::to_string(n)) inlined at -O2
# as overlapping memcpy of 2^63 bytes (GCC bug 105329), which no source change can avoid.
if(WALKSCAN_WERROR)
    target_compile_options(walkscan_warnings INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-Werror>
        $<$<AND:$<COMPILE_LANGUAGE:CXX>,$<CXX_COMPILER_ID:GNU>>:-Wno-error=restrict>)
endif()
