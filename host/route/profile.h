#pragma once
// Who walks: an ability profile (what the subject can pass) and a preference (how candidate paths are weighed).

#include "core/result.h"

#include <filesystem>
#include <string>
#include <vector>

namespace host {

struct AbilityProfile {
    std::string name = "adult";
    double maxStepUp = 0.20;       ///< metres, the highest single step the subject climbs, [0, 0.5]
    double maxStepDown = 0.20;     ///< metres, [0, 0.5]
    double minPassageWidth = 0.60; ///< metres, the narrowest passage the subject fits through, [0.2, 3]
    bool mayUseStairs = true;
    double maxSlopeDeg = 15;     ///< degrees, the steepest ramp the subject takes, [0, 45]
    double walkingSpeed = 1.3;   ///< metres/second, (0, 3]
    double bodyHalfWidth = 0.25; ///< metres, used for the trajectory's wall clearance, [0.1, 0.8]
    bool stairStepTo = false;    ///< takes stairs step-to (both feet on each tread), not one foot per tread
};

/// Built-in profiles: "adult" (unimpaired adult), "elderly" (lower steps, slower, wider berth, gentle slopes, stairs
/// step-to),
/// "wheelchair" (no stairs, thresholds of at most 2 cm, 0.80 m passages, slopes up to 1:12 ≈ 4.8°).
std::vector<AbilityProfile> builtinProfiles();

/// A built-in profile by name, or a JSON file with any of the fields above (missing fields keep the adult default;
/// slopes in degrees as "max_slope_deg"). Errors name the profile or the file and the field.
Result<AbilityProfile> loadProfile(const std::string& nameOrFile);

/// Weights of the path cost terms (see route.h): cost = Σ weight_i · term_i.
struct PreferenceWeights {
    std::string name = "shortest";
    double length = 1.0;   ///< per metre
    double turns = 0.0;    ///< per radian of heading change
    double narrow = 0.0;   ///< per metre walked, times 1/clearance (m⁻¹)
    double stairs = 0.0;   ///< per metre on stairs
    double barriers = 0.0; ///< per barrier crossed
    /// Per m⁻¹ of 1 / (the path's narrowest passage width). When positive, the first candidates are searched among
    /// the paths of the largest possible narrowest width (a widest path), so a wider door wins over a shorter way.
    double narrowest = 0.0;
};

/// "shortest", "fewest-turns", "widest" (length 1, narrowest 100), "avoid-stairs", or explicit weights
/// "length=1,turns=0.5,narrow=0,stairs=2,barriers=1,narrowest=0" (any subset, non-negative).
Result<PreferenceWeights> parsePreference(const std::string& text);

} // namespace host
