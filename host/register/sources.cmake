# host/register: registration of scans without poses (levelling, coarse yaw and translation, point-to-plane ICP).
target_sources(walkscan_host PRIVATE
    register/sample.cpp
    register/level.cpp
    register/coarse.cpp
    register/icp.cpp
    register/register.cpp
    register/joint.cpp
    register/residual.cpp
    register/posegraph.cpp
    register/freespace.cpp
    register/config.cpp
)
