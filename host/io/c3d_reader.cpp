#include "io/c3d_reader.h"

#include "io/read_util.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

namespace host {
namespace {

constexpr double NaN = std::numeric_limits<double>::quiet_NaN();
constexpr size_t BLOCK = 512;

// Reads integers and floats in the file's processor format.
class Decoder {
  public:
    Decoder(const std::vector<uint8_t>& b, C3dProcessor p) : m_b(b), m_p(p) {}
    int16_t i16(size_t at) const {
        const uint16_t v =
            m_p == C3dProcessor::Mips ? uint16_t(m_b[at] << 8 | m_b[at + 1]) : uint16_t(m_b[at + 1] << 8 | m_b[at]);
        return int16_t(v);
    }
    uint16_t u16(size_t at) const { return uint16_t(i16(at)); }
    float f32(size_t at) const {
        uint8_t c[4];
        if (m_p == C3dProcessor::Intel) {
            std::memcpy(c, &m_b[at], 4);
        } else if (m_p == C3dProcessor::Mips) {
            c[0] = m_b[at + 3], c[1] = m_b[at + 2], c[2] = m_b[at + 1], c[3] = m_b[at];
        } else {
            // DEC (VAX F): the 16-bit halves are swapped and the exponent is biased by 2 more than IEEE's.
            c[0] = m_b[at + 2], c[1] = m_b[at + 3], c[2] = m_b[at], c[3] = m_b[at + 1];
        }
        float f;
        std::memcpy(&f, c, 4);
        return m_p == C3dProcessor::Dec ? f / 4.0f : f;
    }

  private:
    const std::vector<uint8_t>& m_b;
    C3dProcessor m_p;
};

std::string upper(std::string s) {
    for (char& c : s) c = char(std::toupper(static_cast<unsigned char>(c)));
    return s;
}
std::string rtrim(std::string s) {
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
    size_t b = 0;
    while (b < s.size() && s[b] == ' ') ++b;
    return s.substr(b);
}

Error bad(const std::string& src, const std::string& what) {
    return Error::badInput(src + ": " + what);
}

Result<C3dParameters> parseParameters(const std::vector<uint8_t>& b, size_t start, size_t end, const Decoder& dec,
                                      const std::string& src) {
    C3dParameters params;
    std::map<int, std::string> groups;
    struct Pending {
        int group;
        std::string name;
        C3dParameter value;
    };
    std::vector<Pending> pending;
    size_t pos = start + 4;
    for (int guard = 0; guard < 100000; ++guard) {
        if (pos + 2 > end)
            return bad(src, "parameter block: entry at byte " + std::to_string(pos) + " runs past the section");
        const int nameLen = std::abs(int(int8_t(b[pos])));
        const int id = int(int8_t(b[pos + 1]));
        if (nameLen == 0) break;
        if (pos + 2 + size_t(nameLen) + 2 > end)
            return bad(src, "parameter block: name at byte " + std::to_string(pos) + " runs past the section");
        std::string name(reinterpret_cast<const char*>(&b[pos + 2]), size_t(nameLen));
        for (char c : name)
            if (!std::isprint(static_cast<unsigned char>(c)))
                return bad(src,
                           "parameter block: entry at byte " + std::to_string(pos) + " has a name that is not text");
        const size_t offPos = pos + 2 + size_t(nameLen);
        const int next = int(dec.u16(offPos));
        size_t p = offPos + 2;
        if (id < 0) {
            groups[-id] = upper(name);
        } else if (id > 0) {
            if (p + 2 > end) return bad(src, "parameter " + name + " runs past the parameter section");
            C3dParameter par;
            par.type = int(int8_t(b[p]));
            const int nd = int(b[p + 1]);
            p += 2;
            if (par.type != -1 && par.type != 1 && par.type != 2 && par.type != 4)
                return bad(src, "parameter " + name + " has an invalid type " + std::to_string(par.type) +
                                    " (wrong parameter block)");
            if (p + size_t(nd) > end) return bad(src, "parameter " + name + " runs past the parameter section");
            // The element count, capped at the section's size as it grows: up to 255 dimensions of up to 255 each
            // would wrap a size_t and pass the bounds check below.
            size_t count = 1;
            for (int k = 0; k < nd; ++k) {
                par.dims.push_back(int(b[p + size_t(k)]));
                count = std::min(count * size_t(b[p + size_t(k)]), end + 1);
            }
            p += size_t(nd);
            const size_t elem = size_t(std::abs(par.type));
            if (p + count * elem > end)
                return bad(src, "parameter " + name + "'s data runs past the parameter section");
            if (par.type == -1) {
                const size_t len = nd == 0 ? 1 : size_t(par.dims[0]);
                const size_t n = len == 0 ? 0 : count / len;
                for (size_t k = 0; k < n; ++k)
                    par.strings.push_back(rtrim(std::string(reinterpret_cast<const char*>(&b[p + k * len]), len)));
            } else {
                for (size_t k = 0; k < count; ++k) {
                    const size_t at = p + k * elem;
                    if (par.type == 1)
                        par.numbers.push_back(double(b[at]));
                    else if (par.type == 2)
                        par.numbers.push_back(double(dec.i16(at)));
                    else
                        par.numbers.push_back(double(dec.f32(at)));
                }
            }
            pending.push_back({id, upper(name), std::move(par)});
        }
        if (next == 0) break;
        const size_t nextPos = offPos + size_t(next);
        if (nextPos <= pos || nextPos > end)
            return bad(src, "parameter block: entry '" + name + "' points outside the section (wrong parameter block)");
        pos = nextPos;
    }
    for (auto& pp : pending) {
        auto g = groups.find(pp.group);
        const std::string gname = g == groups.end() ? "GROUP" + std::to_string(pp.group) : g->second;
        params[gname + ":" + pp.name] = std::move(pp.value);
    }
    return params;
}

const C3dParameter* find(const C3dParameters& p, const std::string& key) {
    auto it = p.find(key);
    return it == p.end() ? nullptr : &it->second;
}

std::optional<double> number(const C3dParameters& p, const std::string& key) {
    const auto* par = find(p, key);
    if (!par || par->numbers.empty() || !std::isfinite(par->numbers[0])) return std::nullopt;
    return par->numbers[0];
}

// A length parameter in millimetres (gait-lab convention) as metres; values below 3 are taken as metres already.
std::optional<double> lengthMetres(const C3dParameters& p, std::initializer_list<const char*> keys) {
    for (const char* k : keys) {
        auto v = number(p, k);
        if (v && *v > 0) return *v > 3 ? *v / 1000.0 : *v;
    }
    return std::nullopt;
}

/// The header's processor and parameter section, and the parameters in it.
struct ParameterSection {
    size_t paramBlock = 0; ///< first block of the section (1-based)
    size_t nblocks = 0;    ///< its length in blocks
};

Result<ParameterSection> parseHeaderAndParameters(const std::vector<uint8_t>& b, const std::string& src, C3dFile& out) {
    if (b.size() < 2 * BLOCK) return bad(src, "not a C3D file (shorter than the header and one parameter block)");
    if (b[1] != 0x50) return bad(src, "not a C3D file (the header's key byte is not 0x50)");
    ParameterSection sec;
    sec.paramBlock = b[0];
    if (sec.paramBlock < 2)
        return bad(src, "the header points to parameter block " + std::to_string(sec.paramBlock) +
                            " (wrong parameter block)");
    const size_t pstart = (sec.paramBlock - 1) * BLOCK;
    if (pstart + 4 > b.size())
        return bad(src, "the parameter section lies past the end of the file (wrong parameter block)");
    const int proc = int(b[pstart + 3]);
    if (proc == 84)
        out.processor = C3dProcessor::Intel;
    else if (proc == 85)
        out.processor = C3dProcessor::Dec;
    else if (proc == 86)
        out.processor = C3dProcessor::Mips;
    else
        return bad(src, "unknown processor type " + std::to_string(proc) +
                            " in the parameter block (expected 84 Intel, 85 DEC or 86 MIPS; wrong parameter block)");
    sec.nblocks = b[pstart + 2];
    if (sec.nblocks == 0) return bad(src, "the parameter section declares zero blocks (wrong parameter block)");
    const size_t pend = std::min(b.size(), pstart + sec.nblocks * BLOCK);
    const Decoder dec(b, out.processor);
    auto paramsR = parseParameters(b, pstart, pend, dec, src);
    if (!paramsR) return paramsR.error();
    out.parameters = std::move(*paramsR);
    return sec;
}

/// The points' layout: header values, the POINT group where it is more precise.
struct PointLayout {
    size_t nPoints = 0;
    int analogPerFrame = 0;
    int first = 0; ///< the header's first frame
    double scale = 0, rate = 0;
    size_t dataStart = 0; ///< first block of the data section (1-based)
    long frames = 0;
    std::vector<std::string> labels;
    std::vector<bool> isAngle; ///< angle outputs rather than markers
};

Result<PointLayout> pointLayout(const Decoder& dec, const C3dParameters& P, const ParameterSection& sec,
                                const std::string& src) {
    PointLayout L;
    const int nPointsHdr = dec.u16(2);
    L.analogPerFrame = dec.u16(4);
    L.first = dec.u16(6);
    const int last = dec.u16(8);
    const double scaleHdr = double(dec.f32(12));
    const size_t dataBlock = dec.u16(16);
    const double rateHdr = double(dec.f32(20));
    const auto* usedP = find(P, "POINT:USED");
    const auto* labelsP = find(P, "POINT:LABELS");
    if (!usedP || usedP->numbers.empty() || !labelsP)
        return bad(src, "the parameter section lacks POINT:USED or POINT:LABELS (wrong parameter block)");
    L.nPoints = size_t(uint16_t(int16_t(usedP->numbers[0])));
    const size_t nPoints = L.nPoints;
    if (nPoints != size_t(nPointsHdr))
        return bad(src, "POINT:USED (" + std::to_string(nPoints) + ") disagrees with the header's point count (" +
                            std::to_string(nPointsHdr) + "; wrong parameter block)");
    L.scale = number(P, "POINT:SCALE").value_or(scaleHdr);
    L.rate = number(P, "POINT:RATE").value_or(rateHdr);
    if (!(L.rate > 0 && L.rate < 1e5)) return bad(src, "the point rate " + std::to_string(L.rate) + " Hz is not valid");
    L.dataStart = dataBlock;
    if (auto ds = number(P, "POINT:DATA_START")) L.dataStart = size_t(uint16_t(int16_t(*ds)));
    if (L.dataStart < sec.paramBlock + sec.nblocks)
        return bad(src, "the data section (block " + std::to_string(L.dataStart) + ") overlaps the parameter section");
    L.frames = long(last) - long(L.first) + 1;
    if (auto fr = number(P, "POINT:FRAMES")) {
        long v = long(*fr);
        if (v < 0) v += 65536; // int16 counts above 32767
        if (v > L.frames) L.frames = v;
    }
    if (L.frames <= 0) return bad(src, "the file declares zero frames");

    L.labels = labelsP->strings;
    for (int k = 2; k <= 9; ++k)
        if (const auto* more = find(P, "POINT:LABELS" + std::to_string(k)))
            L.labels.insert(L.labels.end(), more->strings.begin(), more->strings.end());
    L.labels.resize(nPoints);
    for (size_t i = 0; i < nPoints; ++i)
        if (L.labels[i].empty()) L.labels[i] = "POINT" + std::to_string(i + 1);
    // Points that are angles: POINT:ANGLES if the file lists them, else labels ending in "Angles".
    L.isAngle.assign(nPoints, false);
    if (const auto* a = find(P, "POINT:ANGLES"); a && !a->strings.empty()) {
        for (size_t i = 0; i < nPoints; ++i)
            L.isAngle[i] = std::find(a->strings.begin(), a->strings.end(), L.labels[i]) != a->strings.end();
    } else {
        for (size_t i = 0; i < nPoints; ++i) {
            const std::string u = upper(L.labels[i]);
            L.isAngle[i] = u.size() > 6 && u.compare(u.size() - 6, 6, "ANGLES") == 0;
        }
    }
    return L;
}

/// The data section: the markers (metres) and angle outputs (radians) of every frame.
Status readPointData(const std::vector<uint8_t>& b, const Decoder& dec, const PointLayout& L, double toMetres,
                     const std::string& src, Clip& clip) {
    const size_t nPoints = L.nPoints;
    const long frames = L.frames;
    const bool isFloat = L.scale < 0;
    const size_t word = isFloat ? 4 : 2;
    const size_t frameBytes = (nPoints * 4 + size_t(L.analogPerFrame)) * word;
    const size_t dstart = (L.dataStart - 1) * BLOCK;
    const size_t need = dstart + frameBytes * size_t(frames);
    if (need > b.size())
        return bad(src,
                   "the data section holds " +
                       std::to_string(b.size() > dstart ? (b.size() - dstart) / std::max<size_t>(1, frameBytes) : 0) +
                       " of the " + std::to_string(frames) + " frames declared (truncated file)");
    clip.source = src;
    clip.frameTime = 1.0 / L.rate;
    clip.frameCount = size_t(frames);
    std::vector<size_t> markerIdx(nPoints, SIZE_MAX);
    for (size_t i = 0; i < nPoints; ++i) {
        if (L.isAngle[i]) {
            clip.angleOutputs[L.labels[i]].assign(size_t(frames), glm::dvec3(NaN));
        } else {
            markerIdx[i] = clip.markerNames.size();
            clip.markerNames.push_back(L.labels[i]);
        }
    }
    clip.markers.assign(size_t(frames) * clip.markerNames.size(), glm::dvec3(NaN));
    const double s = std::abs(L.scale);
    constexpr double DEG = 3.14159265358979323846 / 180.0;
    for (size_t f = 0; f < size_t(frames); ++f) {
        const size_t base = dstart + f * frameBytes;
        for (size_t i = 0; i < nPoints; ++i) {
            const size_t at = base + i * 4 * word;
            glm::dvec3 v;
            double residual;
            if (isFloat) {
                v = glm::dvec3(dec.f32(at), dec.f32(at + 4), dec.f32(at + 8));
                residual = double(dec.f32(at + 12));
            } else {
                v = glm::dvec3(dec.i16(at), dec.i16(at + 2), dec.i16(at + 4)) * s;
                residual = dec.i16(at + 6);
            }
            // A negative residual marks a sample the cameras did not see; all-zero coordinates mean the same.
            const bool valid = residual >= 0 && !(v.x == 0 && v.y == 0 && v.z == 0) && std::isfinite(v.x) &&
                               std::isfinite(v.y) && std::isfinite(v.z);
            if (!valid) continue;
            if (L.isAngle[i])
                clip.angleOutputs[L.labels[i]][f] = v * DEG;
            else
                clip.markers[f * clip.markerNames.size() + markerIdx[i]] = v * toMetres;
        }
    }
    return Ok{};
}

/// Events: times are seconds from the capture's start; the trial starts at the header's first frame.
void readEvents(const C3dParameters& P, int first, double rate, Clip& clip) {
    const auto* evUsed = find(P, "EVENT:USED");
    const auto* evCtx = find(P, "EVENT:CONTEXTS");
    const auto* evLab = find(P, "EVENT:LABELS");
    const auto* evTime = find(P, "EVENT:TIMES");
    if (!evUsed || !evCtx || !evLab || !evTime || evUsed->numbers.empty()) return;
    const size_t n = size_t(std::max(0.0, evUsed->numbers[0]));
    const double t0 = double(first - 1) / rate;
    for (size_t k = 0;
         k < n && k < evCtx->strings.size() && k < evLab->strings.size() && 2 * k + 1 < evTime->numbers.size(); ++k) {
        ClipEvent e;
        e.context = evCtx->strings[k];
        e.label = evLab->strings[k];
        e.time = evTime->numbers[2 * k] * 60.0 + evTime->numbers[2 * k + 1] - t0;
        clip.events.push_back(e);
    }
    std::sort(clip.events.begin(), clip.events.end(),
              [](const ClipEvent& a, const ClipEvent& c) { return a.time < c.time; });
}

/// The subject's measurements from the PROCESSING and SUBJECTS groups.
void readSubject(const C3dParameters& P, SubjectParameters& sp) {
    sp.height = lengthMetres(P, {"PROCESSING:HEIGHT", "SUBJECTS:HEIGHT"});
    if (auto m = number(P, "PROCESSING:BODYMASS"); m && *m > 0) sp.mass = *m;
    sp.legLengthL = lengthMetres(P, {"PROCESSING:LLEGLENGTH"});
    sp.legLengthR = lengthMetres(P, {"PROCESSING:RLEGLENGTH"});
    sp.kneeWidthL = lengthMetres(P, {"PROCESSING:LKNEEWIDTH"});
    sp.kneeWidthR = lengthMetres(P, {"PROCESSING:RKNEEWIDTH"});
    sp.ankleWidthL = lengthMetres(P, {"PROCESSING:LANKLEWIDTH"});
    sp.ankleWidthR = lengthMetres(P, {"PROCESSING:RANKLEWIDTH"});
    sp.markerDiameter = lengthMetres(P, {"PROCESSING:MARKERDIAMETER"});
    if (const auto* nm = find(P, "SUBJECTS:NAMES"); nm && !nm->strings.empty()) sp.name = nm->strings[0];
}

} // namespace

Result<C3dFile> parseC3d(const std::vector<uint8_t>& b, const std::string& src) {
    // 1. Header and parameter section; 2. the points' layout.
    C3dFile out;
    auto sec = parseHeaderAndParameters(b, src, out);
    if (!sec) return sec.error();
    const Decoder dec(b, out.processor);
    const auto& P = out.parameters;
    auto layout = pointLayout(dec, P, *sec, src);
    if (!layout) return layout.error();
    out.pointScale = layout->scale;
    out.firstFrame = layout->first;
    std::string units = "mm";
    if (const auto* u = find(P, "POINT:UNITS"); u && !u->strings.empty()) units = u->strings[0];
    out.pointUnits = units;
    const std::string lu = upper(units);
    const double toMetres = lu == "M" ? 1.0 : lu == "CM" ? 0.01 : 0.001;

    // 3. Data section; 4. events; 5. subject.
    WS_TRY(readPointData(b, dec, *layout, toMetres, src, out.clip));
    readEvents(P, layout->first, layout->rate, out.clip);
    readSubject(P, out.clip.subject);
    return out;
}

Result<C3dFile> readC3d(const std::filesystem::path& path) {
    auto read = ioutil::readFile(path); // names a folder or a missing file as such
    if (!read) return read.error();
    const std::vector<uint8_t>& bytes = *read;
    auto r = parseC3d(bytes, path.string());
    if (r.ok()) r->clip.name = path.stem().string();
    return r;
}

} // namespace host
