#include "io/bvh_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

namespace host {
namespace {

// Z·X·Y Tait–Bryan angles (radians) of a rotation: R = Rz(a)·Rx(b)·Ry(c).
glm::dvec3 eulerZXY(const glm::dquat& q) {
    const glm::dmat3 m = glm::mat3_cast(q);
    auto R = [&](int r, int c) { return m[c][r]; };
    const double b = std::asin(std::clamp(R(2, 1), -1.0, 1.0));
    const double a = std::atan2(-R(0, 1), R(1, 1));
    const double c = std::atan2(-R(2, 0), R(2, 2));
    return {a, b, c};
}

} // namespace

Status writeBvh(std::ostream& out, const Clip& clip, const BvhWriteConfig& cfg) {
    if (clip.joints.empty()) return Error::badInput(clip.source + ": the clip has no skeleton to write as BVH");
    if (clip.frameCount == 0) return Error::badInput(clip.source + ": the clip has zero frames");
    if (!(cfg.unitScale > 0 && cfg.unitScale <= 1000))
        return Error::badInput("BVH unit scale must lie in (0, 1000] m/unit");
    if (cfg.decimals < 1 || cfg.decimals > 12) return Error::badInput("BVH decimals must lie in 1..12");
    for (size_t j = 0; j < clip.joints.size(); ++j)
        if (clip.joints[j].parent >= int(j)) return Error::badInput(clip.source + ": joints must follow their parents");
    // Z up → Y up is a −90° turn about X: (x, y, z) → (x, z, −y).
    const glm::dquat toFile =
        cfg.yUp ? glm::angleAxis(glm::radians(-90.0), glm::dvec3(1, 0, 0)) : glm::dquat(1, 0, 0, 0);
    const glm::dquat toFileInv = glm::conjugate(toFile);
    const double inv = 1.0 / cfg.unitScale;
    char buf[256];
    auto vec = [&](const glm::dvec3& v) {
        const glm::dvec3 w = toFile * v * inv;
        std::snprintf(buf, sizeof buf, "%.*f %.*f %.*f", cfg.decimals, w.x, cfg.decimals, w.y, cfg.decimals, w.z);
        return std::string(buf);
    };
    out << "HIERARCHY\n";
    const size_t n = clip.joints.size();
    std::vector<std::vector<size_t>> children(n);
    for (size_t j = 0; j < n; ++j)
        if (clip.joints[j].parent >= 0) children[size_t(clip.joints[j].parent)].push_back(j);
    std::vector<size_t> order; // joints with channels in file order
    auto emit = [&](auto&& self, size_t j, int depth) -> void {
        const std::string ind(size_t(depth), '\t');
        const auto& jt = clip.joints[j];
        if (jt.isEndSite) {
            out << ind << "End Site\n" << ind << "{\n" << ind << "\tOFFSET " << vec(jt.offset) << "\n" << ind << "}\n";
            return;
        }
        out << ind << (jt.parent < 0 ? "ROOT " : "JOINT ") << jt.name << "\n" << ind << "{\n";
        out << ind << "\tOFFSET " << vec(jt.offset) << "\n";
        const bool moves = jt.parent < 0 || jt.hasPositionChannels;
        out << ind << "\tCHANNELS " << (moves ? "6 Xposition Yposition Zposition " : "3 ")
            << "Zrotation Xrotation Yrotation\n";
        order.push_back(j);
        for (size_t c : children[j]) self(self, c, depth + 1);
        out << ind << "}\n";
    };
    for (size_t j = 0; j < n; ++j)
        if (clip.joints[j].parent < 0) emit(emit, j, 0);
    out << "MOTION\nFrames: " << clip.frameCount << "\n";
    std::snprintf(buf, sizeof buf, "Frame Time: %.9g\n", clip.frameTime);
    out << buf;
    std::string line;
    for (size_t f = 0; f < clip.frameCount; ++f) {
        line.clear();
        for (size_t j : order) {
            if (clip.joints[j].parent < 0 || clip.joints[j].hasPositionChannels)
                line += vec(clip.localTranslation[f * n + j]) + " ";
            const glm::dvec3 e = eulerZXY(toFile * clip.localRotation[f * n + j] * toFileInv);
            std::snprintf(buf, sizeof buf, "%.*f %.*f %.*f ", cfg.decimals, glm::degrees(e.x), cfg.decimals,
                          glm::degrees(e.y), cfg.decimals, glm::degrees(e.z));
            line += buf;
        }
        line.back() = '\n';
        out << line;
    }
    if (!out) return Error::runtime("writing BVH failed");
    return Ok{};
}

Status writeBvh(const std::filesystem::path& path, const Clip& clip, const BvhWriteConfig& cfg) {
    std::ofstream out(path, std::ios::binary);
    if (!out) return Error::runtime(path.string() + ": cannot open for writing");
    auto s = writeBvh(out, clip, cfg);
    if (!s) return s.error().withContext(path.string());
    out.close();
    if (!out) return Error::runtime(path.string() + ": writing failed (disk full?)");
    return Ok{};
}

} // namespace host
