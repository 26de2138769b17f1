#pragma once
// BVH (Biovision hierarchy) reader: any hierarchy, any rotation-channel order, any unit, Y-up or Z-up files.
// The clip comes out in walkscan's frame (metres, +Z up). Position channels replace the joint's offset, as Blender and
// MotionBuilder read them (the Bandai Namco files animate every joint's translation this way).

#include "core/result.h"
#include "io/clip.h"

#include <filesystem>
#include <string_view>

namespace host {

enum class BvhUpAxis { Auto, Y, Z };

struct BvhReadConfig {
    /// Metres per file unit; 0 picks one of m, dm, cm, mm, inch, foot or the CMU unit (inch/0.45) so that the posed
    /// skeleton's height comes closest to 1.6 m. Limits: 0 or (0, 1000].
    double unitScale = 0;
    /// The file's up axis. Y is the BVH convention; Auto takes the axis along which the posed skeleton is longest.
    BvhUpAxis upAxis = BvhUpAxis::Y;
    /// Leave out a leading calibration frame (the CMU files start with a T-pose): frame 0 is dropped when some joint
    /// turns by more than 45° between frames 0 and 1 while no joint turns by more than 15° between frames 1 and 2.
    bool dropCalibrationFrame = true;
};

/// Reads a BVH file. Errors (BadInput) name the file, the line and the problem: truncated hierarchy or motion, a
/// channel count that does not match the values on a line, zero frames, unknown channel names, non-numbers.
Result<Clip> readBvh(const std::filesystem::path& path, const BvhReadConfig& cfg = {});

/// Parses BVH text; `sourceName` names the text in errors.
Result<Clip> parseBvh(std::string_view text, const std::string& sourceName, const BvhReadConfig& cfg = {});

} // namespace host
