#pragma once
// E57 (ASTM E2807) files: what a file declares (readE57Info), and a writer of one scan per scanner station.
// The reader of points is readE57Raw (io/scan_reader.h); design notes in docs/design/e57.md.
//
// Read: every data3D of the file is one scan with its pose (quaternion + translation) applied; cartesian or spherical
// coordinates; Float (single, double), ScaledInteger and Integer fields, bit-packed as the standard's bitPackCodec
// lays them out; the CRC-32C of every page read is checked. Points whose cartesianInvalidState or
// sphericalInvalidState is not 0 are dropped and counted (ReadReport::dropped["invalid"]). Intensity is scaled to
// [0, 1] and colour to 0-255 by the data3D's intensityLimits / colorLimits (else the field's declared range); both are
// kept when every data3D has them. With a pose on any data3D, each data3D is a scanner station at its translation.
// The file is read page window by page window, never whole; memory grows with the records decoded, and a record
// count that the binary section's bytes cannot hold is refused before anything is allocated.
//
// Errors (BadInput, naming the file and where): no E57 signature, a header that disagrees with the file's length, a
// bad page CRC (the page and its byte range), XML that does not parse, a compressed-vector section whose header or
// packets are broken, a prototype without coordinates or with String fields, a file with no data3D or no records.

#include "core/result.h"

#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_precision.hpp>
#include <glm/vec3.hpp>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace host {

/// A data3D's pose: world = rotation * local + translation (metres).
struct E57Pose {
    glm::dquat rotation{1.0, 0.0, 0.0, 0.0}; ///< unit quaternion (w, x, y, z)
    glm::dvec3 translation{0.0};
};

/// What one data3D declares in the file's XML (nothing of its binary section is read).
struct E57ScanInfo {
    std::string name; ///< empty when the file gives none
    std::string guid;
    uint64_t recordCount = 0;                       ///< the points' CompressedVector recordCount
    std::optional<glm::dvec3> boundsMin, boundsMax; ///< cartesianBounds, when given
    std::optional<E57Pose> pose;
    std::vector<std::string> fields; ///< the prototype's fields in bytestream order ("cartesianX", "colorRed", ...)
    bool spherical = false;          ///< coordinates are sphericalRange/Azimuth/Elevation (else cartesianX/Y/Z)
};

/// The data3D list of an E57 file (the header and the XML section, CRC-checked). Errors as for the reader.
Result<std::vector<E57ScanInfo>> readE57Info(const std::filesystem::path& path);

/// One scan to write: points in its own (scanner) frame and the pose that places it.
struct E57WriteScan {
    std::string name;
    E57Pose pose;
    std::vector<glm::dvec3> xyz;     ///< metres, scanner frame
    std::vector<float> intensity;    ///< empty, or one per point in [0, 1]
    std::vector<glm::u8vec3> colour; ///< empty, or one per point
    /// Empty, or the cartesianInvalidState (sphericalInvalidState) of each point: 0 valid, 1 direction only, 2 no
    /// return. Scanners export rays without a return this way; readers drop them.
    std::vector<uint8_t> invalidState;
};

struct E57WriteOptions {
    enum class Encoding {
        Float32,       ///< cartesianX/Y/Z as single-precision floats (what float clouds hold exactly)
        Float64,       ///< double-precision floats
        ScaledInteger, ///< integers of `resolution` metres, bit-packed to the scan's extent
    };
    Encoding encoding = Encoding::Float64;
    double resolution = 1e-4; ///< ScaledInteger: metres per integer step (> 0)
    bool spherical = false;   ///< write sphericalRange/Azimuth/Elevation instead of cartesianX/Y/Z
};

/// Writes an E57 file scan by scan: the binary section of each scan as it is added, the XML and the header at
/// finish(). A file that was not finished is not a valid E57 file (its header is zero). CloudCompare and
/// libE57Format read what it writes.
class E57Writer {
  public:
    static Result<E57Writer> create(const std::filesystem::path& path, const E57WriteOptions& options = {});
    E57Writer(E57Writer&&) noexcept;
    E57Writer& operator=(E57Writer&&) noexcept;
    ~E57Writer();

    /// Appends one data3D. Errors: non-finite coordinates or pose, optional arrays of the wrong size (BadInput),
    /// write failures (Runtime).
    Status addScan(const E57WriteScan& scan);
    /// Writes the XML section and the header, and closes the file.
    Status finish();

  private:
    struct Impl;
    explicit E57Writer(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> m_impl;
};

} // namespace host
