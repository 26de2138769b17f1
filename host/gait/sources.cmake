# gait/: gait analysis (events, steps, phase curves), the gait database and the built-in reference gait, exports.
target_sources(walkscan_host PRIVATE
    ${CMAKE_CURRENT_LIST_DIR}/analysis.cpp
    ${CMAKE_CURRENT_LIST_DIR}/export.cpp
    ${CMAKE_CURRENT_LIST_DIR}/database.cpp
    ${CMAKE_CURRENT_LIST_DIR}/default_gait.cpp
    ${CMAKE_CURRENT_LIST_DIR}/speed_norms.cpp
)
