# One interface target carries the project's warning flags; every walkscan target links it.
add_library(walkscan_warnings INTERFACE)
add_library(walkscan::warnings ALIAS walkscan_warnings)
target_compile_options(walkscan_warnings INTERFACE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual
    -Wnull-dereference -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough>)
