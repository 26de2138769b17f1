target_sources(walkscan_host PRIVATE
    route/search_graph.cpp
    route/trajectory.cpp
    route/profile.cpp
    route/free_space.cpp
    route/constraints.cpp
    route/route.cpp
)
