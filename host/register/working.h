// The registration's working state shared by its orchestration (register.cpp) and the agreement of all the scans
// at once (joint.cpp). Internal to host/register.
#pragma once

#include "register/register.h"

#include <optional>
#include <string>
#include <vector>

namespace host {
class Context;
} // namespace host

namespace host::register_detail {

/// The working frame is the reference scan's local frame (relative to its origin), levelled. A scan's working
/// transform maps its own local points (relative to its origin) into it.
struct Working {
    ScanSample sample;
    std::optional<Levelling> level;
    std::string levelError;
    std::string refusal;     ///< why the agreement of all the scans (jointScans) refused it
    glm::dmat4 pre{1.0};     ///< levelled about its centroid, where its file put it: the prior hypothesis
    glm::dvec3 pivot{0.0};   ///< its centroid there
    glm::dmat4 current{1.0}; ///< the registered transform, once registered
    bool registered = false;
};

/// Phase timers summed over the scans, added to the context once each.
struct PhaseClock {
    double sample = 0, level = 0, coarse = 0, icp = 0, refine = 0;
};

/// 2. With approximate poses: every scan's pose agreed with all the others at once (joint.cpp). Sets each live scan's
/// `current` and `registered`, and `refusal` where the scans agree on no place for it.
Status jointScans(Context& ctx, const RegisterConfig& cfg, std::vector<Working>& work, PhaseClock& clock);

} // namespace host::register_detail
