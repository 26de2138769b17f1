// Plain-text point files (.xyz, .pts, .txt): one point per line, separated by spaces, tabs, commas or semicolons.
// Columns: 3 = x y z; 4 = x y z intensity; 6 = x y z r g b; 7 = x y z intensity r g b (colour 0–255). Lines starting
// with '#' or "//" are comments; a first line that is not numeric is a column header. In .pts files the first line is
// the point count, and the count must match the lines that follow.
#include "io/read_util.h"
#include "io/scan_stream.h"

#include <algorithm>
#include <cmath>

namespace host {

Status streamXyzRaw(const std::filesystem::path& path, size_t chunkPoints, RawScan& head, const ScanChunkFn& onChunk) {
    const std::string file = path.string();
    auto inR = ioutil::ByteStream::open(path);
    if (!inR) return inR.error();
    ioutil::ByteStream& in = *inR;
    const bool isPts = ioutil::lower(path.extension().string()) == ".pts";

    head.source = file;
    RawScan out; // the chunk
    chunkPoints = std::max<size_t>(1, chunkPoints);
    size_t lineNo = 0, columns = 0, total = 0;
    std::optional<size_t> declared;
    bool sawData = false;
    std::string_view line;
    auto flush = [&]() -> Status {
        if (out.xyz.empty()) return Ok{};
        WS_TRY(onChunk(out));
        out.xyz.clear();
        out.intensity.clear();
        out.colour.clear();
        return Ok{};
    };
    while (in.nextLine(line)) {
        ++lineNo;
        auto f = ioutil::splitFields(line);
        if (f.empty() || f[0][0] == '#' || f[0].rfind("//", 0) == 0) continue;
        const std::string where = file + ": line " + std::to_string(lineNo);
        if (isPts && !declared && !sawData) {
            double c = 0;
            if (f.size() != 1 || !ioutil::parseNumber(f[0], c) || c < 0 || c != std::floor(c))
                return Error::badInput(where + ": a .pts file starts with its point count, got " +
                                       ioutil::quoted(line));
            // Every point takes a line of at least "0 0 0": a count beyond that is refused before the cast, which
            // would be undefined for 1e30, and before any memory is reserved for it.
            WS_TRY(ioutil::checkCount(file, "points (count line)", c, 6, size_t(in.size() - in.offset()) + 1));
            declared = static_cast<size_t>(c);
            continue;
        }
        double v[7];
        bool numeric = f.size() <= 7;
        for (size_t k = 0; numeric && k < f.size(); ++k) numeric = ioutil::parseNumber(f[k], v[k]);
        if (!numeric) {
            if (!sawData && lineNo == 1) continue; // a column header such as "X Y Z"
            return Error::badInput(where + ": not a row of numbers: " + ioutil::quoted(line));
        }
        if (!sawData) {
            columns = f.size();
            if (columns != 3 && columns != 4 && columns != 6 && columns != 7)
                return Error::badInput(
                    where + ": " + std::to_string(columns) +
                    " columns; expected 3 (x y z), 4 (+ intensity), 6 (+ r g b) or 7 (+ intensity r g b)");
            sawData = true;
        } else if (f.size() != columns) {
            return Error::badInput(where + ": " + std::to_string(f.size()) + " columns where earlier lines have " +
                                   std::to_string(columns));
        }
        out.xyz.emplace_back(v[0], v[1], v[2]);
        if (columns == 4 || columns == 7) out.intensity.push_back(static_cast<float>(v[3]));
        if (columns >= 6) {
            const size_t c0 = columns == 7 ? 4 : 3;
            auto ch = [&](double x) {
                return static_cast<uint8_t>(std::lround(std::clamp(std::isfinite(x) ? x : 0.0, 0.0, 255.0)));
            };
            out.colour.emplace_back(ch(v[c0]), ch(v[c0 + 1]), ch(v[c0 + 2]));
        }
        ++total;
        if (out.xyz.size() >= chunkPoints) WS_TRY(flush());
    }
    WS_TRY(flush());
    if (declared && *declared != total)
        return Error::badInput(file + ": the count line says " + std::to_string(*declared) + " points, the file has " +
                               std::to_string(total));
    return Ok{};
}

Result<RawScan> readXyzRaw(const std::filesystem::path& path) {
    RawScan out;
    WS_TRY(streamXyzRaw(path, SIZE_MAX, out, [&](RawScan& chunk) {
        appendChunk(out, chunk);
        return Status(Ok{});
    }));
    return out;
}

} // namespace host
