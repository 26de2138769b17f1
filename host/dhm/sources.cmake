# dhm/: the 41-DOF digital human (skeleton, FK, ROM, anthropometry, retargeting). The motion-clip readers and writers
# of io/ (BVH, C3D) are listed here too until io/ has its own sources.cmake.
target_sources(walkscan_host PRIVATE
    ${CMAKE_CURRENT_LIST_DIR}/../io/clip.cpp
    ${CMAKE_CURRENT_LIST_DIR}/../io/bvh_reader.cpp
    ${CMAKE_CURRENT_LIST_DIR}/../io/c3d_reader.cpp
    ${CMAKE_CURRENT_LIST_DIR}/../io/bvh_writer.cpp
    ${CMAKE_CURRENT_LIST_DIR}/skeleton.cpp
    ${CMAKE_CURRENT_LIST_DIR}/kinematics.cpp
    ${CMAKE_CURRENT_LIST_DIR}/ik.cpp
    ${CMAKE_CURRENT_LIST_DIR}/anthropometry.cpp
    ${CMAKE_CURRENT_LIST_DIR}/landmarks.cpp
    ${CMAKE_CURRENT_LIST_DIR}/retarget.cpp
)
