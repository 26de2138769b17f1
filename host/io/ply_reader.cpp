// PLY reader: ascii, binary_little_endian and binary_big_endian; float or double coordinates; intensity, colour,
// label and instance properties kept, any other property skipped. Elements before "vertex" are skipped.
#include "io/read_util.h"
#include "io/scan_stream.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>

namespace host {

namespace {

using ioutil::Scalar;

bool scalarFromName(std::string_view n, Scalar& s) {
    static const std::pair<const char*, Scalar> NAMES[] = {
        {"char", Scalar::I8},   {"int8", Scalar::I8},     {"uchar", Scalar::U8},   {"uint8", Scalar::U8},
        {"short", Scalar::I16}, {"int16", Scalar::I16},   {"ushort", Scalar::U16}, {"uint16", Scalar::U16},
        {"int", Scalar::I32},   {"int32", Scalar::I32},   {"uint", Scalar::U32},   {"uint32", Scalar::U32},
        {"float", Scalar::F32}, {"float32", Scalar::F32}, {"double", Scalar::F64}, {"float64", Scalar::F64},
        {"int64", Scalar::I64}, {"uint64", Scalar::U64}};
    for (auto& [name, sc] : NAMES)
        if (n == name) {
            s = sc;
            return true;
        }
    return false;
}

enum class Role { None, X, Y, Z, Intensity, R, G, B, Label, LabelId, Station };

Role roleOf(const std::string& name) {
    if (name == "x") return Role::X;
    if (name == "y") return Role::Y;
    if (name == "z") return Role::Z;
    if (name == "intensity" || name == "scalar_intensity" || name == "reflectance") return Role::Intensity;
    if (name == "red" || name == "r" || name == "diffuse_red") return Role::R;
    if (name == "green" || name == "g" || name == "diffuse_green") return Role::G;
    if (name == "blue" || name == "b" || name == "diffuse_blue") return Role::B;
    if (name == "label" || name == "scalar_label" || name == "class") return Role::Label;
    if (name == "label_id" || name == "instance" || name == "instance_id" || name == "scalar_instance")
        return Role::LabelId;
    if (name == "station" || name == "scalar_station") return Role::Station;
    return Role::None;
}

struct Property {
    std::string name;
    Scalar type = Scalar::F32;
    bool isList = false;
    Scalar countType = Scalar::U8;
    Role role = Role::None;
};

struct Element {
    std::string name;
    size_t count = 0;
    std::vector<Property> props;
};

uint8_t toColour(double v, Scalar type) {
    if (type == Scalar::F32 || type == Scalar::F64)
        v *= 255.0; // float colours are in [0, 1]
    else if (type == Scalar::U16)
        v /= 257.0;
    if (!(v >= 0)) v = 0;
    if (v > 255) v = 255;
    return static_cast<uint8_t>(std::lround(v));
}

enum class Format { Ascii, BinLE, BinBE };

/// What the header says, and where the body starts.
struct Header {
    Format format = Format::Ascii;
    std::vector<Element> elements;
    std::vector<glm::dvec3> origins; ///< from "comment scanner_origin I X Y Z"
    size_t bodyStart = 0;            ///< byte offset of the first record
    size_t lineNo = 0;               ///< of end_header
};

/// "comment scanner_origin I X Y Z": station I's position in the file frame (written by walkscan).
Status parseOriginComment(const std::vector<std::string_view>& f, const std::string& where,
                          std::vector<glm::dvec3>& origins) {
    double idx = 0;
    glm::dvec3 o;
    if (f.size() != 6 || !ioutil::parseNumber(f[2], idx) || !ioutil::parseNumber(f[3], o.x) ||
        !ioutil::parseNumber(f[4], o.y) || !ioutil::parseNumber(f[5], o.z) || !std::isfinite(o.x) ||
        !std::isfinite(o.y) || !std::isfinite(o.z) || idx != double(origins.size()))
        return Error::badInput(where + ": bad scanner_origin comment (expected 'comment scanner_origin " +
                               std::to_string(origins.size()) + " X Y Z')");
    origins.push_back(o);
    return Ok{};
}

/// One "property ..." line of the current element.
Result<Property> parseProperty(const std::vector<std::string_view>& f, std::string_view line,
                               const std::string& where) {
    Property p;
    if (f.size() >= 2 && f[1] == "list") {
        if (f.size() != 5 || !scalarFromName(f[2], p.countType) || !scalarFromName(f[3], p.type))
            return Error::badInput(where + ": bad list property");
        p.isList = true;
        p.name = std::string(f[4]);
    } else {
        if (f.size() != 3 || !scalarFromName(f[1], p.type))
            return Error::badInput(where + ": bad property " + ioutil::quoted(line));
        p.name = std::string(f[2]);
    }
    p.role = roleOf(ioutil::lower(p.name));
    return p;
}

/// The header from the "ply" magic to end_header.
Result<Header> parseHeader(const std::string& file, const std::vector<uint8_t>& buf) {
    Header h;
    size_t pos = 0;
    std::string_view line;
    if (!ioutil::nextLine(buf, pos, line) || line != "ply")
        return Error::badInput(file + ": not a PLY file (no 'ply' magic)");
    h.lineNo = 1;
    bool haveFormat = false, haveEnd = false;
    while (ioutil::nextLine(buf, pos, line)) {
        ++h.lineNo;
        auto f = ioutil::splitFields(line);
        if (f.empty()) continue;
        const std::string where = file + ": header line " + std::to_string(h.lineNo);
        if (f[0] == "comment" || f[0] == "obj_info") {
            if (f.size() >= 2 && f[1] == "scanner_origin") WS_TRY(parseOriginComment(f, where, h.origins));
            continue;
        }
        if (f[0] == "end_header") {
            haveEnd = true;
            break;
        }
        if (f[0] == "format") {
            if (f.size() < 2) return Error::badInput(where + ": format line without a format");
            if (f[1] == "ascii")
                h.format = Format::Ascii;
            else if (f[1] == "binary_little_endian")
                h.format = Format::BinLE;
            else if (f[1] == "binary_big_endian")
                h.format = Format::BinBE;
            else
                return Error::badInput(where + ": unknown format " + ioutil::quoted(f[1]));
            haveFormat = true;
        } else if (f[0] == "element") {
            if (f.size() != 3) return Error::badInput(where + ": element line needs a name and a count");
            double n = 0;
            if (!ioutil::parseNumber(f[2], n) || n < 0 || n != std::floor(n) || n > 1e12)
                return Error::badInput(where + ": bad element count " + ioutil::quoted(f[2]));
            h.elements.push_back({std::string(f[1]), static_cast<size_t>(n), {}});
        } else if (f[0] == "property") {
            if (h.elements.empty()) return Error::badInput(where + ": property before any element");
            auto p = parseProperty(f, line, where);
            if (!p) return p.error();
            h.elements.back().props.push_back(std::move(*p));
        } else {
            return Error::badInput(where + ": unknown header keyword " + ioutil::quoted(f[0]));
        }
    }
    if (!haveEnd) return Error::badInput(file + ": header has no end_header (truncated?)");
    if (!haveFormat) return Error::badInput(file + ": header has no format line");
    h.bodyStart = pos;
    return h;
}

/// The header's counts against the bytes after it, before anything is allocated: every record of the elements up to
/// the vertices takes at least its fixed-size properties and list counts (binary) or a value and a separator per
/// property (ascii).
Status checkCounts(const std::string& file, uint64_t fileSize, const Header& h, size_t vertexIdx) {
    const size_t available = size_t(fileSize) - h.bodyStart + (h.format == Format::Ascii ? 1 : 0); // last line: no '\n'
    auto minRecord = [&](const Element& el) {
        size_t bytes = 0;
        for (const auto& p : el.props)
            bytes += h.format == Format::Ascii ? 2 : ioutil::scalarSize(p.isList ? p.countType : p.type);
        return h.format == Format::Ascii ? std::max<size_t>(bytes, 1) : bytes; // ascii: a line per record
    };
    double before = 0;
    for (size_t e = 0; e < vertexIdx; ++e) {
        WS_TRY(ioutil::checkCount(file, "records of element " + ioutil::quoted(h.elements[e].name),
                                  double(h.elements[e].count), minRecord(h.elements[e]),
                                  available - std::min(available, size_t(before))));
        before += double(h.elements[e].count) * double(minRecord(h.elements[e]));
    }
    const Element& vertex = h.elements[vertexIdx];
    return ioutil::checkCount(file, "vertices", double(vertex.count), minRecord(vertex),
                              available - std::min(available, size_t(before)));
}

/// Where the vertex values go: the kept attributes of the current chunk, handed on when full.
// A float or double property read as an integer field: clamped to the field, NaN as 0 (a cast of NaN is undefined).
double wholeIn(double v, double lo, double hi) {
    return std::isnan(v) ? 0.0 : std::clamp(v, lo, hi);
}

struct VertexSink {
    RawScan out; ///< the chunk
    bool keepI = false, keepC = false, keepL = false, keepLI = false, keepS = false;
    size_t chunkPoints = 0, remaining = 0; ///< chunk size; vertices not yet stored
    const ScanChunkFn* onChunk = nullptr;

    /// Sizes the chunk for the next records.
    void prepare() {
        const size_t k = std::min(chunkPoints, remaining);
        out.xyz.resize(k);
        if (keepI) out.intensity.resize(k);
        if (keepC) out.colour.resize(k);
        if (keepL) out.label.resize(k);
        if (keepLI) out.labelId.resize(k);
        if (keepS) out.stationOfPoint.resize(k);
    }
    /// After `count` records from record i of the chunk: hands the chunk on when it is full.
    Status done(size_t& i, size_t count = 1) {
        remaining -= count;
        if ((i += count) < out.xyz.size()) return Ok{};
        WS_TRY((*onChunk)(out));
        i = 0;
        if (remaining > 0) prepare();
        return Ok{};
    }

    void store(size_t i, const Property& p, double v) {
        switch (p.role) {
        case Role::X:
            out.xyz[i].x = v;
            break;
        case Role::Y:
            out.xyz[i].y = v;
            break;
        case Role::Z:
            out.xyz[i].z = v;
            break;
        case Role::Intensity:
            if (keepI) out.intensity[i] = static_cast<float>(v);
            break;
        case Role::R:
            if (keepC) out.colour[i].r = toColour(v, p.type);
            break;
        case Role::G:
            if (keepC) out.colour[i].g = toColour(v, p.type);
            break;
        case Role::B:
            if (keepC) out.colour[i].b = toColour(v, p.type);
            break;
        case Role::Label:
            if (keepL) out.label[i] = static_cast<uint16_t>(wholeIn(v, 0.0, 65535.0));
            break;
        case Role::LabelId:
            if (keepLI) out.labelId[i] = static_cast<int32_t>(wholeIn(v, -2147483648.0, 2147483647.0));
            break;
        case Role::Station:
            if (keepS) out.stationOfPoint[i] = static_cast<uint16_t>(wholeIn(v, 0.0, 65535.0));
            break;
        case Role::None:
            break;
        }
    }
};

/// The ascii body: the records of the elements before the vertices skipped (one per line), then a line per vertex.
Status readAsciiBody(const std::string& file, ioutil::ByteStream& in, const Header& h, size_t vertexIdx,
                     VertexSink& sink) {
    size_t lineNo = h.lineNo;
    std::string_view line;
    const Element& vertex = h.elements[vertexIdx];
    size_t skip = 0;
    for (size_t e = 0; e < vertexIdx; ++e) skip += h.elements[e].count;
    for (size_t s = 0; s < skip; ++s) {
        if (!in.nextLine(line))
            return Error::badInput(file + ": file ends inside element " + ioutil::quoted(h.elements[0].name));
        ++lineNo;
    }
    const size_t n = vertex.count;
    // One vertex line into record `at` of the chunk; false when its values do not match the properties.
    auto parseVertex = [&](std::string_view text, size_t at) {
        auto f = ioutil::splitFields(text);
        size_t k = 0;
        for (const auto& p : vertex.props) {
            if (p.isList) {
                double c = 0;
                if (k >= f.size() || !ioutil::parseNumber(f[k], c) || !(c >= 0 && c <= double(f.size()))) return false;
                k += 1 + static_cast<size_t>(c);
                if (k > f.size()) return false;
                continue;
            }
            double v = 0;
            if (k >= f.size() || !ioutil::parseNumber(f[k], v)) return false;
            sink.store(at, p, v);
            ++k;
        }
        return k == f.size();
    };
    // The vertex lines a window at a time: the window's whole lines found (blank ones skipped, as between records),
    // then parsed in parallel; the first bad line, in file order, is the one reported.
    struct Line {
        std::string_view text;
        size_t lineNo;
    };
    std::vector<Line> lines;
    size_t at = 0; // in the chunk
    for (size_t i = 0; i < n;) {
        const size_t room = std::min(n - i, sink.out.xyz.size() - at);
        const uint64_t left = in.size() - in.offset();
        in.ensure(size_t(std::min<uint64_t>(left, uint64_t(1) << 22)));
        const char* base = reinterpret_cast<const char*>(in.data());
        const size_t avail = in.available();
        const bool atEnd = in.offset() + avail >= in.size();
        lines.clear();
        size_t pos = 0;
        while (lines.size() < room && pos < avail) {
            const void* nl = std::memchr(base + pos, '\n', avail - pos);
            if (!nl && !atEnd) break; // the line goes on past the window
            const size_t end = nl ? size_t(static_cast<const char*>(nl) - base) : avail;
            std::string_view text(base + pos, end - pos);
            pos = nl ? end + 1 : avail;
            if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
            ++lineNo;
            if (text.find_first_not_of(" \t") != std::string_view::npos) lines.push_back({text, lineNo});
        }
        if (pos == 0) { // no whole line in the window
            if (atEnd)
                return Error::badInput(file + ": file ends after " + std::to_string(i) + " of " + std::to_string(n) +
                                       " vertices (truncated, or a wrong header count)");
            if (!in.ensure(avail + 1) && in.available() == avail)
                return Error::badInput(file + ": file ends after " + std::to_string(i) + " of " + std::to_string(n) +
                                       " vertices (a read failed)");
            continue;
        }
        std::atomic<size_t> firstBad{SIZE_MAX};
        tbb::parallel_for(tbb::blocked_range<size_t>(0, lines.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t k = r.begin(); k < r.end(); ++k)
                if (!parseVertex(lines[k].text, at + k)) {
                    size_t seen = firstBad.load();
                    while (k < seen && !firstBad.compare_exchange_weak(seen, k)) {
                    }
                    return;
                }
        });
        if (const size_t bad = firstBad.load(); bad != SIZE_MAX)
            return Error::badInput(file + ": line " + std::to_string(lines[bad].lineNo) + ": expected " +
                                   std::to_string(vertex.props.size()) + " vertex values, got " +
                                   ioutil::quoted(lines[bad].text));
        in.advance(pos);
        i += lines.size();
        if (!lines.empty()) WS_TRY(sink.done(at, lines.size()));
    }
    return Ok{};
}

/// Skips one binary record of `el` at the cursor, honouring list properties; false when the file ends inside it.
bool skipRecord(ioutil::ByteStream& in, const Element& el, bool be) {
    for (const auto& pr : el.props) {
        if (pr.isList) {
            size_t cs = ioutil::scalarSize(pr.countType);
            if (!in.ensure(cs)) return false;
            double c = ioutil::loadAsDouble(in.data(), pr.countType, be);
            in.advance(cs);
            if (!(c >= 0 && c <= double(in.size()))) return false; // also keeps the size_t cast defined
            if (!in.skip(static_cast<uint64_t>(c) * ioutil::scalarSize(pr.type))) return false;
        } else if (!in.skip(ioutil::scalarSize(pr.type))) {
            return false;
        }
    }
    return true;
}

/// The binary body: earlier elements' records skipped, then the vertices (a fixed stride unless a list is among them).
Status readBinaryBody(const std::string& file, ioutil::ByteStream& in, const Header& h, size_t vertexIdx,
                      VertexSink& sink) {
    const bool be = h.format == Format::BinBE;
    for (size_t e = 0; e < vertexIdx; ++e)
        for (size_t r = 0; !h.elements[e].props.empty() && r < h.elements[e].count; ++r)
            if (!skipRecord(in, h.elements[e], be))
                return Error::badInput(file + ": file ends inside element " + ioutil::quoted(h.elements[e].name));

    const Element& vertex = h.elements[vertexIdx];
    const size_t n = vertex.count;
    bool fixed = true;
    size_t stride = 0;
    for (const auto& p : vertex.props) {
        if (p.isList) fixed = false;
        stride += ioutil::scalarSize(p.type);
    }
    size_t at = 0; // in the chunk
    if (fixed) {
        const size_t avail = size_t(in.size() - in.offset()) / (stride ? stride : 1);
        if (avail < n)
            return Error::badInput(file + ": file ends after " + std::to_string(avail) + " of " + std::to_string(n) +
                                   " vertices (truncated, or a wrong header count)");
        // The kept properties and their offsets in the record; the records decoded a window's worth at a time, in
        // parallel (each record's values go to its own slot of the chunk).
        struct Field {
            const Property* p;
            size_t offset;
        };
        std::vector<Field> fields;
        for (size_t k = 0, off = 0; k < vertex.props.size(); off += ioutil::scalarSize(vertex.props[k++].type))
            if (vertex.props[k].role != Role::None) fields.push_back({&vertex.props[k], off});
        const size_t block = std::max<size_t>(1, (size_t(1) << 22) / std::max<size_t>(stride, 1));
        for (size_t i = 0; i < n;) {
            const size_t k = std::min({block, n - i, sink.out.xyz.size() - at});
            if (!in.ensure(k * stride))
                return Error::badInput(file + ": file ends after " + std::to_string(i) + " of " + std::to_string(n) +
                                       " vertices (a read failed)");
            const uint8_t* recs = in.data();
            tbb::parallel_for(tbb::blocked_range<size_t>(0, k, 4096), [&](const tbb::blocked_range<size_t>& r) {
                for (size_t j = r.begin(); j < r.end(); ++j) {
                    const uint8_t* rec = recs + j * stride;
                    for (const Field& f : fields)
                        sink.store(at + j, *f.p, ioutil::loadAsDouble(rec + f.offset, f.p->type, be));
                }
            });
            in.advance(k * stride);
            i += k;
            WS_TRY(sink.done(at, k));
        }
        return Ok{};
    }
    for (size_t i = 0; i < n; ++i) {
        for (const auto& p : vertex.props) {
            if (p.isList) {
                Element one{"", 1, {p}};
                if (!skipRecord(in, one, be)) goto truncated;
                continue;
            }
            const size_t s = ioutil::scalarSize(p.type);
            if (!in.ensure(s)) goto truncated;
            sink.store(at, p, ioutil::loadAsDouble(in.data(), p.type, be));
            in.advance(s);
        }
        WS_TRY(sink.done(at));
        continue;
    truncated:
        return Error::badInput(file + ": file ends after " + std::to_string(i) + " of " + std::to_string(n) +
                               " vertices (truncated, or a wrong header count)");
    }
    return Ok{};
}

} // namespace

Status streamPlyRaw(const std::filesystem::path& path, size_t chunkPoints, RawScan& head, const ScanChunkFn& onChunk) {
    const std::string file = path.string();
    auto inR = ioutil::ByteStream::open(path);
    if (!inR) return inR.error();
    ioutil::ByteStream& in = *inR;
    if (in.size() == 0) return Error::badInput(file + ": empty file");

    // 1. The header (read from a prefix of the file that holds its end_header), its vertex element and the roles of
    //    its properties.
    std::vector<uint8_t> prefix;
    for (size_t want = 1 << 16;; want *= 4) {
        const size_t n = size_t(std::min<uint64_t>(want, in.size()));
        in.ensure(n);
        prefix.assign(in.data(), in.data() + std::min(n, in.available()));
        const std::string_view text(reinterpret_cast<const char*>(prefix.data()), prefix.size());
        // The end_header line whole, its '\n' included, or the whole file.
        const size_t end = text.find("end_header");
        if ((end != std::string_view::npos && text.find('\n', end) != std::string_view::npos) || n == in.size()) break;
    }
    auto header = parseHeader(file, prefix);
    if (!header) return header.error();
    const Header& h = *header;
    prefix = {};
    size_t vertexIdx = h.elements.size();
    for (size_t i = 0; i < h.elements.size(); ++i)
        if (h.elements[i].name == "vertex") {
            vertexIdx = i;
            break;
        }
    if (vertexIdx == h.elements.size()) return Error::badInput(file + ": no 'vertex' element");
    const Element& vertex = h.elements[vertexIdx];
    bool hasRole[11] = {};
    for (const auto& p : vertex.props) {
        if (p.isList && p.role != Role::None)
            return Error::badInput(file + ": vertex property " + ioutil::quoted(p.name) + " is a list");
        hasRole[static_cast<int>(p.role)] = true;
    }
    if (!hasRole[int(Role::X)] || !hasRole[int(Role::Y)] || !hasRole[int(Role::Z)])
        return Error::badInput(file + ": vertex element lacks x, y or z");
    // 2. The counts against the file's size, before anything is allocated.
    WS_TRY(checkCounts(file, in.size(), h, vertexIdx));
    in.advance(h.bodyStart);

    // 3. The scan's own fields, and the kept attributes of each chunk.
    head.source = file;
    for (const auto& p : vertex.props)
        if ((p.role == Role::X || p.role == Role::Y || p.role == Role::Z) && p.type == Scalar::F32)
            head.float32Xyz = true;
    VertexSink sink;
    sink.keepI = hasRole[int(Role::Intensity)];
    sink.keepC = hasRole[int(Role::R)] && hasRole[int(Role::G)] && hasRole[int(Role::B)];
    sink.keepL = hasRole[int(Role::Label)];
    sink.keepLI = hasRole[int(Role::LabelId)];
    // Per-point stations count only with the stations' positions; an index past them is an error after the read.
    sink.keepS = hasRole[int(Role::Station)] && !h.origins.empty();
    if (sink.keepS) head.stations = h.origins;
    sink.chunkPoints = std::max<size_t>(1, chunkPoints);
    sink.remaining = vertex.count;
    sink.onChunk = &onChunk;
    if (sink.remaining == 0) return Ok{};
    sink.prepare();

    // 4. The body.
    if (h.format == Format::Ascii) return readAsciiBody(file, in, h, vertexIdx, sink);
    return readBinaryBody(file, in, h, vertexIdx, sink);
}

Result<RawScan> readPlyRaw(const std::filesystem::path& path) {
    RawScan out;
    WS_TRY(streamPlyRaw(path, SIZE_MAX, out, [&](RawScan& chunk) {
        appendChunk(out, chunk);
        return Status(Ok{});
    }));
    return out;
}

} // namespace host
