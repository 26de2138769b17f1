#pragma once
// How joint angles change with walking speed, from the normative curves of Schwartz, Rozumalski & Trost (2008), "The
// effect of walking speed on the gait of typically developing children", J Biomech 41(8):1639–1650: mean curves over
// the gait cycle for five speed groups (very slow, slow, free, fast, very fast). Each group's curve is first
// registered to the free group's timing (piecewise linear in time between the cycle's events: contact, opposite
// foot-off, opposite contact at 50 %, own foot-off, next contact), so that the groups' shift of foot-off (68 % very
// slow to 56 % very fast) does not show as large opposite changes either side of it; then per joint and per 2 % of the
// cycle, the slope of a least-squares line through the five registered group means against the groups'
// dimensionless speeds v* = v / sqrt(g·L) (L the leg length): degrees per unit of v*, at the events' timing. A walk
// at another speed than its clip's changes the clip's angles by slope × Δv* (walk/reference.cpp).
//
// The groups' dimensionless speeds are not in the shared files. Schwartz et al. group the trials by the free-speed
// distribution of v*: free within one SD of its mean, slow and fast between one and three SD below and above it,
// very slow and very fast beyond three SD (the grouping as M. Bicer's dimensionless-speed analysis of synthetic gait
// data applies it, citing the paper and Hof 1996, "Scaling gait data to body size", Gait Posture 3:222). The bounds
// used here, v* = 0.227, 0.363, 0.500 and 0.636 (free mean 0.43, SD 0.068), are the paper's as quoted from memory of
// its abstract and could not be checked against the paper here; they agree with the stance phase the groups show (own
// foot-off 62 % slow, 58 % fast over 4 SD = 0.27 of v*: 15 % per unit, against 10 % per unit from Kirtley, Whittle &
// Jefferson 1985, J Biomed Eng 7:282, stance = 64.2 % − 3.5 %·v [m/s], at an adult leg of 0.9 m). Each group stands at
// the middle of its band; the open-ended very slow and very fast groups half an SD beyond their bound
// (SCHWARTZ_GROUP_SPEED).

#include "core/result.h"

#include <array>
#include <filesystem>

namespace host {

/// The joints the norms give, in the DHM's sign conventions (flexion, abduction, internal rotation, knee flexion,
/// dorsiflexion positive; the files' adduction is turned to abduction).
enum class NormJoint { HipFlexion, HipAbduction, HipRotation, KneeFlexion, AnkleDorsiflexion };
constexpr int NORM_JOINTS = 5;
constexpr int NORM_SAMPLES = 51; ///< 0, 2, …, 100 % of the gait cycle (0: the own foot's initial contact)

/// Dimensionless speeds of the five groups (very slow … very fast), see above.
constexpr std::array<double, 5> SCHWARTZ_GROUP_SPEED = {0.193, 0.295, 0.4315, 0.568, 0.670};
/// The groups' own and opposite foot-off, % of the cycle (Schwartz et al. 2008, as the data README gives them).
constexpr std::array<double, 5> SCHWARTZ_GROUP_FOOT_OFF = {68, 62, 59, 58, 56};
constexpr std::array<double, 5> SCHWARTZ_GROUP_OPPOSITE_FOOT_OFF = {18, 12, 10, 8, 7};

struct SpeedNorms {
    /// Degrees per unit of dimensionless speed, [joint][sample], at the free group's event timing.
    std::array<std::array<double, NORM_SAMPLES>, NORM_JOINTS> slopeDeg{};
    /// The own foot-off's change, fraction of the cycle per unit of dimensionless speed (negative: faster walking
    /// stands shorter).
    double footOffSlope = 0;
    /// slopeDeg at a cycle phase in [0, 1] (periodic, linear between samples).
    double slopeAt(NormJoint j, double cyclePhase) const;
};

/// Reads the Schwartz 2008 files of `dir` (AHip_FlexExt.txt, AHip_AddAbd.txt, AHip_IntExt.txt, AKnee_FlexExt.txt,
/// AAnkle_DfPf.txt: 51 rows of 16 tab-separated numbers) and fits the slopes. BadInput naming the file and the line:
/// a missing file, a row that is not 16 numbers, not 51 rows, a % column that is not 0, 2, …, 100.
Result<SpeedNorms> fitSpeedNorms(const std::filesystem::path& dir);

/// The slopes fitted from the shared data's norms/schwartz2008 (fitSpeedNorms), built into the library so that a walk
/// needs no data folder; a data test checks them against the files.
const SpeedNorms& builtinSpeedNorms();

/// v / sqrt(g·L): speed in m/s, leg length in metres (> 0).
double dimensionlessSpeed(double speed, double legLength);

} // namespace host
