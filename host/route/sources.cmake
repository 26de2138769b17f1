target_sources(walkscan_host PRIVATE
    route/search_graph.cpp
    route/trajectory.cpp
    route/profile.cpp
    route/free_space.cpp
    route/route.cpp
)
