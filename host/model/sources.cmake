# host/model: the environment-model pipeline A1–A2 (CPU reference stages) and the model folder on disk.
target_sources(walkscan_host PRIVATE
    model/downsample.cpp
    model/normals.cpp
    model/normals_lanes_fit.cpp
    model/normals_lanes_repair.cpp
    model/normals_reference.cpp
    model/free_space.cpp
    model/classify.cpp
    model/treads.cpp
    model/lattice.cpp
    model/surfaces.cpp
    model/build_model.cpp
    model/out_of_core.cpp
    model/out_of_core_passes.cpp
    model/model_io.cpp
)
