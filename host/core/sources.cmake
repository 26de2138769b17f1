target_sources(walkscan_host PRIVATE
    core/context.cpp
    core/json_file.cpp
    core/parse.cpp
)
