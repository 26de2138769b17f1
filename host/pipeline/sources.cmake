# host/pipeline: the one orchestration of the stages and their output files, used by the CLI and the viewer.
target_sources(walkscan_host PRIVATE
    pipeline/model_stage.cpp
    pipeline/graph_stage.cpp
    pipeline/subject_stage.cpp
    pipeline/route_stage.cpp
    pipeline/walk_stage.cpp
    pipeline/report_stage.cpp
    pipeline/audit_stage.cpp
    pipeline/main_job.cpp
    pipeline/batch.cpp
    pipeline/register_stage.cpp
)
