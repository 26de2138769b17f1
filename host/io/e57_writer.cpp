// E57 writer: one compressed-vector section per scan (bitPackCodec layout), the XML section and the header last.
#include "io/e57.h"
#include "io/e57_pages.h"

#include "walkscan/version.h"

#include <glm/mat3x3.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace host {

namespace {

constexpr size_t DATA_PACKET_MAX = 65536;

std::string fmt17(double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
}

std::string fmt9(float v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.9g", double(v));
    return b;
}

std::string cdata(const std::string& s) {
    std::string out = "<![CDATA[";
    for (size_t i = 0; i < s.size(); ++i) {
        out += s[i];
        if (s.compare(i, 3, "]]>") == 0) { // split the terminator across two sections
            out += "]]><![CDATA[";
        }
    }
    return out + "]]>";
}

uint64_t fnv1a(const void* data, size_t n, uint64_t h) {
    const auto* p = static_cast<const uint8_t*>(data);
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
    return h;
}

/// A GUID-shaped identifier derived from the content, so that the same scans give the same file.
std::string guidOf(uint64_t a, uint64_t b) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "{%08x-%04x-%04x-%04x-%012llx}", unsigned(a >> 32), unsigned((a >> 16) & 0xffff),
                  unsigned(a & 0xffff), unsigned(b >> 48), static_cast<unsigned long long>(b & 0xffffffffffffull));
    return buf;
}

enum class Kind { Float32, Float64, Bits };

/// One field being written: its values and the bitstream state that carries across packets.
struct OutField {
    std::string xml; ///< the prototype element
    Kind kind = Kind::Float64;
    unsigned bits = 0;
    std::vector<double> f;   ///< Float values
    std::vector<uint64_t> u; ///< Bits: raw values (value - minimum)
    uint64_t carry = 0;      ///< Bits: bits not yet written (the low `carryBits`)
    unsigned carryBits = 0;
    size_t next = 0; ///< next record to encode

    unsigned recordBits() const { return kind == Kind::Float32 ? 32 : kind == Kind::Float64 ? 64 : bits; }

    /// Encodes records [next, next + n) into `out` (appending); `last` flushes the partial byte.
    void encode(size_t n, bool last, std::vector<uint8_t>& out) {
        if (kind == Kind::Float32) {
            for (size_t i = next; i < next + n; ++i) {
                constexpr double MAX = double(std::numeric_limits<float>::max()); // saturate: a plain cast would be UB
                const float v = static_cast<float>(std::clamp(f[i], -MAX, MAX));
                uint8_t b[4];
                std::memcpy(b, &v, 4);
                if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + 4);
                out.insert(out.end(), b, b + 4);
            }
        } else if (kind == Kind::Float64) {
            for (size_t i = next; i < next + n; ++i) {
                uint8_t b[8];
                std::memcpy(b, &f[i], 8);
                if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + 8);
                out.insert(out.end(), b, b + 8);
            }
        } else {
            // Least significant bits first, continuous across records (the standard's bit packing). carryBits is
            // below 8 before each push, so a push of at most 56 bits fits the 64-bit carry.
            auto push = [&](uint64_t v, unsigned b) {
                carry |= v << carryBits;
                carryBits += b;
                while (carryBits >= 8) {
                    out.push_back(static_cast<uint8_t>(carry));
                    carry >>= 8;
                    carryBits -= 8;
                }
            };
            for (size_t i = next; i < next + n; ++i) {
                if (bits <= 56) {
                    push(u[i], bits);
                } else {
                    push(u[i] & 0xffffffffull, 32);
                    push(u[i] >> 32, bits - 32);
                }
            }
            if (last && carryBits > 0) {
                out.push_back(static_cast<uint8_t>(carry));
                carry = 0;
                carryBits = 0;
            }
        }
        next += n;
    }
};

OutField floatField(const std::string& name, Kind kind, const std::vector<double>& values) {
    OutField f;
    f.kind = kind;
    f.f = values;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (double v : values) lo = std::min(lo, v), hi = std::max(hi, v);
    if (values.empty()) lo = hi = 0;
    if (kind == Kind::Float32)
        f.xml = "<" + name + " type=\"Float\" precision=\"single\" minimum=\"" + fmt9(float(lo)) + "\" maximum=\"" +
                fmt9(float(hi)) + "\"/>";
    else
        f.xml = "<" + name + " type=\"Float\" minimum=\"" + fmt17(lo) + "\" maximum=\"" + fmt17(hi) + "\"/>";
    return f;
}

OutField integerField(const std::string& name, const std::vector<int64_t>& values, int64_t lo, int64_t hi,
                      const std::string& scaleXml) {
    OutField f;
    f.kind = Kind::Bits;
    f.bits = static_cast<unsigned>(std::bit_width(uint64_t(hi) - uint64_t(lo)));
    f.u.resize(values.size());
    for (size_t i = 0; i < values.size(); ++i) f.u[i] = uint64_t(values[i]) - uint64_t(lo);
    f.xml = "<" + name + " type=\"" + (scaleXml.empty() ? "Integer" : "ScaledInteger") + "\" minimum=\"" +
            std::to_string(lo) + "\" maximum=\"" + std::to_string(hi) + "\"" + scaleXml + "/>";
    return f;
}

} // namespace

struct E57Writer::Impl {
    E57WriteOptions options;
    std::unique_ptr<e57::E57PageWriter> pages;
    std::string data3D; ///< the data3D children's XML
    size_t scans = 0;
    uint64_t contentHash = 0xcbf29ce484222325ull;
    bool finished = false;
};

E57Writer::E57Writer(std::unique_ptr<Impl> impl) : m_impl(std::move(impl)) {}
E57Writer::E57Writer(E57Writer&&) noexcept = default;
E57Writer& E57Writer::operator=(E57Writer&&) noexcept = default;
E57Writer::~E57Writer() = default;

Result<E57Writer> E57Writer::create(const std::filesystem::path& path, const E57WriteOptions& options) {
    if (options.encoding == E57WriteOptions::Encoding::ScaledInteger &&
        (!(options.resolution > 0) || !std::isfinite(options.resolution)))
        return Error::badInput(path.string() + ": the E57 resolution must be a positive number of metres");
    if (options.spherical && options.encoding == E57WriteOptions::Encoding::ScaledInteger)
        return Error::badInput(path.string() + ": spherical coordinates are written as floats, not scaled integers");
    auto pages = e57::E57PageWriter::create(path);
    if (!pages) return pages.error();
    auto impl = std::make_unique<Impl>();
    impl->options = options;
    impl->pages = std::move(pages).value();
    return E57Writer(std::move(impl));
}

namespace {

// The scan's points' bounds and its pose rotation's norm, once its sizes, invalid states and values are checked.
struct ScanBounds {
    glm::dvec3 lo{0.0}, hi{0.0};
    double qn = 1; ///< the pose quaternion's norm (> 0)
};
Result<ScanBounds> checkScan(const std::string& where, const E57WriteScan& scan) {
    const size_t n = scan.xyz.size();
    if (!scan.intensity.empty() && scan.intensity.size() != n)
        return Error::badInput(where + ": " + std::to_string(scan.intensity.size()) + " intensities for " +
                               std::to_string(n) + " points");
    if (!scan.colour.empty() && scan.colour.size() != n)
        return Error::badInput(where + ": " + std::to_string(scan.colour.size()) + " colours for " + std::to_string(n) +
                               " points");
    if (!scan.invalidState.empty() && scan.invalidState.size() != n)
        return Error::badInput(where + ": " + std::to_string(scan.invalidState.size()) + " invalid states for " +
                               std::to_string(n) + " points");
    for (uint8_t v : scan.invalidState)
        if (v > 2) return Error::badInput(where + ": an invalid state is 0, 1 or 2, not " + std::to_string(v));
    const auto& q = scan.pose.rotation;
    const auto& t = scan.pose.translation;
    for (double v : {q.w, q.x, q.y, q.z, t.x, t.y, t.z})
        if (!std::isfinite(v)) return Error::badInput(where + ": the pose is not finite");
    const double qn = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    if (!(qn > 1e-9)) return Error::badInput(where + ": the pose rotation is a zero quaternion");
    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < n; ++i) {
        const glm::dvec3& p = scan.xyz[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            return Error::badInput(where + ": point " + std::to_string(i) + " is not finite");
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    if (n == 0) lo = hi = glm::dvec3(0.0);
    return ScanBounds{lo, hi, qn};
}

// 1. The fields, in bytestream order.
Result<std::vector<OutField>> scanFields(const std::string& where, const E57WriteOptions& options,
                                         const E57WriteScan& scan) {
    using Enc = E57WriteOptions::Encoding;
    const size_t n = scan.xyz.size();
    std::vector<OutField> fields;
    const Kind fk = options.encoding == Enc::Float32 ? Kind::Float32 : Kind::Float64;
    if (options.spherical) {
        std::vector<double> r(n), az(n), el(n);
        for (size_t i = 0; i < n; ++i) {
            const glm::dvec3& p = scan.xyz[i];
            r[i] = glm::length(p);
            az[i] = std::atan2(p.y, p.x);
            el[i] = r[i] > 0 ? std::asin(std::clamp(p.z / r[i], -1.0, 1.0)) : 0.0;
        }
        fields.push_back(floatField("sphericalRange", fk, r));
        fields.push_back(floatField("sphericalAzimuth", fk, az));
        fields.push_back(floatField("sphericalElevation", fk, el));
    } else if (options.encoding == Enc::ScaledInteger) {
        const double s = options.resolution;
        const char* names[3] = {"cartesianX", "cartesianY", "cartesianZ"};
        for (int a = 0; a < 3; ++a) {
            std::vector<int64_t> raw(n);
            int64_t rlo = 0, rhi = 0;
            for (size_t i = 0; i < n; ++i) {
                const double v = std::round(scan.xyz[i][a] / s);
                if (std::abs(v) > 4e18)
                    return Error::badInput(where + ": a coordinate is too large for a resolution of " + fmt17(s) +
                                           " m");
                raw[i] = static_cast<int64_t>(v);
                rlo = i == 0 ? raw[i] : std::min(rlo, raw[i]);
                rhi = i == 0 ? raw[i] : std::max(rhi, raw[i]);
            }
            // A range of at least 1 keeps every field a bytestream of its own (a constant field has none).
            fields.push_back(
                integerField(names[a], raw, rlo, std::max(rhi, rlo + 1), " scale=\"" + fmt17(s) + "\" offset=\"0\""));
        }
    } else {
        const char* names[3] = {"cartesianX", "cartesianY", "cartesianZ"};
        for (int a = 0; a < 3; ++a) {
            std::vector<double> v(n);
            for (size_t i = 0; i < n; ++i) v[i] = scan.xyz[i][a];
            fields.push_back(floatField(names[a], fk, v));
        }
    }
    if (!scan.invalidState.empty()) {
        std::vector<int64_t> v(scan.invalidState.begin(), scan.invalidState.end());
        fields.push_back(
            integerField(options.spherical ? "sphericalInvalidState" : "cartesianInvalidState", v, 0, 2, ""));
    }
    if (!scan.intensity.empty()) {
        std::vector<double> v(scan.intensity.begin(), scan.intensity.end());
        fields.push_back(floatField("intensity", Kind::Float32, v));
    }
    if (!scan.colour.empty()) {
        const char* names[3] = {"colorRed", "colorGreen", "colorBlue"};
        for (int c = 0; c < 3; ++c) {
            std::vector<int64_t> v(n);
            for (size_t i = 0; i < n; ++i) v[i] = scan.colour[i][c];
            fields.push_back(integerField(names[c], v, 0, 255, ""));
        }
    }
    return fields;
}

// 2. The section: header (patched at the end), then data packets of at most 64 KiB. Returns where it begins.
Result<uint64_t> writeSection(e57::E57PageWriter& w, std::vector<OutField>& fields, size_t n) {
    WS_TRY(w.align(8));
    const uint64_t sectionBegin = w.logicalPosition();
    uint8_t header[32] = {};
    WS_TRY(w.write(header, sizeof header));
    const uint64_t dataBegin = w.logicalPosition();
    const size_t nf = fields.size();
    unsigned bitsPerRecord = 0;
    for (const auto& f : fields) bitsPerRecord += f.recordBits();
    // Records per packet: the payload after the header and lengths, less a byte per stream for partial bytes.
    const size_t payload = DATA_PACKET_MAX - 6 - 2 * nf - nf - 4;
    const size_t perPacket = std::max<size_t>(1, payload * 8 / bitsPerRecord);
    std::vector<uint8_t> packet, chunk;
    std::vector<std::vector<uint8_t>> chunks(nf);
    for (size_t done = 0; done < n;) {
        const size_t k = std::min(perPacket, n - done);
        const bool last = done + k == n;
        size_t total = 6 + 2 * nf;
        for (size_t i = 0; i < nf; ++i) {
            chunks[i].clear();
            fields[i].encode(k, last, chunks[i]);
            total += chunks[i].size();
        }
        const size_t length = (total + 3) / 4 * 4;
        packet.assign(length, 0);
        packet[0] = 1; // data packet
        packet[2] = uint8_t((length - 1) & 0xff);
        packet[3] = uint8_t((length - 1) >> 8);
        packet[4] = uint8_t(nf & 0xff);
        packet[5] = uint8_t(nf >> 8);
        size_t at = 6 + 2 * nf;
        for (size_t i = 0; i < nf; ++i) {
            packet[6 + 2 * i] = uint8_t(chunks[i].size() & 0xff);
            packet[7 + 2 * i] = uint8_t(chunks[i].size() >> 8);
            std::memcpy(packet.data() + at, chunks[i].data(), chunks[i].size());
            at += chunks[i].size();
        }
        WS_TRY(w.write(packet.data(), packet.size()));
        done += k;
    }
    const uint64_t sectionLength = w.logicalPosition() - sectionBegin;
    header[0] = 1; // compressed vector section
    auto put64 = [&](size_t at, uint64_t v) {
        for (int b = 0; b < 8; ++b) header[at + size_t(b)] = uint8_t(v >> (8 * b));
    };
    put64(8, sectionLength);
    put64(16, n > 0 ? e57::logicalToPhysical(dataBegin) : 0);
    put64(24, 0); // no index packets
    WS_TRY(w.patch(sectionBegin, header, sizeof header));
    return sectionBegin;
}

// 3. The data3D's XML.
std::string data3DXml(const E57WriteScan& scan, const ScanBounds& bounds, const std::vector<OutField>& fields,
                      uint64_t sectionBegin, uint64_t contentHash) {
    const auto& q = scan.pose.rotation;
    const auto& t = scan.pose.translation;
    const size_t n = scan.xyz.size();
    const glm::dvec3 lo = bounds.lo, hi = bounds.hi;
    const glm::dquat qu = q / bounds.qn;
    std::string x = "    <vectorChild type=\"Structure\">\n";
    x += "      <guid type=\"String\">" + cdata(guidOf(contentHash, fnv1a(&n, sizeof n, contentHash))) + "</guid>\n";
    x += "      <name type=\"String\">" + cdata(scan.name) + "</name>\n";
    x += "      <pose type=\"Structure\">\n        <rotation type=\"Structure\">";
    x += "<w type=\"Float\">" + fmt17(qu.w) + "</w><x type=\"Float\">" + fmt17(qu.x) + "</x><y type=\"Float\">" +
         fmt17(qu.y) + "</y><z type=\"Float\">" + fmt17(qu.z) + "</z></rotation>\n";
    x += "        <translation type=\"Structure\"><x type=\"Float\">" + fmt17(t.x) + "</x><y type=\"Float\">" +
         fmt17(t.y) + "</y><z type=\"Float\">" + fmt17(t.z) + "</z></translation>\n      </pose>\n";
    x += "      <cartesianBounds type=\"Structure\">";
    const char* bn[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a)
        x += std::string("<") + bn[a] + "Minimum type=\"Float\">" + fmt17(lo[a]) + "</" + bn[a] + "Minimum><" + bn[a] +
             "Maximum type=\"Float\">" + fmt17(hi[a]) + "</" + bn[a] + "Maximum>";
    x += "</cartesianBounds>\n";
    if (!scan.intensity.empty())
        x += "      <intensityLimits type=\"Structure\"><intensityMinimum type=\"Float\">0</intensityMinimum>"
             "<intensityMaximum type=\"Float\">1</intensityMaximum></intensityLimits>\n";
    if (!scan.colour.empty()) {
        x += "      <colorLimits type=\"Structure\">";
        for (const char* c : {"Red", "Green", "Blue"})
            x += std::string("<color") + c + "Minimum type=\"Integer\">0</color" + c + "Minimum><color" + c +
                 "Maximum type=\"Integer\">255</color" + c + "Maximum>";
        x += "</colorLimits>\n";
    }
    x += "      <points type=\"CompressedVector\" fileOffset=\"" +
         std::to_string(e57::logicalToPhysical(sectionBegin)) + "\" recordCount=\"" + std::to_string(n) +
         "\">\n        <prototype type=\"Structure\">\n";
    for (const auto& f : fields) x += "          " + f.xml + "\n";
    x += "        </prototype>\n        <codecs type=\"Vector\" allowHeterogeneousChildren=\"1\"></codecs>\n";
    x += "      </points>\n    </vectorChild>\n";
    return x;
}

} // namespace

Status E57Writer::addScan(const E57WriteScan& scan) {
    Impl& m = *m_impl;
    const std::string where = m.pages->file() + ": scan " + std::to_string(m.scans) + " ('" + scan.name + "')";
    if (m.finished) return Error::runtime(where + ": the writer is finished");
    auto bounds = checkScan(where, scan);
    if (!bounds) return bounds.error();
    const size_t n = scan.xyz.size();
    m.contentHash = fnv1a(scan.xyz.data(), n * sizeof(glm::dvec3), m.contentHash);
    m.contentHash = fnv1a(&m.scans, sizeof m.scans, m.contentHash);

    auto fields = scanFields(where, m.options, scan);
    if (!fields) return fields.error();
    auto sectionBegin = writeSection(*m.pages, *fields, n);
    if (!sectionBegin) return sectionBegin.error();
    m.data3D += data3DXml(scan, *bounds, *fields, *sectionBegin, m.contentHash);
    ++m.scans;
    return Ok{};
}

Status E57Writer::finish() {
    Impl& m = *m_impl;
    if (m.finished) return Error::runtime(m.pages->file() + ": the writer is finished");
    m.finished = true;
    std::string xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                      "<e57Root type=\"Structure\" xmlns=\"http://www.astm.org/COMMIT/E57/2010-e57-v1.0\">\n";
    xml += "  <formatName type=\"String\"><![CDATA[ASTM E57 3D Imaging Data File]]></formatName>\n";
    xml +=
        "  <guid type=\"String\">" + cdata(guidOf(m.contentHash ^ 0x9e3779b97f4a7c15ull, m.contentHash)) + "</guid>\n";
    xml += "  <versionMajor type=\"Integer\">1</versionMajor>\n  <versionMinor type=\"Integer\">0</versionMinor>\n";
    xml += "  <e57LibraryVersion type=\"String\"><![CDATA[walkscan " WALKSCAN_VERSION "]]></e57LibraryVersion>\n";
    xml += "  <coordinateMetadata type=\"String\"></coordinateMetadata>\n";
    xml += "  <data3D type=\"Vector\" allowHeterogeneousChildren=\"1\">\n" + m.data3D + "  </data3D>\n";
    xml += "  <images2D type=\"Vector\" allowHeterogeneousChildren=\"1\"></images2D>\n</e57Root>\n";
    auto& w = *m.pages;
    WS_TRY(w.align(8));
    e57::FileHeader h;
    h.xmlPhysicalOffset = e57::logicalToPhysical(w.logicalPosition());
    h.xmlLogicalLength = xml.size();
    WS_TRY(w.write(xml.data(), xml.size()));
    return w.finish(h);
}

} // namespace host
