#pragma once
// RGBA8 images and PNG files, for the report's pictures and plots. Pure C++ over zlib; no GPU, no UI toolkit.

#include "core/result.h"

#include <cstdint>
#include <filesystem>
#include <vector>

namespace host {

struct Rgba {
    uint8_t r = 0, g = 0, b = 0, a = 255;
    bool operator==(const Rgba&) const = default;
};

struct Image {
    int width = 0;
    int height = 0;
    std::vector<Rgba> pixels; ///< row-major, top row first

    Image() = default;
    Image(int w, int h, Rgba fill = {255, 255, 255, 255})
        : width(w), height(h), pixels(static_cast<size_t>(w) * static_cast<size_t>(h), fill) {}
    Rgba& at(int x, int y) {
        return pixels[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)];
    }
    const Rgba& at(int x, int y) const {
        return pixels[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)];
    }
    bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
};

/// The bytes of an 8-bit RGBA PNG of the image (what writePng writes). Runtime error for an empty image.
Result<std::vector<uint8_t>> encodePng(const Image& image);
/// Writes an 8-bit RGBA PNG. Errors name the file.
Status writePng(const Image& image, const std::filesystem::path& path);

/// Reads an 8-bit RGB or RGBA, non-interlaced PNG (what writePng and most tools write). Errors name the file and
/// the problem (bad signature, truncated chunk, CRC mismatch, unsupported format).
Result<Image> readPng(const std::filesystem::path& path);

/// Number of distinct colours in the image (for "not blank" checks).
size_t countDistinctColours(const Image& image);

} // namespace host
