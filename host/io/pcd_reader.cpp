// PCD reader (PCL's format, v0.5–0.7): DATA ascii, binary and binary_compressed (LZF, fields stored one after
// another). VIEWPOINT's translation is the scanner origin. Fields x y z are required; intensity, rgb/rgba and label
// are kept; other fields (including multi-count ones such as histograms) are skipped.
#include "io/read_util.h"
#include "io/scan_reader.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>

namespace host {

Result<std::vector<uint8_t>> lzfDecompress(const uint8_t* in, size_t inSize, size_t outSize) {
    // Reserved, not filled: the pages are touched only as data is decoded, so a lying size costs no memory.
    std::vector<uint8_t> out;
    out.reserve(outSize);
    size_t ip = 0, op = 0;
    while (ip < inSize) {
        const unsigned ctrl = in[ip++];
        if (ctrl < 32) {
            const size_t len = ctrl + 1;
            if (ip + len > inSize) return Error::badInput("LZF data ends inside a literal run");
            if (op + len > outSize) return Error::badInput("LZF data expands beyond the stated size");
            out.insert(out.end(), in + ip, in + ip + len);
            ip += len;
            op += len;
        } else {
            size_t len = ctrl >> 5;
            if (len == 7) {
                if (ip >= inSize) return Error::badInput("LZF data ends inside a back reference");
                len += in[ip++];
            }
            if (ip >= inSize) return Error::badInput("LZF data ends inside a back reference");
            const size_t back = ((ctrl & 0x1fu) << 8) + in[ip++] + 1;
            len += 2;
            if (back > op) return Error::badInput("LZF back reference points before the start");
            if (op + len > outSize) return Error::badInput("LZF data expands beyond the stated size");
            const size_t ref = op - back;
            for (size_t k = 0; k < len; ++k) out.push_back(out[ref + k]); // may overlap: byte by byte
            op += len;
        }
    }
    if (op != outSize)
        return Error::badInput("LZF data expands to " + std::to_string(op) + " bytes, header says " +
                               std::to_string(outSize));
    return out;
}

namespace {

using ioutil::Scalar;

struct Field {
    std::string name;
    size_t size = 4;
    char type = 'F';
    size_t count = 1;
    Scalar scalar = Scalar::F32;
    size_t offset = 0; ///< byte offset in a binary record
};

bool scalarOf(char type, size_t size, Scalar& s) {
    if (type == 'F' && size == 4)
        s = Scalar::F32;
    else if (type == 'F' && size == 8)
        s = Scalar::F64;
    else if (type == 'I' && size == 1)
        s = Scalar::I8;
    else if (type == 'I' && size == 2)
        s = Scalar::I16;
    else if (type == 'I' && size == 4)
        s = Scalar::I32;
    else if (type == 'I' && size == 8)
        s = Scalar::I64;
    else if (type == 'U' && size == 1)
        s = Scalar::U8;
    else if (type == 'U' && size == 2)
        s = Scalar::U16;
    else if (type == 'U' && size == 4)
        s = Scalar::U32;
    else if (type == 'U' && size == 8)
        s = Scalar::U64;
    else
        return false;
    return true;
}

} // namespace

Result<RawScan> readPcdRaw(const std::filesystem::path& path) {
    const std::string file = path.string();
    auto bufR = ioutil::readFile(path);
    if (!bufR) return bufR.error();
    const auto& buf = *bufR;
    if (buf.empty()) return Error::badInput(file + ": empty file");

    std::vector<Field> fields;
    std::vector<std::string_view> sizes, types, counts;
    size_t width = 0, height = 1, points = 0;
    bool havePoints = false, haveWidth = false;
    std::string data;
    std::optional<glm::dvec3> viewpoint;
    size_t pos = 0, lineNo = 0;
    std::string_view line;
    auto count = [&](std::string_view s, size_t& out) {
        double v = 0;
        if (!ioutil::parseNumber(s, v) || v < 0 || v != std::floor(v) || v > 1e12) return false;
        out = static_cast<size_t>(v);
        return true;
    };
    while (data.empty() && ioutil::nextLine(buf, pos, line)) {
        ++lineNo;
        const std::string where = file + ": header line " + std::to_string(lineNo);
        if (line.empty() || line[0] == '#') continue;
        auto f = ioutil::splitFields(line);
        if (f.empty()) continue;
        const std::string key = ioutil::lower(f[0]);
        if (key == "version") continue;
        if (key == "fields" || key == "columns") {
            for (size_t i = 1; i < f.size(); ++i) fields.push_back({ioutil::lower(f[i])});
        } else if (key == "size") {
            sizes.assign(f.begin() + 1, f.end());
        } else if (key == "type") {
            types.assign(f.begin() + 1, f.end());
        } else if (key == "count") {
            counts.assign(f.begin() + 1, f.end());
        } else if (key == "width") {
            if (f.size() != 2 || !count(f[1], width)) return Error::badInput(where + ": bad WIDTH");
            haveWidth = true;
        } else if (key == "height") {
            if (f.size() != 2 || !count(f[1], height)) return Error::badInput(where + ": bad HEIGHT");
        } else if (key == "points") {
            if (f.size() != 2 || !count(f[1], points)) return Error::badInput(where + ": bad POINTS");
            havePoints = true;
        } else if (key == "viewpoint") {
            if (f.size() != 8) return Error::badInput(where + ": VIEWPOINT needs 7 numbers");
            double v[7];
            for (int i = 0; i < 7; ++i)
                if (!ioutil::parseNumber(f[static_cast<size_t>(i) + 1], v[i]) || !std::isfinite(v[i]))
                    return Error::badInput(where + ": bad VIEWPOINT number " +
                                           ioutil::quoted(f[static_cast<size_t>(i) + 1]));
            viewpoint = glm::dvec3(v[0], v[1], v[2]);
        } else if (key == "data") {
            if (f.size() != 2) return Error::badInput(where + ": DATA needs one of ascii, binary, binary_compressed");
            data = ioutil::lower(f[1]);
            if (data != "ascii" && data != "binary" && data != "binary_compressed")
                return Error::badInput(where + ": unknown DATA " + ioutil::quoted(f[1]));
        } else {
            return Error::badInput(where + ": unknown header keyword " + ioutil::quoted(f[0]));
        }
    }
    if (data.empty()) return Error::badInput(file + ": header has no DATA line (not a PCD file, or truncated)");
    if (fields.empty()) return Error::badInput(file + ": header has no FIELDS");
    if (sizes.size() != fields.size() || types.size() != fields.size())
        return Error::badInput(file + ": SIZE and TYPE must list one entry per field (" +
                               std::to_string(fields.size()) + ")");
    if (!counts.empty() && counts.size() != fields.size())
        return Error::badInput(file + ": COUNT must list one entry per field");
    if (double(width) * double(height) > 1e12)
        return Error::badInput(file + ": WIDTH × HEIGHT (" + std::to_string(width) + " × " + std::to_string(height) +
                               ") is beyond any scan");
    if (!havePoints) {
        if (!haveWidth) return Error::badInput(file + ": header has neither POINTS nor WIDTH");
        points = width * height;
    }
    if (haveWidth && width * height != points)
        return Error::badInput(file + ": WIDTH × HEIGHT (" + std::to_string(width * height) +
                               ") differs from POINTS (" + std::to_string(points) + ")");
    size_t stride = 0;
    int ix = -1, iy = -1, iz = -1, ii = -1, irgb = -1, il = -1;
    for (size_t i = 0; i < fields.size(); ++i) {
        Field& fd = fields[i];
        if (!count(sizes[i], fd.size) || types[i].size() != 1)
            return Error::badInput(file + ": bad SIZE/TYPE for field " + ioutil::quoted(fd.name));
        fd.type = static_cast<char>(std::toupper(static_cast<unsigned char>(types[i][0])));
        if (!counts.empty() && (!count(counts[i], fd.count) || fd.count == 0))
            return Error::badInput(file + ": bad COUNT for field " + ioutil::quoted(fd.name));
        if (!scalarOf(fd.type, fd.size, fd.scalar))
            return Error::badInput(file + ": field " + ioutil::quoted(fd.name) + " has unsupported TYPE/SIZE " +
                                   ioutil::quoted(std::string(1, fd.type) + std::to_string(fd.size)));
        fd.offset = stride;
        stride += fd.size * fd.count;
        const int idx = static_cast<int>(i);
        if (fd.name == "x")
            ix = idx;
        else if (fd.name == "y")
            iy = idx;
        else if (fd.name == "z")
            iz = idx;
        else if (fd.name == "intensity")
            ii = idx;
        else if (fd.name == "rgb" || fd.name == "rgba")
            irgb = idx;
        else if (fd.name == "label")
            il = idx;
    }
    if (ix < 0 || iy < 0 || iz < 0) return Error::badInput(file + ": FIELDS lacks x, y or z");

    // The header's count against the bytes after it, before anything is allocated (binary_compressed: after the
    // data expanded to the size it must have).
    size_t values = 0;
    for (const auto& fd : fields) values += fd.count;
    if (data == "ascii") WS_TRY(ioutil::checkCount(file, "points", double(points), 2 * values, buf.size() - pos + 1));
    if (data == "binary") WS_TRY(ioutil::checkCount(file, "points", double(points), stride, buf.size() - pos));
    std::vector<uint8_t> columns; // binary_compressed: the fields one after another
    if (data == "binary_compressed") {
        // Two uint32 sizes, then LZF data that expands to the fields one after another.
        if (buf.size() - pos < 8) return Error::badInput(file + ": binary_compressed data ends before its sizes");
        const uint32_t compressed = ioutil::loadScalar<uint32_t>(&buf[pos], false);
        const uint32_t uncompressed = ioutil::loadScalar<uint32_t>(&buf[pos + 4], false);
        pos += 8;
        if (compressed > buf.size() - pos)
            return Error::badInput(file + ": binary_compressed data is truncated (" + std::to_string(buf.size() - pos) +
                                   " of " + std::to_string(compressed) + " bytes)");
        if (static_cast<uint64_t>(uncompressed) != static_cast<uint64_t>(stride) * points)
            return Error::badInput(file + ": binary_compressed size " + std::to_string(uncompressed) +
                                   " does not match " + std::to_string(points) + " points of " +
                                   std::to_string(stride) + " bytes (wrong POINTS count?)");
        // LZF's densest code, a 3-byte back reference, expands to 264 bytes: more than that is a wrong count.
        if (static_cast<uint64_t>(uncompressed) > 88ull * compressed)
            return Error::badInput(file + ": the header says " + std::to_string(points) + " points (" +
                                   std::to_string(uncompressed) + " bytes), but " + std::to_string(compressed) +
                                   " bytes of LZF data expand to at most " + std::to_string(88ull * compressed) +
                                   "; a truncated file or a wrong count");
        auto raw = lzfDecompress(&buf[pos], compressed, uncompressed);
        if (!raw) return raw.error().withContext(file);
        columns = std::move(*raw);
    }

    RawScan out;
    out.source = file;
    out.viewpoint = viewpoint;
    for (int f : {ix, iy, iz}) out.float32Xyz = out.float32Xyz || fields[size_t(f)].scalar == Scalar::F32;
    out.xyz.resize(points);
    if (ii >= 0) out.intensity.resize(points);
    if (irgb >= 0) out.colour.resize(points);
    if (il >= 0) out.label.resize(points);

    auto storeColour = [&](size_t i, const uint8_t* p, const Field& fd) {
        uint32_t packed = 0;
        if (fd.size == 4) std::memcpy(&packed, p, 4); // PCL packs rgb as the bits of a float: 0x00RRGGBB
        out.colour[i] = {static_cast<uint8_t>((packed >> 16) & 0xff), static_cast<uint8_t>((packed >> 8) & 0xff),
                         static_cast<uint8_t>(packed & 0xff)};
    };
    // Loads point i from a record where field f's first element is at rec(f).
    auto storeBinary = [&](size_t i, auto&& at) {
        out.xyz[i] = {ioutil::loadAsDouble(at(ix), fields[size_t(ix)].scalar, false),
                      ioutil::loadAsDouble(at(iy), fields[size_t(iy)].scalar, false),
                      ioutil::loadAsDouble(at(iz), fields[size_t(iz)].scalar, false)};
        if (ii >= 0)
            out.intensity[i] = static_cast<float>(ioutil::loadAsDouble(at(ii), fields[size_t(ii)].scalar, false));
        if (irgb >= 0) storeColour(i, at(irgb), fields[size_t(irgb)]);
        if (il >= 0)
            out.label[i] = static_cast<uint16_t>(
                std::clamp(ioutil::loadAsDouble(at(il), fields[size_t(il)].scalar, false), 0.0, 65535.0));
    };

    if (data == "ascii") {
        std::vector<size_t> first(fields.size());
        for (size_t i = 0, k = 0; i < fields.size(); k += fields[i].count, ++i) first[i] = k;
        size_t i = 0;
        while (i < points) {
            if (!ioutil::nextLine(buf, pos, line))
                return Error::badInput(file + ": file ends after " + std::to_string(i) + " of " +
                                       std::to_string(points) + " points (truncated, or a wrong POINTS count)");
            ++lineNo;
            auto f = ioutil::splitFields(line);
            if (f.empty()) continue;
            if (f.size() != values)
                return Error::badInput(file + ": line " + std::to_string(lineNo) + ": expected " +
                                       std::to_string(values) + " values, got " + std::to_string(f.size()));
            double v[3];
            const int xyzIdx[3] = {ix, iy, iz};
            for (int a = 0; a < 3; ++a)
                if (!ioutil::parseNumber(f[first[size_t(xyzIdx[a])]], v[a]))
                    return Error::badInput(file + ": line " + std::to_string(lineNo) + ": bad number " +
                                           ioutil::quoted(f[first[size_t(xyzIdx[a])]]));
            out.xyz[i] = {v[0], v[1], v[2]};
            double s = 0;
            if (ii >= 0 && ioutil::parseNumber(f[first[size_t(ii)]], s)) out.intensity[i] = static_cast<float>(s);
            if (il >= 0 && ioutil::parseNumber(f[first[size_t(il)]], s))
                out.label[i] = static_cast<uint16_t>(std::clamp(s, 0.0, 65535.0));
            if (irgb >= 0 && ioutil::parseNumber(f[first[size_t(irgb)]], s)) {
                // ascii rgb is either the packed float's value or an integer 0xRRGGBB
                uint32_t packed = 0;
                if (fields[size_t(irgb)].type == 'F') {
                    float fl = static_cast<float>(s);
                    std::memcpy(&packed, &fl, 4);
                } else
                    packed = static_cast<uint32_t>(s);
                out.colour[i] = {static_cast<uint8_t>((packed >> 16) & 0xff),
                                 static_cast<uint8_t>((packed >> 8) & 0xff), static_cast<uint8_t>(packed & 0xff)};
            }
            ++i;
        }
        return out;
    }

    if (data == "binary") {
        const size_t avail = stride ? (buf.size() - pos) / stride : 0;
        if (avail < points)
            return Error::badInput(file + ": file ends after " + std::to_string(avail) + " of " +
                                   std::to_string(points) + " points (truncated, or a wrong POINTS count)");
        for (size_t i = 0; i < points; ++i) {
            const uint8_t* rec = &buf[pos + i * stride];
            storeBinary(i, [&](int f) { return rec + fields[size_t(f)].offset; });
        }
        return out;
    }

    std::vector<size_t> columnStart(fields.size());
    for (size_t f = 0, off = 0; f < fields.size(); ++f) {
        columnStart[f] = off;
        off += fields[f].size * fields[f].count * points;
    }
    const uint8_t* base = columns.data();
    for (size_t i = 0; i < points; ++i)
        storeBinary(i, [&](int f) {
            return base + columnStart[size_t(f)] + i * fields[size_t(f)].size * fields[size_t(f)].count;
        });
    return out;
}

} // namespace host
