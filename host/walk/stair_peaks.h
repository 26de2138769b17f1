#pragma once
// The stair walks' sagittal joint peaks against healthy adults' stair gait (Camargo et al. 2021, 15 adults, risers
// 10-18 cm), measured from the joint positions as any tool reading motion.bvh would compute them: `walkscan walk`
// prints them per stair mode and writes them to metrics.json (`stair_peaks`), the tests hold them to ±2.5 SD.

#include "walk/walk.h"

#include <nlohmann/json.hpp>

#include <string>

namespace host {

/// Peak sagittal angles in degrees over a walk's steps first to last (OpenSim joint angles, each segment relative to
/// the one above it, as Camargo et al. define them): hip flexion is the thigh's angle from the pelvis's down axis in
/// the pelvis's sagittal plane (the pelvis's frame from its joints: left hip less right hip across, pelvis to lumbar
/// joint up), knee flexion the angle between thigh and shank, ankle dorsiflexion the angle between shank and foot less
/// the neutral posture's, both in the heading's plane. `steps` is how many steps they span (0: none measured).
struct StairPeaks {
    int steps = 0;
    double hipMax = -1e9, kneeMax = -1e9, ankleMax = -1e9, ankleMin = 1e9;
};

/// A peak's mean and SD over healthy adults.
struct StairNorm {
    double mean = 0, sd = 0;
};
/// Camargo et al. (2021)'s peaks for one stair mode.
struct StairNorms {
    StairNorm hipMax, kneeMax, ankleMax, ankleMin;
};
/// The norms of StepMode::StairsUp (ascent: knee 85.8 ± 5.4, hip 54.5 ± 5.3, ankle -12.1 ± 5.2 to 13.9 ± 2.9) or of
/// any other mode taken as StairsDown (descent: knee 87.0 ± 5.7, hip 31.2 ± 3.6, ankle -29.1 ± 4.5 to 25.8 ± 3.6).
const StairNorms& camargoStairNorms(StepMode mode);
/// Whether `v` lies within `sds` SDs of the norm's mean.
bool withinStairNorm(double v, const StairNorm& n, double sds = 2.5);

/// The peaks over steps first to last (by step index, every step between them whatever its mode).
StairPeaks stepPeaks(const WalkResult& w, int first, int last);
/// The peaks over the middle steps of a stair mode: from its third step to its third last (the first and last two,
/// which join the flight to level walking, left out; landing steps between included). steps 0 where the walk has
/// fewer than 6 steps of the mode.
StairPeaks sagittalPeaks(const WalkResult& w, StepMode mode);

/// metrics.json's `stair_peaks`: {ascent, descent}, each {steps, hip_flexion_max_deg, knee_flexion_max_deg,
/// ankle_dorsi_max_deg, ankle_plantar_min_deg, within_2_5_sd: {hip_flexion_max, knee_flexion_max, ankle_dorsi_max,
/// ankle_plantar_min, all}}, or null with the reason in `ascent_reason`/`descent_reason` (fewer than 6 steps).
nlohmann::json stairPeaksJson(const WalkResult& w);
/// The printed line of a stair mode ("stairs up: hip 55.1°, knee 86.0°, ankle -10.2..14.0° (Camargo 2021 ±2.5 SD:
/// all within)"); empty where the walk has no step of the mode.
std::string stairPeaksLine(const WalkResult& w, StepMode mode);

} // namespace host
