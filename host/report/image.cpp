#include "report/image.h"

#include <zlib.h>

#include <array>
#include <cstring>
#include <fstream>
#include <unordered_set>

namespace host {

namespace {

void putU32(std::vector<uint8_t>& out, uint32_t v) {
    out.push_back(static_cast<uint8_t>(v >> 24));
    out.push_back(static_cast<uint8_t>(v >> 16));
    out.push_back(static_cast<uint8_t>(v >> 8));
    out.push_back(static_cast<uint8_t>(v));
}

uint32_t getU32(const uint8_t* p) {
    return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}

void putChunk(std::vector<uint8_t>& out, const char type[4], const std::vector<uint8_t>& data) {
    putU32(out, static_cast<uint32_t>(data.size()));
    size_t start = out.size();
    out.insert(out.end(), type, type + 4);
    out.insert(out.end(), data.begin(), data.end());
    uLong crc = crc32(0L, out.data() + start, static_cast<uInt>(out.size() - start));
    putU32(out, static_cast<uint32_t>(crc));
}

constexpr std::array<uint8_t, 8> SIGNATURE = {137, 80, 78, 71, 13, 10, 26, 10};

int paeth(int a, int b, int c) {
    int p = a + b - c;
    int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
    if (pa <= pb && pa <= pc) return a;
    return pb <= pc ? b : c;
}

} // namespace

Result<std::vector<uint8_t>> encodePng(const Image& image) {
    if (image.width <= 0 || image.height <= 0 ||
        image.pixels.size() != static_cast<size_t>(image.width) * static_cast<size_t>(image.height))
        return Error::runtime("cannot encode an empty or inconsistent image as PNG");
    const size_t rowBytes = static_cast<size_t>(image.width) * 4 + 1;
    std::vector<uint8_t> raw(rowBytes * static_cast<size_t>(image.height));
    for (int y = 0; y < image.height; ++y) {
        uint8_t* row = raw.data() + rowBytes * static_cast<size_t>(y);
        row[0] = 0; // filter: none
        std::memcpy(row + 1, &image.pixels[static_cast<size_t>(y) * static_cast<size_t>(image.width)],
                    static_cast<size_t>(image.width) * 4);
    }
    uLongf compressedSize = compressBound(static_cast<uLong>(raw.size()));
    std::vector<uint8_t> compressed(compressedSize);
    if (compress2(compressed.data(), &compressedSize, raw.data(), static_cast<uLong>(raw.size()), 6) != Z_OK)
        return Error::runtime("PNG compression failed");
    compressed.resize(compressedSize);

    std::vector<uint8_t> out(SIGNATURE.begin(), SIGNATURE.end());
    std::vector<uint8_t> ihdr;
    putU32(ihdr, static_cast<uint32_t>(image.width));
    putU32(ihdr, static_cast<uint32_t>(image.height));
    ihdr.insert(ihdr.end(), {8, 6, 0, 0, 0}); // 8-bit, RGBA, deflate, adaptive filters, no interlace
    putChunk(out, "IHDR", ihdr);
    putChunk(out, "IDAT", compressed);
    putChunk(out, "IEND", {});
    return out;
}

Status writePng(const Image& image, const std::filesystem::path& path) {
    auto encoded = encodePng(image);
    if (!encoded) return encoded.error().withContext(path.string());
    const std::vector<uint8_t>& out = *encoded;
    std::ofstream f(path, std::ios::binary);
    if (!f) return Error::runtime(path.string() + ": cannot open for writing");
    f.write(reinterpret_cast<const char*>(out.data()), static_cast<std::streamsize>(out.size()));
    if (!f) return Error::runtime(path.string() + ": write failed");
    return Ok{};
}

Result<Image> readPng(const std::filesystem::path& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) return Error::badInput(path.string() + ": cannot open");
    std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    const std::string name = path.string();
    if (bytes.size() < 8 || !std::equal(SIGNATURE.begin(), SIGNATURE.end(), bytes.begin()))
        return Error::badInput(name + ": not a PNG file (bad signature)");
    size_t pos = 8;
    uint32_t width = 0, height = 0;
    int colourType = -1;
    std::vector<uint8_t> idat;
    bool sawEnd = false;
    while (pos + 12 <= bytes.size()) {
        uint32_t len = getU32(&bytes[pos]);
        if (pos + 12 + len > bytes.size()) return Error::badInput(name + ": truncated PNG chunk");
        const uint8_t* type = &bytes[pos + 4];
        const uint8_t* data = &bytes[pos + 8];
        uLong crc = crc32(0L, type, len + 4);
        if (crc != getU32(data + len)) return Error::badInput(name + ": PNG chunk CRC mismatch");
        if (std::memcmp(type, "IHDR", 4) == 0) {
            if (len != 13) return Error::badInput(name + ": bad IHDR");
            width = getU32(data);
            height = getU32(data + 4);
            if (data[8] != 8) return Error::badInput(name + ": only 8-bit PNGs are read");
            colourType = data[9];
            if (colourType != 2 && colourType != 6) return Error::badInput(name + ": only RGB/RGBA PNGs are read");
            if (data[12] != 0) return Error::badInput(name + ": interlaced PNGs are not read");
        } else if (std::memcmp(type, "IDAT", 4) == 0) {
            idat.insert(idat.end(), data, data + len);
        } else if (std::memcmp(type, "IEND", 4) == 0) {
            sawEnd = true;
            break;
        }
        pos += 12 + len;
    }
    if (colourType < 0 || width == 0 || height == 0 || width > 65536 || height > 65536)
        return Error::badInput(name + ": missing or bad IHDR");
    if (!sawEnd) return Error::badInput(name + ": truncated PNG (no IEND)");
    const size_t channels = colourType == 6 ? 4 : 3;
    const size_t rowBytes = width * channels;
    std::vector<uint8_t> raw((rowBytes + 1) * height);
    uLongf rawSize = static_cast<uLongf>(raw.size());
    if (uncompress(raw.data(), &rawSize, idat.data(), static_cast<uLong>(idat.size())) != Z_OK || rawSize != raw.size())
        return Error::badInput(name + ": corrupt PNG image data");
    Image img(static_cast<int>(width), static_cast<int>(height));
    std::vector<uint8_t> prev(rowBytes, 0), cur(rowBytes);
    for (uint32_t y = 0; y < height; ++y) {
        const uint8_t* src = raw.data() + y * (rowBytes + 1);
        const uint8_t filter = src[0];
        for (size_t i = 0; i < rowBytes; ++i) {
            int a = i >= channels ? cur[i - channels] : 0;
            int b = prev[i];
            int c = i >= channels ? prev[i - channels] : 0;
            int x = src[1 + i];
            switch (filter) {
            case 0:
                break;
            case 1:
                x += a;
                break;
            case 2:
                x += b;
                break;
            case 3:
                x += (a + b) / 2;
                break;
            case 4:
                x += paeth(a, b, c);
                break;
            default:
                return Error::badInput(name + ": bad PNG filter type");
            }
            cur[i] = static_cast<uint8_t>(x);
        }
        for (uint32_t x = 0; x < width; ++x) {
            Rgba& p = img.at(static_cast<int>(x), static_cast<int>(y));
            p.r = cur[x * channels];
            p.g = cur[x * channels + 1];
            p.b = cur[x * channels + 2];
            p.a = channels == 4 ? cur[x * channels + 3] : 255;
        }
        std::swap(prev, cur);
    }
    return img;
}

size_t countDistinctColours(const Image& image) {
    std::unordered_set<uint32_t> seen;
    for (const auto& p : image.pixels)
        seen.insert((uint32_t(p.r) << 24) | (uint32_t(p.g) << 16) | (uint32_t(p.b) << 8) | p.a);
    return seen.size();
}

} // namespace host
