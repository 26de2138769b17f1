#pragma once
// Small helpers shared by the scan readers (internal to host/io): whole-file reads, byte-order aware scalar reads,
// header line splitting and strict number parsing.

#include "core/result.h"

#include <glm/vec3.hpp>

#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace host::ioutil {

/// The whole file; errors name it. An empty file is returned as an empty buffer.
Result<std::vector<uint8_t>> readFile(const std::filesystem::path& path);

/// Splits on spaces, tabs, commas and a trailing '\r'.
std::vector<std::string_view> splitFields(std::string_view line);

/// Strict finite-or-not double parse (accepts "nan", "inf" so readers can count them as dropped).
bool parseNumber(std::string_view s, double& out);

/// Reads the next line (without '\n' and '\r') starting at `pos`; false at end of buffer.
bool nextLine(const std::vector<uint8_t>& buf, size_t& pos, std::string_view& line);

template <class T> T loadScalar(const uint8_t* p, bool bigEndian) {
    T v;
    if (bigEndian == (std::endian::native == std::endian::big)) {
        std::memcpy(&v, p, sizeof(T));
    } else {
        uint8_t tmp[sizeof(T)];
        for (size_t i = 0; i < sizeof(T); ++i) tmp[i] = p[sizeof(T) - 1 - i];
        std::memcpy(&v, tmp, sizeof(T));
    }
    return v;
}

/// Scalar types shared by PLY and PCD headers.
enum class Scalar { I8, U8, I16, U16, I32, U32, I64, U64, F32, F64 };
size_t scalarSize(Scalar s);
double loadAsDouble(const uint8_t* p, Scalar s, bool bigEndian);

std::string lower(std::string_view s);

/// `count` records of at least `minBytes` each (header counts, before any allocation) must fit in `available` bytes.
/// BadInput otherwise, naming the file, what the header claims and what the bytes can hold. `count` is a double so that
/// a count line such as 1e30 is refused rather than converted.
Status checkCount(const std::string& file, const std::string& what, double count, size_t minBytes, size_t available);

/// A warning when coordinates stored as float32 and reaching `maxAbs` metres from 0 resolve less than 1 mm (empty
/// otherwise): names the file, the magnitude and the spacing left.
std::string float32PrecisionWarning(const std::string& file, double maxAbs);

/// A warning when a scanner viewpoint lies more than 1 km from the bounding box of the finite points (empty
/// otherwise: the viewpoint is used). Names the file, the viewpoint and the distance.
std::string farViewpointWarning(const std::string& file, const glm::dvec3& viewpoint,
                                const std::vector<glm::dvec3>& xyz);

/// `s` quoted for an error message: printable ASCII as is, anything else (control characters, escape sequences, raw
/// bytes) as \xHH, cut to `max` characters with "..." so that a binary file never floods the terminal.
std::string quoted(std::string_view s, size_t max = 80);

} // namespace host::ioutil
