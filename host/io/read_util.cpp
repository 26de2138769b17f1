#include "io/read_util.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

namespace host::ioutil {

Result<std::vector<uint8_t>> readFile(const std::filesystem::path& path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) return Error::badInput(path.string() + ": is a folder, not a file");
    if (!std::filesystem::is_regular_file(path, ec)) return Error::badInput(path.string() + ": no such file");
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error::badInput(path.string() + ": cannot open");
    in.seekg(0, std::ios::end);
    const auto size = static_cast<std::streamoff>(in.tellg());
    if (size < 0) return Error::runtime(path.string() + ": cannot read its size");
    in.seekg(0, std::ios::beg);
    std::vector<uint8_t> buf(static_cast<size_t>(size));
    if (size > 0 && !in.read(reinterpret_cast<char*>(buf.data()), size))
        return Error::runtime(path.string() + ": read failed");
    return buf;
}

std::vector<std::string_view> splitFields(std::string_view line) {
    std::vector<std::string_view> out;
    size_t i = 0;
    const size_t n = line.size();
    while (i < n) {
        while (i < n && (line[i] == ' ' || line[i] == '\t' || line[i] == ',' || line[i] == '\r' || line[i] == ';')) ++i;
        size_t start = i;
        while (i < n && !(line[i] == ' ' || line[i] == '\t' || line[i] == ',' || line[i] == '\r' || line[i] == ';'))
            ++i;
        if (i > start) out.push_back(line.substr(start, i - start));
    }
    return out;
}

bool parseNumber(std::string_view s, double& out) {
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    if (ec == std::errc::result_out_of_range && ptr == s.data() + s.size()) {
        // 1e999 and the like: an overflow is an infinite coordinate, counted and dropped like "inf".
        out = (s.front() == '-') ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
        return true;
    }
    return !s.empty() && ec == std::errc() && ptr == s.data() + s.size();
}

bool nextLine(const std::vector<uint8_t>& buf, size_t& pos, std::string_view& line) {
    if (pos >= buf.size()) return false;
    const char* base = reinterpret_cast<const char*>(buf.data());
    const void* nl = std::memchr(base + pos, '\n', buf.size() - pos);
    size_t end = nl ? static_cast<size_t>(static_cast<const char*>(nl) - base) : buf.size();
    line = std::string_view(base + pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = nl ? end + 1 : buf.size();
    return true;
}

size_t scalarSize(Scalar s) {
    switch (s) {
    case Scalar::I8:
    case Scalar::U8:
        return 1;
    case Scalar::I16:
    case Scalar::U16:
        return 2;
    case Scalar::I32:
    case Scalar::U32:
    case Scalar::F32:
        return 4;
    case Scalar::I64:
    case Scalar::U64:
    case Scalar::F64:
        return 8;
    }
    return 0;
}

std::string lower(std::string_view s) {
    std::string out(s);
    for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

Status checkCount(const std::string& file, const std::string& what, double count, size_t minBytes, size_t available) {
    const double most = double(available) / double(minBytes ? minBytes : 1);
    if (count >= 0 && count <= most) return Ok{};
    char claimed[64];
    std::snprintf(claimed, sizeof claimed, "%.15g", count);
    return Error::badInput(file + ": the header says " + claimed + " " + what + ", but the " +
                           std::to_string(available) + " bytes that follow hold at most " +
                           std::to_string(static_cast<uint64_t>(most)) + " (" + std::to_string(minBytes) +
                           " bytes each); a truncated file or a wrong count");
}

std::string float32PrecisionWarning(const std::string& file, double maxAbs) {
    if (!(maxAbs > 0) || !std::isfinite(maxAbs)) return {};
    const double spacing = std::ldexp(1.0, std::ilogb(maxAbs) - 23); // float32: 24 significant bits
    if (spacing <= 1e-3) return {};
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  ": coordinates reach %.0f m from 0 but are stored as float32, which resolves only %.3g m there "
                  "(coarser than 1 mm: walk surfaces may be lost); store them as double or near 0",
                  maxAbs, spacing);
    return file + buf;
}

std::string farViewpointWarning(const std::string& file, const glm::dvec3& v, const std::vector<glm::dvec3>& xyz) {
    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (const auto& p : xyz)
        if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
            for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
    return farViewpointWarning(file, v, lo, hi);
}

std::string farViewpointWarning(const std::string& file, const glm::dvec3& v, const glm::dvec3& lo,
                                const glm::dvec3& hi) {
    if (!std::isfinite(lo.x)) return {};
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
        const double d = std::max({lo[a] - v[a], 0.0, v[a] - hi[a]});
        d2 += d * d;
    }
    if (d2 <= 1e6) return {};
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  ": VIEWPOINT %g %g %g lies %.0f m from every point (PCL writes 0 0 0 when the scanner position is "
                  "unknown); ignored, give the scanner position with --origin SCAN=X,Y,Z",
                  v.x, v.y, v.z, std::sqrt(d2));
    return file + buf;
}

Result<ByteStream> ByteStream::open(const std::filesystem::path& path, size_t window) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) return Error::badInput(path.string() + ": is a folder, not a file");
    if (!std::filesystem::is_regular_file(path, ec)) return Error::badInput(path.string() + ": no such file");
    const auto size = std::filesystem::file_size(path, ec);
    if (ec) return Error::runtime(path.string() + ": cannot read its size");
    ByteStream s;
    s.m_file.reset(std::fopen(path.c_str(), "rb"));
    if (!s.m_file) return Error::badInput(path.string() + ": cannot open");
    s.m_size = size;
    // No larger than the file (and a byte, so the window never fills at its end): a small file costs no 4 MB.
    s.m_buf.resize(std::max<size_t>(std::min<size_t>(window, size_t(size) + 1), 4096));
    return s;
}

bool ByteStream::refill(size_t want) {
    if (m_pos > 0) { // keep the unread bytes at the front
        std::memmove(m_buf.data(), m_buf.data() + m_pos, m_end - m_pos);
        m_base += m_pos;
        m_end -= m_pos;
        m_pos = 0;
    }
    if (m_buf.size() < want) m_buf.resize(std::max(want, 2 * m_buf.size()));
    if (m_end == m_buf.size()) m_buf.resize(2 * m_buf.size()); // a line longer than the window
    const size_t got = std::fread(m_buf.data() + m_end, 1, m_buf.size() - m_end, m_file.get());
    if (got == 0 && std::ferror(m_file.get())) m_failed = true;
    m_end += got;
    return got > 0;
}

bool ByteStream::ensure(size_t n) {
    while (available() < n)
        if (!refill(n)) return false;
    return true;
}

bool ByteStream::skip(uint64_t n) {
    while (n > available()) {
        n -= available();
        m_pos = m_end;
        if (!refill(0)) return false;
    }
    m_pos += size_t(n);
    return true;
}

bool ByteStream::nextLine(std::string_view& line) {
    size_t searched = 0;
    for (;;) {
        const char* base = reinterpret_cast<const char*>(m_buf.data() + m_pos);
        const void* nl = std::memchr(base + searched, '\n', available() - searched);
        if (nl) {
            const size_t len = size_t(static_cast<const char*>(nl) - base);
            line = std::string_view(base, len);
            m_pos += len + 1;
            break;
        }
        searched = available();
        if (!refill(0)) {
            if (available() == 0) return false;
            line = std::string_view(reinterpret_cast<const char*>(m_buf.data() + m_pos), available());
            m_pos = m_end;
            break;
        }
    }
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return true;
}

std::string quoted(std::string_view s, size_t max) {
    std::string out = "'";
    static const char* HEX = "0123456789abcdef";
    for (size_t i = 0; i < s.size(); ++i) {
        if (i == max) {
            out += "...";
            break;
        }
        const auto c = static_cast<unsigned char>(s[i]);
        if (c >= 0x20 && c < 0x7f && c != '\\') {
            out += char(c);
        } else {
            out += "\\x";
            out += HEX[c >> 4];
            out += HEX[c & 15];
        }
    }
    return out + "'";
}

} // namespace host::ioutil
