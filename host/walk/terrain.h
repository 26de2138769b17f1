#pragma once
// The ground along a walk's trajectory (internal to host/walk): the walk-surface height profile under the
// trajectory's floor line, split into segments of one surface each (floors, landings, stair treads, ramps) with the
// risers between them, and the built-in stair gait that drives the legs over risers.
//
// Profile: every `sampleStep` metres of horizontal arc length, the median height of the walk points in a strip across
// the floor line at that point (±`stripAlong` along it, ±`stripAcross` across it; where it holds fewer than three
// points, the sloped plane under the path where one fits there, a ramp, else the strip widened to 0.2, 0.5 and 1 m
// across and to at least half a voxel along, so that it meets a coarse scan's columns of walk points)
// and within 0.22 m of its height (the floor line is the trajectory's walk-surface
// point under each pelvis position, so the window picks the storey being walked, never a surface overhead). A riser
// square to the path (a flight is walked up its axis) then lies within the strip's half-length of where the profile
// puts it, also on a tread the scan covered sparsely. The profile is median-filtered over five samples; a run of it
// shorter than a voxel between heights a riser or more from it on either side (a coarse scan's cell at a nosing, part
// tread and part riser) is taken out. A gap in the walk points up to 0.3 m long takes the lower of its two sides'
// heights (beside a riser the walk points stop short on the lower side and run to the nosing on the upper one, so the
// riser lands on the nosing), and so does one up to 1.2 m between two level sides a riser or more apart (treads of a
// flight with those between them unseen, put back below). One up to 1.2 m between two levels a riser or more apart,
// rising slower than a walkable ramp across it, with a flight going on beyond one of them (a landing's edge the scan
// did not see) is a step, its riser placed one tread depth of the flight (the median along the path) from the tread
// beside it. A longer gap takes the floor line's height; a gap whose two sides are one surface (within half a riser,
// or on one sloping line: a ramp scanned in sparse lines) is bridged along it. A riser is where the height 3 cm ahead
// differs from the height 3 cm behind by at least 80 % of `minRiser` (at the largest such difference within 6 cm); the
// segments between risers are lines fitted to their samples clear of the risers' faces, and a riser whose two sides
// differ by less than `minRiser` is dropped (smaller steps, door thresholds and cables, stay inside a level segment
// and are cleared by the swing foot's clearance lift). A segment splits, with no riser between its parts, where its
// profile leaves its line by over half a riser with at least 1 m either side (a floor, a ramp, a platform).

#include "walk/reference.h"
#include "walk/walk_points.h"

#include <array>
#include <string>
#include <vector>

namespace host::walkdetail {

struct TerrainConfig {
    double sampleStep = 0.01;  ///< metres of arc between profile samples, [0.005, 0.05]
    double stripAlong = 0.015; ///< metres: half the strip's length along the path, [0.005, 0.05]
    double stripAcross = 0.06; ///< metres: half the strip's width across the path, [0.02, 0.5]
    double minRiser = 0.05;    ///< metres: a height change at least this large between segments is a riser, > 0
    double rampSlopeDeg = 2.0; ///< degrees: a step whose heels differ by a steeper slope is a ramp step, > 0
};

/// One surface along the path: [s0, s1] in arc length (walking direction), its height at s0 and its slope.
struct GroundSegment {
    double s0 = 0, s1 = 0; ///< metres of horizontal arc length
    double z0 = 0;         ///< metres, height at s0 (linear fit)
    double slope = 0;      ///< dz/ds along the walking direction
    bool inferred = false; ///< a tread put back where the scan left none (in a riser of 2-4 usual ones)
    double zAt(double s) const { return z0 + slope * (s - s0); }
    double length() const { return s1 - s0; }
};

struct Terrain {
    std::vector<GroundSegment> segments; ///< in walking order, covering the path without overlap
    /// riserAfter[i]: height change (metres, signed, + up) from segment i to i + 1 when it is a riser, else 0.
    std::vector<double> riserAfter;
    /// The profile itself: heights every `profileStep` metres of arc length from 0 (filtered, gaps filled).
    std::vector<double> profile;
    double profileStep = 0.01;
    /// Index of the segment holding arc length s (the last one whose s0 ≤ s).
    int segmentAt(double s) const;
    /// Whether every segment over [s0, s1] (arc length, metres) slopes by no more than maxSlope (dz/ds): no ramp there.
    bool levelWithin(double s0, double s1, double maxSlope) const;
    /// Ground height at arc length s: the profile, linearly between its samples (a ramp that flattens onto a
    /// landing, an uneven floor); 0 without a profile.
    double heightAt(double s) const;
};

/// Analyses the ground under `floorLine` (the trajectory's floor points, same arc length as the pelvis path).
Terrain analyseTerrain(const TerrainConfig& cfg, const Polyline& floorLine, const WalkPointQuery& ground);

/// Sagittal angles (radians) of the built-in stair gait over one gait cycle of one leg, c ∈ [0, 1) from its foot
/// contact on the new tread: hip flexion, knee flexion, ankle dorsiflexion. Periodic cubic splines through key points
/// placed at the peaks (value and % of cycle) of Camargo et al. (2021), J Biomech 119:110320, 15 healthy adults
/// averaged, risers 10-18 cm; the key points between the peaks are this model's choice (smooth curves that keep the
/// stance knee flexed near 60° at contact in ascent and land the descending foot plantarflexed). `riser` (metres)
/// scales hip and knee flexion by 0.7 + 0.3·|riser|/0.16 (a model choice: both grow with the riser), clamped to
/// [0.6, 1.3].
struct StairGaitCurves {
    std::array<ClampedSpline, 3> up, down; // hip flexion, knee flexion, ankle dorsiflexion
};
const StairGaitCurves& builtInStairGait();
enum class StairJoint { HipFlexion, KneeFlexion, AnkleDorsiflexion };
double stairAngle(bool ascent, StairJoint j, double cycle, double riser);

} // namespace host::walkdetail
