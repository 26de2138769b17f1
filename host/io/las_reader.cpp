// LAS 1.2–1.4 reader, point data formats 0–10: X Y Z (scaled integers, scale and offset applied), intensity (scaled
// to [0, 1]) and RGB where the format has it. LAZ (LASzip-compressed) files get a clear error.
#include "io/read_util.h"
#include "io/scan_stream.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace host {

namespace {
constexpr size_t MIN_RECORD[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
constexpr int RGB_OFFSET[11] = {-1, -1, 20, 28, -1, 28, -1, 30, 30, -1, 30};
const char* const LAZ_MESSAGE =
    "compressed LAS is not supported, decompress it first (e.g. laszip -i in.laz -o out.las)";
} // namespace

Status streamLasRaw(const std::filesystem::path& path, size_t chunkPoints, RawScan& head, const ScanChunkFn& onChunk) {
    const std::string file = path.string();
    if (ioutil::lower(path.extension().string()) == ".laz") return Error::badInput(file + ": " + LAZ_MESSAGE);
    auto inR = ioutil::ByteStream::open(path);
    if (!inR) return inR.error();
    ioutil::ByteStream& in = *inR;
    const uint64_t fileSize = in.size();
    if (fileSize < 227)
        return Error::badInput(file + ": too short for a LAS header (" + std::to_string(fileSize) + " bytes)");
    if (!in.ensure(375 <= fileSize ? 375 : size_t(fileSize))) return Error::runtime(file + ": read failed");
    const uint8_t* buf = in.data(); // the header's first 227 (up to 375) bytes
    if (std::memcmp(buf, "LASF", 4) != 0) return Error::badInput(file + ": not a LAS file (no 'LASF' signature)");
    const uint8_t major = buf[24], minor = buf[25];
    if (major != 1 || minor > 4)
        return Error::badInput(file + ": LAS version " + std::to_string(major) + "." + std::to_string(minor) +
                               " is not supported (1.0–1.4 are)");
    auto u16 = [&](size_t o) { return ioutil::loadScalar<uint16_t>(&buf[o], false); };
    auto u32 = [&](size_t o) { return ioutil::loadScalar<uint32_t>(&buf[o], false); };
    auto f64 = [&](size_t o) { return ioutil::loadScalar<double>(&buf[o], false); };
    const size_t headerSize = u16(94);
    const size_t dataOffset = u32(96);
    const uint8_t formatByte = buf[104];
    const size_t recordLength = u16(105);
    uint64_t count = u32(107);
    // LASzip marks compressed points by setting bit 7 of the format (bit 6 too in its 1.4 compatibility mode) on one
    // of the formats 0-10; any other value (99, say) is a point format that does not exist, not a compressed one.
    if ((formatByte & 0xC0) && (formatByte & 0x3F) <= 10) return Error::badInput(file + ": " + LAZ_MESSAGE);
    const unsigned format = formatByte;
    if (format > 10)
        return Error::badInput(file + ": unsupported point data format " + std::to_string(format) +
                               " (formats 0–10 are read)");
    if (headerSize < 227 || headerSize > fileSize)
        return Error::badInput(file + ": bad header size " + std::to_string(headerSize));
    if (minor >= 4 && headerSize >= 375) {
        const uint64_t count64 = ioutil::loadScalar<uint64_t>(&buf[247], false);
        if (count64 != 0) count = count64;
    }
    if (recordLength < MIN_RECORD[format])
        return Error::badInput(file + ": point record length " + std::to_string(recordLength) +
                               " is shorter than format " + std::to_string(format) + "'s " +
                               std::to_string(MIN_RECORD[format]) + " bytes");
    if (dataOffset < headerSize || dataOffset > fileSize)
        return Error::badInput(file + ": offset to point data " + std::to_string(dataOffset) +
                               " lies outside the file");
    const glm::dvec3 scale(f64(131), f64(139), f64(147));
    const glm::dvec3 offset(f64(155), f64(163), f64(171));
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(scale[a]) || scale[a] == 0 || !std::isfinite(offset[a]))
            return Error::badInput(file + ": bad scale or offset in the header");
    const uint64_t avail = (fileSize - dataOffset) / recordLength;
    if (avail < count)
        return Error::badInput(file + ": file ends after " + std::to_string(avail) + " of " + std::to_string(count) +
                               " points (truncated, or a wrong point count in the header)");
    head.source = file;
    const size_t n = static_cast<size_t>(count);
    const int rgb = RGB_OFFSET[format];
    auto readFailed = [&](size_t i) {
        return Error::badInput(file + ": file ends after " + std::to_string(i) + " of " + std::to_string(n) +
                               " points (a read failed)");
    };
    // The spec says 16-bit colour, but many writers store 0–255; scale only when values exceed 255: the largest
    // channel first, in a pass of its own over the records.
    uint16_t maxChannel = 0;
    if (rgb >= 0) {
        auto pre = ioutil::ByteStream::open(path);
        if (!pre) return pre.error();
        if (!pre->skip(dataOffset)) return readFailed(0);
        for (size_t i = 0; i < n; ++i) {
            if (!pre->ensure(recordLength)) return readFailed(i);
            for (int c = 0; c < 3; ++c)
                maxChannel = std::max(maxChannel, ioutil::loadScalar<uint16_t>(pre->data() + rgb + 2 * c, false));
            pre->advance(recordLength);
        }
    }
    const bool wide = maxChannel > 255;
    if (!in.skip(dataOffset)) return readFailed(0);
    RawScan out; // the chunk
    chunkPoints = std::max<size_t>(1, chunkPoints);
    for (size_t b = 0; b < n; b += chunkPoints) {
        const size_t k = std::min(chunkPoints, n - b);
        out.xyz.resize(k);
        out.intensity.resize(k);
        if (rgb >= 0) out.colour.resize(k);
        for (size_t i = 0; i < k; ++i) {
            if (!in.ensure(recordLength)) return readFailed(b + i);
            const uint8_t* r = in.data();
            const int32_t x = ioutil::loadScalar<int32_t>(r, false), y = ioutil::loadScalar<int32_t>(r + 4, false),
                          z = ioutil::loadScalar<int32_t>(r + 8, false);
            out.xyz[i] = glm::dvec3(x, y, z) * scale + offset;
            out.intensity[i] = static_cast<float>(ioutil::loadScalar<uint16_t>(r + 12, false)) / 65535.0f;
            if (rgb >= 0)
                for (int c = 0; c < 3; ++c) {
                    const uint16_t v = ioutil::loadScalar<uint16_t>(r + rgb + 2 * c, false);
                    out.colour[i][c] = static_cast<uint8_t>(wide ? v >> 8 : v);
                }
            in.advance(recordLength);
        }
        WS_TRY(onChunk(out));
    }
    return Ok{};
}

Result<RawScan> readLasRaw(const std::filesystem::path& path) {
    RawScan out;
    WS_TRY(streamLasRaw(path, SIZE_MAX, out, [&](RawScan& chunk) {
        appendChunk(out, chunk);
        return Status(Ok{});
    }));
    return out;
}

} // namespace host
