#pragma once
// Small helpers shared by the scan readers (internal to host/io): whole-file reads, byte-order aware scalar reads,
// header line splitting and strict number parsing.

#include "core/result.h"

#include <glm/vec3.hpp>

#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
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
/// The value at p as a double (inline: the binary readers call it per value).
inline double loadAsDouble(const uint8_t* p, Scalar s, bool be) {
    switch (s) {
    case Scalar::I8:
        return static_cast<double>(static_cast<int8_t>(*p));
    case Scalar::U8:
        return static_cast<double>(*p);
    case Scalar::I16:
        return static_cast<double>(loadScalar<int16_t>(p, be));
    case Scalar::U16:
        return static_cast<double>(loadScalar<uint16_t>(p, be));
    case Scalar::I32:
        return static_cast<double>(loadScalar<int32_t>(p, be));
    case Scalar::U32:
        return static_cast<double>(loadScalar<uint32_t>(p, be));
    case Scalar::I64:
        return static_cast<double>(loadScalar<int64_t>(p, be));
    case Scalar::U64:
        return static_cast<double>(loadScalar<uint64_t>(p, be));
    case Scalar::F32:
        return static_cast<double>(loadScalar<float>(p, be));
    case Scalar::F64:
        return loadScalar<double>(p, be);
    }
    return 0;
}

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
/// The same from the bounding box [lo, hi] of the finite points (lo.x infinite: no finite point), for a streamed read.
std::string farViewpointWarning(const std::string& file, const glm::dvec3& viewpoint, const glm::dvec3& lo,
                                const glm::dvec3& hi);

/// A file read forward through a window of bytes, refilled as the cursor moves: the streaming readers' way to their
/// bytes, so that a file of any size is read in the memory of its window. Errors name the file.
class ByteStream {
  public:
    /// Opens `path` with a window of `window` bytes (grown where one ensure() asks for more).
    static Result<ByteStream> open(const std::filesystem::path& path, size_t window = size_t(1) << 22);

    uint64_t size() const { return m_size; }           ///< of the file
    uint64_t offset() const { return m_base + m_pos; } ///< of the cursor
    const uint8_t* data() const { return m_buf.data() + m_pos; }
    size_t available() const { return m_end - m_pos; } ///< bytes readable at data()
    /// Makes at least n bytes from the cursor readable at data(); false where the file ends first.
    bool ensure(size_t n);
    void advance(size_t n) { m_pos += n; } ///< n ≤ available()
    /// Moves the cursor n bytes on; false where the file ends first.
    bool skip(uint64_t n);
    /// The next line without '\n' and '\r', as ioutil::nextLine; valid until the next call. False at the end.
    bool nextLine(std::string_view& line);
    /// True once a read from the file failed (not at its end): the bytes after are missing.
    bool failed() const { return m_failed; }

  private:
    struct Close {
        void operator()(std::FILE* f) const { std::fclose(f); }
    };
    std::unique_ptr<std::FILE, Close> m_file;
    std::vector<uint8_t> m_buf;
    uint64_t m_size = 0, m_base = 0; ///< file offset of m_buf[0]
    size_t m_pos = 0, m_end = 0;
    bool m_failed = false;
    bool refill(size_t want); ///< keeps [m_pos, m_end), reads more; false when nothing more came
};

/// `s` quoted for an error message: printable ASCII as is, anything else (control characters, escape sequences, raw
/// bytes) as \xHH, cut to `max` characters with "..." so that a binary file never floods the terminal.
std::string quoted(std::string_view s, size_t max = 80);

} // namespace host::ioutil
