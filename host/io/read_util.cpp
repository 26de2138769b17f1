#include "io/read_util.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>

namespace host::ioutil {

Result<std::vector<uint8_t>> readFile(const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
        return Error::badInput(path.string() + ": no such file");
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
        while (i < n && !(line[i] == ' ' || line[i] == '\t' || line[i] == ',' || line[i] == '\r' || line[i] == ';')) ++i;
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
    case Scalar::I8: case Scalar::U8: return 1;
    case Scalar::I16: case Scalar::U16: return 2;
    case Scalar::I32: case Scalar::U32: case Scalar::F32: return 4;
    case Scalar::I64: case Scalar::U64: case Scalar::F64: return 8;
    }
    return 0;
}

double loadAsDouble(const uint8_t* p, Scalar s, bool be) {
    switch (s) {
    case Scalar::I8: return static_cast<double>(static_cast<int8_t>(*p));
    case Scalar::U8: return static_cast<double>(*p);
    case Scalar::I16: return static_cast<double>(loadScalar<int16_t>(p, be));
    case Scalar::U16: return static_cast<double>(loadScalar<uint16_t>(p, be));
    case Scalar::I32: return static_cast<double>(loadScalar<int32_t>(p, be));
    case Scalar::U32: return static_cast<double>(loadScalar<uint32_t>(p, be));
    case Scalar::I64: return static_cast<double>(loadScalar<int64_t>(p, be));
    case Scalar::U64: return static_cast<double>(loadScalar<uint64_t>(p, be));
    case Scalar::F32: return static_cast<double>(loadScalar<float>(p, be));
    case Scalar::F64: return loadScalar<double>(p, be);
    }
    return 0;
}

std::string lower(std::string_view s) {
    std::string out(s);
    for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

} // namespace host::ioutil
