# navgraph/: the navigation graph A3 (free space on a layered height field, clearance cylinders, edges, barriers,
# graph.bin/graph.json in the model folder). Module header: navgraph/navgraph.h; storage: navgraph/graph_io.h.
target_sources(walkscan_host PRIVATE
    navgraph/layer_field.cpp
    navgraph/layer_field_spans.cpp
    navgraph/layer_field_checks.cpp
    navgraph/hole_fills.cpp
    navgraph/placement.cpp
    navgraph/barriers.cpp
    navgraph/build_navgraph.cpp
    navgraph/locator.cpp
    navgraph/graph_io.cpp
)
