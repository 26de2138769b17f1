// PTX reader (Leica Cyclone's ASCII export): one or more scans, each a header of 10 lines (columns, rows, the scanner's
// registered position and X/Y/Z axes, a 4x4 transform whose last row is the translation) and then columns × rows
// point lines "x y z intensity [r g b]" in the scanner's frame, column after column. A point at exactly 0 0 0 is a
// ray without a return: dropped and counted as "invalid". The points are transformed by the 4x4 (row vectors:
// world = [x y z 1] · M); the header's registered position is the scan's scanner station. The file is read in
// chunks, never whole.
#include "io/read_util.h"
#include "io/scan_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace host {

namespace {

/// Lines of a file read 64 KiB at a time.
class LineReader {
  public:
    explicit LineReader(std::FILE* fp) : m_fp(fp), m_buf(1 << 16) {}

    /// The next line without its '\n' / "\r\n"; false at the end of the file. A line longer than the buffer is
    /// returned in pieces (no valid PTX line is that long; the piece then fails to parse).
    bool next(std::string_view& line) {
        for (;;) {
            const char* start = m_buf.data() + m_pos;
            const void* nl = std::memchr(start, '\n', m_end - m_pos);
            if (nl || (m_eof && m_pos < m_end) || (m_pos == 0 && m_end == m_buf.size())) {
                const size_t len = nl ? size_t(static_cast<const char*>(nl) - start) : m_end - m_pos;
                line = std::string_view(start, len);
                m_pos += len + (nl ? 1 : 0);
                if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
                ++m_line;
                return true;
            }
            if (m_eof) return false;
            std::memmove(m_buf.data(), m_buf.data() + m_pos, m_end - m_pos);
            m_end -= m_pos;
            m_pos = 0;
            const size_t got = std::fread(m_buf.data() + m_end, 1, m_buf.size() - m_end, m_fp);
            m_end += got;
            if (got == 0) m_eof = true;
        }
    }
    size_t lineNumber() const { return m_line; }
    /// Bytes of the file not yet returned as lines (for the count check before any allocation).
    uint64_t remaining(uint64_t fileSize) const {
        const uint64_t read = static_cast<uint64_t>(std::ftell(m_fp));
        return fileSize - read + (m_end - m_pos);
    }

  private:
    std::FILE* m_fp;
    std::vector<char> m_buf;
    size_t m_pos = 0, m_end = 0, m_line = 0;
    bool m_eof = false;
};

} // namespace

Result<RawScan> readPtxRaw(const std::filesystem::path& path) {
    const std::string file = path.string();
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) return Error::badInput(file + ": is a folder, not a file");
    if (!std::filesystem::is_regular_file(path, ec)) return Error::badInput(file + ": no such file");
    const uint64_t fileSize = std::filesystem::file_size(path, ec);
    std::FILE* fp = std::fopen(file.c_str(), "rb");
    if (!fp) return Error::badInput(file + ": cannot open");
    struct Closer {
        std::FILE* f;
        ~Closer() { std::fclose(f); }
    } closer{fp};
    LineReader lines(fp);
    RawScan out;
    out.source = file;
    size_t invalid = 0;
    bool haveColour = false, firstScan = true, intensityAll = true, colourAll = true;
    std::string_view line;
    auto where = [&] { return file + ": line " + std::to_string(lines.lineNumber()); };
    // The numbers of the next non-empty line (false at the end of the file).
    std::vector<double> v;
    auto numbers = [&](bool& eof) -> Status {
        eof = false;
        v.clear();
        while (lines.next(line)) {
            auto f = ioutil::splitFields(line);
            if (f.empty()) continue;
            for (auto s : f) {
                double x = 0;
                if (!ioutil::parseNumber(s, x)) return Error::badInput(where() + ": bad number " + ioutil::quoted(s));
                v.push_back(x);
            }
            return Ok{};
        }
        eof = true;
        return Ok{};
    };
    for (size_t scan = 0;; ++scan) {
        bool eof = false;
        WS_TRY(numbers(eof));
        if (eof) break;
        const std::string header = file + ": scan " + std::to_string(scan) + " header";
        // columns, rows
        if (v.size() != 1 || v[0] < 0 || v[0] != std::floor(v[0]))
            return Error::badInput(where() + ": expected the scan's column count (scan " + std::to_string(scan) + ")");
        const double columns = v[0];
        WS_TRY(numbers(eof));
        if (eof || v.size() != 1 || v[0] < 0 || v[0] != std::floor(v[0]))
            return Error::badInput(where() + ": expected the scan's row count (scan " + std::to_string(scan) + ")");
        const double rows = v[0];
        double head[4][3], m[4][4];
        for (int r = 0; r < 4; ++r) {
            WS_TRY(numbers(eof));
            if (eof || v.size() != 3)
                return Error::badInput(where() + ": " + header + ": expected 3 numbers (scanner position, axes)");
            for (int c = 0; c < 3; ++c) head[r][c] = v[size_t(c)];
        }
        for (int r = 0; r < 4; ++r) {
            WS_TRY(numbers(eof));
            if (eof || v.size() != 4)
                return Error::badInput(where() + ": " + header + ": expected 4 numbers (a row of the 4x4 transform)");
            for (int c = 0; c < 4; ++c) m[r][c] = v[size_t(c)];
        }
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 3; ++c)
                if (!std::isfinite(head[r][c])) return Error::badInput(header + ": a non-finite number");
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c)
                if (!std::isfinite(m[r][c])) return Error::badInput(header + ": a non-finite transform entry");
        if (m[0][3] != 0 || m[1][3] != 0 || m[2][3] != 0 || m[3][3] != 1)
            return Error::badInput(header + ": the transform's last column must be 0 0 0 1 (translation in the last "
                                            "row)");
        const double points = columns * rows;
        // Each point line is at least "0 0 0 0\n": 8 bytes.
        WS_TRY(ioutil::checkCount(file, "points in scan " + std::to_string(scan), points, 8,
                                  static_cast<size_t>(lines.remaining(fileSize))));
        if (out.stations.size() >= 65534) return Error::badInput(file + ": more than 65534 scans");
        const uint16_t station = static_cast<uint16_t>(out.stations.size());
        out.stations.emplace_back(head[0][0], head[0][1], head[0][2]);
        const size_t n = static_cast<size_t>(points);
        out.xyz.reserve(out.xyz.size() + n);
        out.stationOfPoint.reserve(out.stationOfPoint.size() + n);
        for (size_t i = 0; i < n; ++i) {
            WS_TRY(numbers(eof));
            if (eof)
                return Error::badInput(file + ": scan " + std::to_string(scan) + " ends after " + std::to_string(i) +
                                       " of " + std::to_string(n) + " points (" + std::to_string(size_t(columns)) +
                                       " columns × " + std::to_string(size_t(rows)) + " rows)");
            if (v.size() != 3 && v.size() != 4 && v.size() != 7)
                return Error::badInput(where() + ": a point has x y z [intensity [r g b]], got " +
                                       std::to_string(v.size()) + " numbers");
            const bool hasI = v.size() >= 4, hasC = v.size() == 7;
            if (firstScan && i == 0) haveColour = hasC;
            intensityAll = intensityAll && hasI;
            colourAll = colourAll && hasC == haveColour;
            if (v[0] == 0 && v[1] == 0 && v[2] == 0) {
                ++invalid;
                continue;
            }
            const double x = v[0], y = v[1], z = v[2];
            out.xyz.emplace_back(x * m[0][0] + y * m[1][0] + z * m[2][0] + m[3][0],
                                 x * m[0][1] + y * m[1][1] + z * m[2][1] + m[3][1],
                                 x * m[0][2] + y * m[1][2] + z * m[2][2] + m[3][2]);
            // Saturating casts: a float out of range or a NaN cast plainly would be undefined.
            constexpr double FMAX = double(std::numeric_limits<float>::max());
            out.intensity.push_back(hasI ? static_cast<float>(std::isnan(v[3]) ? 0.0 : std::clamp(v[3], -FMAX, FMAX))
                                         : 0.0f);
            if (hasC) {
                glm::u8vec3 c;
                for (int k = 0; k < 3; ++k) {
                    const double ch = v[size_t(4 + k)];
                    c[k] = static_cast<uint8_t>(ch > 0 ? (ch < 255 ? ch : 255.0) : 0.0);
                }
                out.colour.push_back(c);
            } else {
                out.colour.emplace_back(0);
            }
            out.stationOfPoint.push_back(station);
        }
        firstScan = false;
    }
    if (out.stations.empty()) return Error::badInput(file + ": empty file (no PTX scan header)");
    if (!intensityAll) out.intensity.clear();
    if (!colourAll || !haveColour) out.colour.clear();
    if (invalid) out.dropped["invalid"] = invalid;
    return out;
}

} // namespace host
