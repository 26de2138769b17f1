#include "ui/view/walk_set.h"

#include "gait/export.h"
#include "io/bvh_reader.h"
#include "ui/view/colouring.h"
#include "ui/view/dhm_shapes.h"

#include <algorithm>
#include <cmath>

namespace ui {

namespace fs = std::filesystem;

host::Result<LoadedWalk> loadWalkFolder(const fs::path& dir) {
    const fs::path file = dir / "motion.bvh";
    std::error_code ec;
    if (!fs::is_regular_file(file, ec))
        return host::Error::badInput(file.string() + ": no such file (a walk folder holds the motion.bvh that "
                                                     "'walkscan walk' writes)");
    auto clip = host::readBvh(file);
    if (!clip) return clip.error();
    auto motion = host::dhmMotionFromClip(*clip);
    if (!motion) return motion.error().withContext(file.string());
    if (motion->frames.empty()) return host::Error::badInput(file.string() + ": the motion has no frames");
    LoadedWalk w;
    w.name = fs::path(dir).filename().string();
    if (w.name.empty()) w.name = fs::path(dir).parent_path().filename().string(); // "DIR/"
    w.motion = std::move(*motion);
    return w;
}

bool isWalkFolder(const fs::path& dir) {
    std::error_code ec;
    return fs::is_regular_file(dir / "motion.bvh", ec) && !fs::exists(dir / "model.json", ec);
}

double WalkSet::duration() const {
    double d = 0;
    for (const auto& w : m_walks) d = std::max(d, w.motion.duration());
    return d;
}

size_t WalkSet::frameAt(size_t i, double t) const {
    const host::DhmMotion& m = m_walks.at(i).motion;
    if (m.frames.empty() || !(m.frameTime > 0)) return 0;
    const double f = std::round(std::max(0.0, t) / m.frameTime);
    return std::min(m.frames.size() - 1, static_cast<size_t>(std::min(f, double(m.frames.size()))));
}

uint32_t WalkSet::colour(size_t i) {
    // Clear of the walk surfaces' red and the computed walk's skin, blue and orange.
    static const uint32_t PALETTE[] = {packRgba(60, 210, 200),  packRgba(245, 215, 60),  packRgba(190, 110, 240),
                                       packRgba(120, 220, 90),  packRgba(250, 150, 210), packRgba(90, 140, 255),
                                       packRgba(255, 255, 255), packRgba(150, 150, 150)};
    return PALETTE[i % (sizeof PALETTE / sizeof PALETTE[0])];
}

void WalkSet::appendShapes(double t, const glm::dvec3& shift, ShapeSet& out) const {
    for (size_t i = 0; i < m_walks.size(); ++i) {
        const host::DhmMotion& m = m_walks[i].motion;
        if (m.frames.empty()) continue;
        const host::DhmPose pose = host::dhmForwardKinematics(m.body, m.frames[frameAt(i, t)]);
        // One colour per walk, the right side a little darker so the legs stay apart.
        const uint32_t c = colour(i);
        const uint32_t dark = (c & 0xff000000u) | ((((c >> 16) & 0xff) * 3 / 4) << 16) |
                              ((((c >> 8) & 0xff) * 3 / 4) << 8) | ((c & 0xff) * 3 / 4);
        appendDhmCapsules(pose, m.body.height, shift, out, c, c, dark);
    }
}

bool WalkSet::bounds(glm::dvec3& lo, glm::dvec3& hi) const {
    bool any = false;
    for (const auto& w : m_walks)
        for (const auto& f : w.motion.frames) {
            const glm::dvec3 p(f[size_t(host::DhmDof::PelvisX)], f[size_t(host::DhmDof::PelvisY)],
                               f[size_t(host::DhmDof::PelvisZ)]);
            lo = any ? glm::min(lo, p) : p;
            hi = any ? glm::max(hi, p) : p;
            any = true;
        }
    return any;
}

} // namespace ui
