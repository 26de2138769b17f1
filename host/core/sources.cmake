target_sources(walkscan_host PRIVATE
    core/context.cpp
    core/parse.cpp
)
