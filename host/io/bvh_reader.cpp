#include "io/bvh_reader.h"

#include "io/read_util.h"

#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace host {
namespace {

enum class Channel { Xpos, Ypos, Zpos, Xrot, Yrot, Zrot };

// Splits the text into whitespace-separated tokens; CR, LF and CRLF all end a line.
class Tokenizer {
  public:
    explicit Tokenizer(std::string_view text) : m_text(text) {}

    bool next(std::string_view& token) {
        skipSpace();
        if (m_pos >= m_text.size()) return false;
        const size_t start = m_pos;
        while (m_pos < m_text.size() && !isSpace(m_text[m_pos])) ++m_pos;
        token = m_text.substr(start, m_pos - start);
        m_tokenLine = m_line;
        return true;
    }
    /// Line of the last token returned (1-based).
    size_t line() const { return m_tokenLine; }
    /// Line the reader is on now (after skipping to the next token).
    size_t peekLine() {
        skipSpace();
        return m_line;
    }
    bool atEnd() {
        skipSpace();
        return m_pos >= m_text.size();
    }

  private:
    static bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }
    void skipSpace() {
        while (m_pos < m_text.size() && isSpace(m_text[m_pos])) {
            const char c = m_text[m_pos++];
            if (c == '\n')
                ++m_line;
            else if (c == '\r') {
                if (m_pos < m_text.size() && m_text[m_pos] == '\n') ++m_pos;
                ++m_line;
            }
        }
    }
    std::string_view m_text;
    size_t m_pos = 0;
    size_t m_line = 1;
    size_t m_tokenLine = 1;
};

struct RawJoint {
    ClipJoint joint;
    std::vector<Channel> channels;
};

Error errAt(const std::string& src, size_t line, const std::string& what) {
    return Error::badInput(src + ": line " + std::to_string(line) + ": " + what);
}

bool toDouble(std::string_view s, double& v) {
    const char* b = s.data();
    const char* e = s.data() + s.size();
    if (b != e && *b == '+') ++b;
    auto [p, ec] = std::from_chars(b, e, v);
    return ec == std::errc() && p == e && std::isfinite(v);
}

glm::dquat axisRotation(Channel c, double degrees) {
    const double h = glm::radians(degrees) * 0.5, s = std::sin(h), w = std::cos(h);
    switch (c) {
    case Channel::Xrot:
        return {w, s, 0, 0};
    case Channel::Yrot:
        return {w, 0, s, 0};
    default:
        return {w, 0, 0, s};
    }
}

double rotationAngle(const glm::dquat& a, const glm::dquat& b) {
    const double d = std::min(1.0, std::abs(glm::dot(a, b)));
    return 2.0 * std::acos(d);
}

// The skeleton's extent along each axis at one frame, in file units (before conversion).
glm::dvec3 poseExtent(const Clip& clip, size_t frame) {
    std::vector<glm::dvec3> p;
    std::vector<glm::dquat> r;
    clip.globalPose(frame, p, r);
    glm::dvec3 lo(1e300), hi(-1e300);
    for (const auto& v : p) {
        lo = glm::min(lo, v);
        hi = glm::max(hi, v);
    }
    return hi - lo;
}

/// A joint's CHANNELS line after the keyword: the count, then that many channel names.
Status parseChannels(Tokenizer& tok, const std::string& src, RawJoint& rj) {
    std::string_view t;
    if (rj.joint.isEndSite) return errAt(src, tok.line(), "an End Site cannot have CHANNELS");
    if (!tok.next(t)) return errAt(src, tok.line(), "file ends inside CHANNELS (truncated hierarchy)");
    double n = 0;
    if (!toDouble(t, n) || n < 0 || n > 6 || n != std::floor(n))
        return errAt(src, tok.line(), "channel count '" + std::string(t) + "' is not a number in 0..6");
    const size_t declLine = tok.line();
    for (int k = 0; k < int(n); ++k) {
        // A channel count larger than the names that follow shows up as a keyword where a name should be.
        if (!tok.next(t)) return errAt(src, declLine, "file ends inside CHANNELS (truncated hierarchy)");
        Channel c;
        if (t == "Xposition")
            c = Channel::Xpos;
        else if (t == "Yposition")
            c = Channel::Ypos;
        else if (t == "Zposition")
            c = Channel::Zpos;
        else if (t == "Xrotation")
            c = Channel::Xrot;
        else if (t == "Yrotation")
            c = Channel::Yrot;
        else if (t == "Zrotation")
            c = Channel::Zrot;
        else
            return errAt(src, tok.line(),
                         "joint '" + rj.joint.name + "' declares " + std::to_string(int(n)) + " channels but '" +
                             std::string(t) + "' is not a channel name");
        if (c <= Channel::Zpos) rj.joint.hasPositionChannels = true;
        rj.channels.push_back(c);
    }
    return Ok{};
}

/// The joints of the hierarchy, in file order, and their channels.
struct Hierarchy {
    std::vector<RawJoint> joints;
    size_t totalChannels = 0;
};

/// ROOT/JOINT/End Site blocks with OFFSET and CHANNELS, after HIERARCHY and up to MOTION.
Result<Hierarchy> parseHierarchy(Tokenizer& tok, const std::string& src) {
    Hierarchy h;
    auto& joints = h.joints;
    std::vector<int> stack; // open joints
    std::string_view t;
    auto readVec3 = [&](glm::dvec3& v) -> Status {
        for (int k = 0; k < 3; ++k) {
            if (!tok.next(t)) return errAt(src, tok.line(), "file ends inside an OFFSET (truncated hierarchy)");
            if (!toDouble(t, v[k]))
                return errAt(src, tok.line(), "OFFSET value '" + std::string(t) + "' is not a number");
        }
        return Ok{};
    };
    bool sawRoot = false;
    while (true) {
        if (!tok.next(t))
            return errAt(src, tok.line(), "file ends inside the hierarchy (truncated; no MOTION section)");
        if (t == "MOTION") break;
        if (t == "ROOT" || t == "JOINT" || t == "End") {
            RawJoint rj;
            if (t == "ROOT") {
                if (!stack.empty()) return errAt(src, tok.line(), "ROOT inside another joint");
                sawRoot = true;
            } else if (stack.empty()) {
                return errAt(src, tok.line(), std::string(t) + " outside any ROOT");
            }
            const bool isEnd = t == "End";
            if (!tok.next(t)) return errAt(src, tok.line(), "file ends after a joint keyword (truncated hierarchy)");
            rj.joint.parent = stack.empty() ? -1 : stack.back();
            if (isEnd) {
                rj.joint.isEndSite = true;
                rj.joint.name = joints[size_t(stack.back())].joint.name + "_End";
            } else {
                rj.joint.name = std::string(t);
            }
            if (!tok.next(t) || t != "{")
                return errAt(src, tok.line(), "expected '{' after joint '" + rj.joint.name + "'");
            stack.push_back(int(joints.size()));
            joints.push_back(std::move(rj));
        } else if (t == "OFFSET") {
            if (stack.empty()) return errAt(src, tok.line(), "OFFSET outside a joint");
            WS_TRY(readVec3(joints[size_t(stack.back())].joint.offset));
        } else if (t == "CHANNELS") {
            if (stack.empty()) return errAt(src, tok.line(), "CHANNELS outside a joint");
            auto& rj = joints[size_t(stack.back())];
            WS_TRY(parseChannels(tok, src, rj));
            h.totalChannels += rj.channels.size();
        } else if (t == "}") {
            if (stack.empty()) return errAt(src, tok.line(), "unbalanced '}'");
            stack.pop_back();
        } else if (t == "Site") {
            return errAt(src, tok.line(), "'Site' without 'End'");
        } else {
            return errAt(src, tok.line(), "unexpected '" + std::string(t) + "' in the hierarchy");
        }
    }
    if (!sawRoot || joints.empty()) return errAt(src, tok.line(), "the hierarchy has no ROOT joint");
    if (!stack.empty())
        return errAt(src, tok.line(), "MOTION before the hierarchy's braces close (truncated hierarchy)");
    return h;
}

/// "Frames: N" and "Frame Time: T" after MOTION.
Status parseMotionHeader(Tokenizer& tok, const std::string& src, size_t& frames, double& frameTime) {
    std::string_view t;
    if (!tok.next(t) || t != "Frames:") return errAt(src, tok.line(), "expected 'Frames:' after MOTION");
    {
        double n = 0;
        if (!tok.next(t) || !toDouble(t, n) || n < 0 || n != std::floor(n) || n > 1e8)
            return errAt(src, tok.line(), "frame count is not a whole number");
        frames = size_t(n);
    }
    if (frames == 0) return errAt(src, tok.line(), "the clip has zero frames");
    if (!tok.next(t) || t != "Frame") return errAt(src, tok.line(), "expected 'Frame Time:'");
    if (!tok.next(t) || t != "Time:") return errAt(src, tok.line(), "expected 'Frame Time:'");
    if (!tok.next(t) || !toDouble(t, frameTime) || frameTime <= 0 || frameTime > 10)
        return errAt(src, tok.line(), "frame time is not a number in (0, 10] s");
    return Ok{};
}

/// The motion data: one line per frame with exactly totalChannels numbers, into the clip's local poses.
Status parseFrames(Tokenizer& tok, const std::string& src, const Hierarchy& h, Clip& clip) {
    std::string_view t;
    const size_t frames = clip.frameCount, nj = h.joints.size(), totalChannels = h.totalChannels;
    std::vector<double> values(totalChannels);
    for (size_t f = 0; f < frames; ++f) {
        if (tok.atEnd())
            return errAt(src, tok.peekLine(),
                         "file ends after " + std::to_string(f) + " of " + std::to_string(frames) +
                             " frames (truncated motion)");
        const size_t line = tok.peekLine();
        for (size_t k = 0; k < totalChannels; ++k) {
            if (!tok.next(t))
                return errAt(src, line,
                             "file ends in frame " + std::to_string(f) + " of " + std::to_string(frames) + " after " +
                                 std::to_string(k) + " of " + std::to_string(totalChannels) +
                                 " values (truncated motion)");
            if (tok.line() != line)
                return errAt(src, line,
                             "frame " + std::to_string(f) + " has " + std::to_string(k) +
                                 " values but the hierarchy declares " + std::to_string(totalChannels) +
                                 " channels (channel count mismatch)");
            if (!toDouble(t, values[k]))
                return errAt(src, line,
                             "value '" + std::string(t) + "' in frame " + std::to_string(f) + " is not a number");
        }
        if (!tok.atEnd() && tok.peekLine() == line)
            return errAt(src, line,
                         "frame " + std::to_string(f) + " has more values than the " + std::to_string(totalChannels) +
                             " channels the hierarchy declares (channel count mismatch)");
        size_t k = 0;
        for (size_t j = 0; j < nj; ++j) {
            glm::dvec3 tr = h.joints[j].joint.offset;
            glm::dquat q(1, 0, 0, 0);
            for (Channel c : h.joints[j].channels) {
                const double v = values[k++];
                if (c <= Channel::Zpos)
                    tr[int(c)] = v; // replaces the offset component
                else
                    q = q * axisRotation(c, v); // channel order is the rotation order (intrinsic)
            }
            clip.localTranslation[f * nj + j] = tr;
            clip.localRotation[f * nj + j] = q; // a product of unit quaternions stays unit (to 1e-15)
        }
    }
    if (!tok.atEnd())
        return errAt(src, tok.peekLine(),
                     "more data after the " + std::to_string(frames) + " frames the header declares");
    return Ok{};
}

/// Drops a calibration frame (T-pose) at the start: a jump of over 45° into frame 1, then under 15° on to frame 2.
void dropCalibrationFrame(Clip& clip) {
    const size_t nj = clip.joints.size();
    if (clip.frameCount < 4) return;
    double jump01 = 0, jump12 = 0;
    for (size_t j = 0; j < nj; ++j) {
        jump01 = std::max(jump01, rotationAngle(clip.localRotation[j], clip.localRotation[nj + j]));
        jump12 = std::max(jump12, rotationAngle(clip.localRotation[nj + j], clip.localRotation[2 * nj + j]));
    }
    if (jump01 > glm::radians(45.0) && jump12 < glm::radians(15.0)) {
        clip.localTranslation.erase(clip.localTranslation.begin(), clip.localTranslation.begin() + long(nj));
        clip.localRotation.erase(clip.localRotation.begin(), clip.localRotation.begin() + long(nj));
        --clip.frameCount;
        clip.droppedLeadingFrames = 1;
    }
}

/// Units and axes, converted once here: to metres (cfg.unitScale, or the unit that makes the skeleton about 1.6 m
/// tall) and to Z up.
void convertUnitsAndAxes(Clip& clip, const BvhReadConfig& cfg) {
    const glm::dvec3 extent = poseExtent(clip, clip.frameCount / 2);
    int up = 1;
    if (cfg.upAxis == BvhUpAxis::Z)
        up = 2;
    else if (cfg.upAxis == BvhUpAxis::Auto)
        up = int(std::max_element(&extent[0], &extent[0] + 3) - &extent[0]);
    double scale = cfg.unitScale;
    if (scale == 0) {
        const double height = std::max(extent[up], 1e-12);
        static const std::array<double, 7> UNITS = {1.0, 0.1, 0.01, 0.001, 0.0254, 0.3048, 0.0254 / 0.45};
        double best = 1e300;
        for (double u : UNITS) {
            const double d = std::abs(std::log(height * u / 1.6));
            if (d < best) best = d, scale = u;
        }
    }
    clip.unitScale = scale;
    // Y up → Z up is a +90° turn about X: (x, y, z) → (x, −z, y). Z-up files keep their axes.
    const glm::dquat toZUp =
        up == 1 ? glm::angleAxis(glm::radians(90.0), glm::dvec3(1, 0, 0))
                : (up == 0 ? glm::angleAxis(glm::radians(-90.0), glm::dvec3(0, 1, 0)) : glm::dquat(1, 0, 0, 0));
    clip.convertedFromYUp = up == 1;
    const glm::dquat toZUpInv = glm::conjugate(toZUp);
    for (auto& j : clip.joints) j.offset = toZUp * (j.offset * scale);
    for (auto& v : clip.localTranslation) v = toZUp * (v * scale);
    for (auto& q : clip.localRotation) q = glm::normalize(toZUp * q * toZUpInv);
}

} // namespace

Result<Clip> parseBvh(std::string_view text, const std::string& src, const BvhReadConfig& cfg) {
    if (cfg.unitScale < 0 || cfg.unitScale > 1000 || !std::isfinite(cfg.unitScale))
        return Error::badInput(src + ": unit scale " + std::to_string(cfg.unitScale) + " is outside (0, 1000] m/unit");
    Tokenizer tok(text);
    std::string_view t;
    if (!tok.next(t) || t != "HIERARCHY") return errAt(src, tok.line(), "not a BVH file (expected HIERARCHY)");

    // 1. Hierarchy; 2. motion header.
    auto hierarchy = parseHierarchy(tok, src);
    if (!hierarchy) return hierarchy.error();
    size_t frames = 0;
    double frameTime = 0;
    WS_TRY(parseMotionHeader(tok, src, frames, frameTime));

    // 3. Motion data.
    Clip clip;
    clip.source = src;
    clip.frameTime = frameTime;
    clip.frameCount = frames;
    for (auto& rj : hierarchy->joints) clip.joints.push_back(rj.joint);
    const size_t nj = hierarchy->joints.size();
    clip.localTranslation.resize(frames * nj);
    clip.localRotation.resize(frames * nj, glm::dquat(1, 0, 0, 0));
    WS_TRY(parseFrames(tok, src, *hierarchy, clip));

    // 4. Calibration frame at the start; 5. units and axes.
    if (cfg.dropCalibrationFrame) dropCalibrationFrame(clip);
    convertUnitsAndAxes(clip, cfg);
    return clip;
}

Result<Clip> readBvh(const std::filesystem::path& path, const BvhReadConfig& cfg) {
    // A folder opens as a stream whose size reads as 2^63: the shared reader names it instead.
    auto bytes = ioutil::readFile(path);
    if (!bytes) return bytes.error();
    const std::string text(bytes->begin(), bytes->end());
    auto clip = parseBvh(text, path.string(), cfg);
    if (clip.ok()) clip->name = path.stem().string();
    return clip;
}

} // namespace host
