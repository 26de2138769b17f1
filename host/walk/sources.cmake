# walk/: the micro level A6–A9 (footprints on walk points, CCD target postures, stance and swing splines, metrics)
# and the flat-ground validation against a clip.
target_sources(walkscan_host PRIVATE
    walk/walk_points.cpp
    walk/spline.cpp
    walk/legs.cpp
    walk/reference.cpp
    walk/synthesis.cpp
    walk/level_step.cpp
    walk/level_footprint.cpp
    walk/level_stance.cpp
    walk/level_swing.cpp
    walk/terrain.cpp
    walk/stairs.cpp
    walk/stair_stance.cpp
    walk/stair_trailing.cpp
    walk/stair_swing.cpp
    walk/foot_pin.cpp
    walk/stance_foot.cpp
    walk/target_posture.cpp
    walk/metrics.cpp
    walk/metrics_json.cpp
    walk/stair_peaks.cpp
    walk/validate.cpp
)
