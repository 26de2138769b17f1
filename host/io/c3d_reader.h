#pragma once
// C3D reader (https://www.c3d.org): Intel, DEC (VAX) and MIPS (SGI, big-endian) processor formats, integer and
// floating-point data. Delivers the POINT markers (metres, +Z up as in gait labs), model outputs stored as points
// whose values are angles (LHipAngles, LKneeAngles, ...; radians), the EVENT group (contexts, labels, times) and the
// subject parameters of the PROCESSING / SUBJECTS groups (Height, Bodymass, LLegLength, knee and ankle widths, marker
// diameter; millimetres converted to metres). Analog channels are not read.

#include "core/result.h"
#include "io/clip.h"

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace host {

/// One parameter of a C3D file, decoded to numbers or strings.
struct C3dParameter {
    int type = 0; ///< -1 char, 1 byte, 2 int16, 4 float
    std::vector<int> dims;
    std::vector<double> numbers;      ///< numeric types
    std::vector<std::string> strings; ///< char type: one string per column (first dimension), right-trimmed
};

/// The parameter section: "GROUP:PARAM" (upper case) → value.
using C3dParameters = std::map<std::string, C3dParameter>;

enum class C3dProcessor { Intel, Dec, Mips };

struct C3dFile {
    Clip clip; ///< markers, angle outputs, events, subject; no skeleton
    C3dParameters parameters;
    C3dProcessor processor = C3dProcessor::Intel;
    double pointScale = 0;  ///< POINT:SCALE (negative: floating-point data)
    int firstFrame = 1;     ///< the header's first frame number (1-based)
    std::string pointUnits; ///< POINT:UNITS, e.g. "mm"
};

/// Reads a C3D file. Errors (BadInput) name the file and the problem: not a C3D file, a parameter block that does not
/// parse (bad key byte, unknown processor type, a parameter running past its block), missing POINT parameters, a data
/// section shorter than the frames declared.
Result<C3dFile> readC3d(const std::filesystem::path& path);

/// Parses C3D bytes; `sourceName` names them in errors.
Result<C3dFile> parseC3d(const std::vector<uint8_t>& bytes, const std::string& sourceName);

} // namespace host
