#include "gait/export.h"

#include "io/bvh_writer.h"

#include <cstdio>
#include <fstream>

namespace host {

namespace {
bool isExported(DhmPoint p) {
    return p != DhmPoint::HeelL && p != DhmPoint::HeelR;
}
} // namespace

Clip dhmMotionToClip(const DhmMotion& motion) {
    Clip clip;
    clip.name = motion.name;
    clip.source = motion.source.empty() ? motion.name : motion.source;
    clip.frameTime = motion.frameTime;
    clip.frameCount = motion.frames.size();
    std::array<int, DHM_POINTS> index;
    index.fill(-1);
    for (int p = 0; p < DHM_POINTS; ++p) {
        if (!isExported(DhmPoint(p))) continue;
        const auto& pi = dhmPointInfo(DhmPoint(p));
        ClipJoint j;
        j.isEndSite = pi.dofCount == 0;
        j.parent = p == 0 ? -1 : index[size_t(pi.parent)];
        j.name = j.isEndSite ? std::string(dhmPointInfo(pi.parent).name) + "_End" : pi.name;
        j.offset = motion.body.offset[size_t(p)];
        j.hasPositionChannels = false;
        index[size_t(p)] = int(clip.joints.size());
        clip.joints.push_back(j);
    }
    const size_t n = clip.joints.size();
    clip.localTranslation.resize(n * clip.frameCount);
    clip.localRotation.resize(n * clip.frameCount, glm::dquat(1, 0, 0, 0));
    for (size_t f = 0; f < clip.frameCount; ++f) {
        const DhmPosture& q = motion.frames[f];
        for (int p = 0; p < DHM_POINTS; ++p) {
            if (index[size_t(p)] < 0) continue;
            const size_t k = f * n + size_t(index[size_t(p)]);
            clip.localTranslation[k] = p == 0 ? glm::dvec3(q[0], q[1], q[2]) : motion.body.offset[size_t(p)];
            if (dhmPointInfo(DhmPoint(p)).dofCount > 0) clip.localRotation[k] = dhmJointRotation(q, DhmPoint(p));
        }
    }
    return clip;
}

Result<DhmMotion> dhmMotionFromClip(const Clip& clip) {
    std::array<int, DHM_POINTS> index;
    index.fill(-1);
    for (int p = 0; p < DHM_POINTS; ++p) {
        if (!isExported(DhmPoint(p))) continue;
        const auto& pi = dhmPointInfo(DhmPoint(p));
        const std::string name = pi.dofCount == 0 ? std::string(dhmPointInfo(pi.parent).name) + "_End" : pi.name;
        index[size_t(p)] = clip.findJoint(name);
        if (index[size_t(p)] < 0) return Error::badInput(clip.source + ": not a DHM motion (no joint '" + name + "')");
    }
    DhmMotion m;
    m.name = clip.name;
    m.source = clip.source;
    m.frameTime = clip.frameTime;
    for (int p = 1; p < DHM_POINTS; ++p)
        if (index[size_t(p)] >= 0) m.body.offset[size_t(p)] = clip.joints[size_t(index[size_t(p)])].offset;
    // The heels are not in the file: the rule of anthropometry.cpp (0.2 foot lengths behind the ankle, on the sole).
    const double legL = m.body.legLength(Side::Left);
    m.body.height = legL / 0.491;
    for (DhmPoint toe : {DhmPoint::ToeL, DhmPoint::ToeR}) {
        const glm::dvec3 t = m.body.offset[size_t(toe)];
        const double sole = 0.012 * m.body.height - t.z;
        const double footL = std::max(0.05, t.x / 0.53);
        m.body.offset[size_t(toe == DhmPoint::ToeL ? DhmPoint::HeelL : DhmPoint::HeelR)] =
            glm::dvec3(-0.2 * footL, 0, -sole);
        m.body.soleHeight = sole;
    }
    m.body.source = "DHM motion file " + clip.name;
    const size_t n = clip.joints.size();
    m.frames.resize(clip.frameCount);
    for (size_t f = 0; f < clip.frameCount; ++f) {
        DhmPosture q{};
        const glm::dvec3 t = clip.localTranslation[f * n + size_t(index[0])];
        q[0] = t.x, q[1] = t.y, q[2] = t.z;
        for (int p = 0; p < DHM_POINTS; ++p)
            if (index[size_t(p)] >= 0 && dhmPointInfo(DhmPoint(p)).dofCount > 0)
                dhmJointAngles(clip.localRotation[f * n + size_t(index[size_t(p)])], DhmPoint(p), q);
        m.frames[f] = q;
    }
    return m;
}

Status writeMotionBvh(const std::filesystem::path& path, const DhmMotion& motion) {
    if (motion.frames.empty()) return Error::badInput(path.string() + ": the motion has zero frames");
    return writeBvh(path, dhmMotionToClip(motion));
}

Status writeJointAnglesCsv(const std::filesystem::path& path, const DhmMotion& motion, const GaitReference* gait) {
    std::ofstream out(path, std::ios::binary);
    if (!out) return Error::runtime(path.string() + ": cannot open for writing");
    out << "frame,time_s";
    if (gait) out << ",step,leading,phase";
    for (int d = 0; d < DHM_DOFS; ++d)
        out << "," << dhmDofInfo(d).name << (dhmDofInfo(d).isTranslation ? "_m" : "_deg");
    out << "\n";
    char buf[64];
    for (size_t f = 0; f < motion.frames.size(); ++f) {
        std::snprintf(buf, sizeof buf, "%zu,%.6f", f, double(f) * motion.frameTime);
        out << buf;
        if (gait) {
            const int s = f < gait->stepOfFrame.size() ? gait->stepOfFrame[f] : -1;
            if (s >= 0) {
                std::snprintf(buf, sizeof buf, ",%d,%s,%.4f", s,
                              gait->steps[size_t(s)].leading == Side::Left ? "L" : "R", gait->phaseOfFrame[f]);
                out << buf;
            } else {
                out << ",,,";
            }
        }
        for (int d = 0; d < DHM_DOFS; ++d) {
            const double v = motion.frames[f][size_t(d)];
            std::snprintf(buf, sizeof buf, ",%.6f", dhmDofInfo(d).isTranslation ? v : glm::degrees(v));
            out << buf;
        }
        out << "\n";
    }
    out.close();
    if (!out) return Error::runtime(path.string() + ": writing failed (disk full?)");
    return Ok{};
}

} // namespace host
