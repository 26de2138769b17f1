#pragma once
// Writers of small scan files for the reader tests: each format written byte by byte from its specification, so the
// readers are tested against the formats, not against themselves.

#include <glm/vec3.hpp>

#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace scanfiles {

struct Pt {
    glm::dvec3 p;
    float intensity = 0.5f;
    glm::u8vec3 rgb{10, 20, 30};
};

inline void writeText(const std::filesystem::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
}

inline void writeBytes(const std::filesystem::path& path, const std::vector<uint8_t>& bytes) {
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

template <class T> void put(std::vector<uint8_t>& b, T v, bool bigEndian = false) {
    uint8_t tmp[sizeof(T)];
    std::memcpy(tmp, &v, sizeof(T));
    if (bigEndian != (std::endian::native == std::endian::big))
        for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(tmp[i], tmp[sizeof(T) - 1 - i]);
    b.insert(b.end(), tmp, tmp + sizeof(T));
}

inline std::string fmt(double v) {
    std::ostringstream s;
    s.precision(17);
    s << v;
    return s.str();
}

/// PLY with x y z (float or double), an extra "quality" property, intensity and colour; a "face" element follows.
inline std::vector<uint8_t> ply(const std::vector<Pt>& pts, const std::string& format, bool useDouble,
                                long headerCount = -1) {
    const std::string t = useDouble ? "double" : "float";
    std::string h = "ply\nformat " + format + " 1.0\ncomment written by a test\nelement vertex " +
                    std::to_string(headerCount < 0 ? long(pts.size()) : headerCount) + "\nproperty " + t + " x\nproperty " + t +
                    " y\nproperty " + t + " z\nproperty float quality\nproperty float intensity\n"
                    "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                    "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    std::vector<uint8_t> b(h.begin(), h.end());
    if (format == "ascii") {
        std::string body;
        for (const auto& q : pts)
            body += fmt(q.p.x) + " " + fmt(q.p.y) + " " + fmt(q.p.z) + " 7 " + fmt(q.intensity) + " " +
                    std::to_string(q.rgb.r) + " " + std::to_string(q.rgb.g) + " " + std::to_string(q.rgb.b) + "\n";
        body += "3 0 1 2\n";
        b.insert(b.end(), body.begin(), body.end());
        return b;
    }
    const bool be = format == "binary_big_endian";
    for (const auto& q : pts) {
        for (int a = 0; a < 3; ++a) {
            if (useDouble) put<double>(b, q.p[a], be);
            else put<float>(b, static_cast<float>(q.p[a]), be);
        }
        put<float>(b, 7.f, be);
        put<float>(b, q.intensity, be);
        b.push_back(q.rgb.r); b.push_back(q.rgb.g); b.push_back(q.rgb.b);
    }
    b.push_back(3);
    for (int i = 0; i < 3; ++i) put<int32_t>(b, i, be);
    return b;
}

/// An LZF stream made only of literal runs: valid LZF that any decoder must accept.
inline std::vector<uint8_t> lzfLiteral(const std::vector<uint8_t>& raw) {
    std::vector<uint8_t> out;
    for (size_t i = 0; i < raw.size(); i += 32) {
        size_t n = std::min<size_t>(32, raw.size() - i);
        out.push_back(static_cast<uint8_t>(n - 1));
        out.insert(out.end(), raw.begin() + long(i), raw.begin() + long(i + n));
    }
    return out;
}

/// PCD v0.7 with x y z intensity (float) and a viewpoint; data "ascii", "binary" or "binary_compressed".
inline std::vector<uint8_t> pcd(const std::vector<Pt>& pts, const std::string& data, glm::dvec3 viewpoint = {0, 0, 0},
                                long headerCount = -1) {
    const size_t n = headerCount < 0 ? pts.size() : size_t(headerCount);
    std::string h = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\n"
                    "TYPE F F F F\nCOUNT 1 1 1 1\nWIDTH " + std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT " +
                    fmt(viewpoint.x) + " " + fmt(viewpoint.y) + " " + fmt(viewpoint.z) + " 1 0 0 0\nPOINTS " +
                    std::to_string(n) + "\nDATA " + data + "\n";
    std::vector<uint8_t> b(h.begin(), h.end());
    if (data == "ascii") {
        std::string body;
        for (const auto& q : pts) body += fmt(q.p.x) + " " + fmt(q.p.y) + " " + fmt(q.p.z) + " " + fmt(q.intensity) + "\n";
        b.insert(b.end(), body.begin(), body.end());
    } else if (data == "binary") {
        for (const auto& q : pts) {
            for (int a = 0; a < 3; ++a) put<float>(b, static_cast<float>(q.p[a]));
            put<float>(b, q.intensity);
        }
    } else {
        std::vector<uint8_t> soa;
        for (int f = 0; f < 4; ++f)
            for (const auto& q : pts) put<float>(soa, f < 3 ? static_cast<float>(q.p[f]) : q.intensity);
        auto comp = lzfLiteral(soa);
        put<uint32_t>(b, static_cast<uint32_t>(comp.size()));
        put<uint32_t>(b, static_cast<uint32_t>(n * 16));
        b.insert(b.end(), comp.begin(), comp.end());
    }
    return b;
}

/// LAS 1.2 (formats 0–5) or 1.4 (formats 6–10) with scale 0.001 and the given offset.
inline std::vector<uint8_t> las(const std::vector<Pt>& pts, unsigned format, glm::dvec3 offset, long headerCount = -1) {
    static const uint16_t LEN[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
    static const int RGB[11] = {-1, -1, 20, 28, -1, 28, -1, 30, 30, -1, 30};
    const bool v14 = format >= 6;
    const uint16_t headerSize = v14 ? 375 : 227;
    std::vector<uint8_t> b(headerSize, 0);
    std::memcpy(b.data(), "LASF", 4);
    b[24] = 1;
    b[25] = v14 ? 4 : 2;
    auto at = [&](size_t o, auto v) { std::memcpy(&b[o], &v, sizeof(v)); };
    at(94, headerSize);
    at(96, uint32_t(headerSize));
    b[104] = static_cast<uint8_t>(format);
    at(105, LEN[format]);
    const uint64_t n = headerCount < 0 ? pts.size() : uint64_t(headerCount);
    at(107, uint32_t(v14 ? 0 : n));
    for (int a = 0; a < 3; ++a) {
        at(131 + 8 * size_t(a), 0.001);
        at(155 + 8 * size_t(a), offset[a]);
    }
    if (v14) at(247, n);
    for (const auto& q : pts) {
        uint8_t r[72] = {};
        for (int a = 0; a < 3; ++a) {
            int32_t v = static_cast<int32_t>(std::llround((q.p[a] - offset[a]) / 0.001));
            std::memcpy(&r[size_t(a) * 4], &v, 4);
        }
        uint16_t inten = static_cast<uint16_t>(q.intensity * 65535.f);
        std::memcpy(&r[12], &inten, 2);
        if (RGB[format] >= 0)
            for (int c = 0; c < 3; ++c) {
                uint16_t v = static_cast<uint16_t>(q.rgb[c] * 257);
                std::memcpy(&r[size_t(RGB[format] + 2 * c)], &v, 2);
            }
        b.insert(b.end(), r, r + LEN[format]);
    }
    return b;
}

} // namespace scanfiles
