#pragma once
// BVH writer for skeleton clips (Clip with joints): the conventional Y-up file that Blender's importer opens, with
// the root's six channels (position, then Z X Y rotation) and three rotation channels (Z X Y) per joint.
// readBvh of the written file gives back the same local transforms (to the printed precision, 1e-6).

#include "core/result.h"
#include "io/clip.h"

#include <filesystem>
#include <ostream>

namespace host {

struct BvhWriteConfig {
    double unitScale = 1.0; ///< metres per file unit (1: metres, 0.01: centimetres). Limits: (0, 1000].
    bool yUp = true;        ///< write the conventional +Y up (the reader's default); false keeps +Z up
    int decimals = 6;       ///< digits after the point for positions (file units) and angles (degrees), 1..12
};

/// Writes a skeleton clip. Errors: BadInput for a clip without joints or frames, Runtime when the file cannot be
/// written.
Status writeBvh(const std::filesystem::path& path, const Clip& clip, const BvhWriteConfig& cfg = {});
Status writeBvh(std::ostream& out, const Clip& clip, const BvhWriteConfig& cfg = {});

} // namespace host
