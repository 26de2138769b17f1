# -Wnull-dereference is left out: GCC 12 reports false positives inside libstdc++ stream iterators at -O2.
# One interface target carries the project's warning flags; every walkscan target links it.
add_library(walkscan_warnings INTERFACE)
add_library(walkscan::warnings ALIAS walkscan_warnings)
target_compile_options(walkscan_warnings INTERFACE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual
    -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough>)
