#include "ui/view/dhm_shapes.h"

#include <algorithm>

namespace ui {
namespace {

// Segment radius as a fraction of standing height (rough limb girths; drawing only, no physics).
float radiusFraction(host::DhmPoint p) {
    using P = host::DhmPoint;
    switch (p) {
    case P::Lumbar:
    case P::Thorax:
        return 0.075f;
    case P::Neck:
        return 0.04f;
    case P::Head:
        return 0.055f;
    case P::ElbowL:
    case P::ElbowR:
        return 0.028f;
    case P::WristL:
    case P::WristR:
    case P::HandL:
    case P::HandR:
        return 0.022f;
    case P::KneeL:
    case P::KneeR:
        return 0.042f;
    case P::AnkleL:
    case P::AnkleR:
        return 0.032f;
    case P::HipL:
    case P::HipR:
        return 0.05f;
    case P::ShoulderL:
    case P::ShoulderR:
        return 0.035f;
    default:
        return 0.022f; // feet
    }
}

bool isLeft(host::DhmPoint p) {
    using P = host::DhmPoint;
    return p == P::ShoulderL || p == P::ElbowL || p == P::WristL || p == P::HandL || p == P::HipL || p == P::KneeL ||
           p == P::AnkleL || p == P::ToeL || p == P::ToeTipL || p == P::HeelL;
}
bool isRight(host::DhmPoint p) {
    using P = host::DhmPoint;
    return p == P::ShoulderR || p == P::ElbowR || p == P::WristR || p == P::HandR || p == P::HipR || p == P::KneeR ||
           p == P::AnkleR || p == P::ToeR || p == P::ToeTipR || p == P::HeelR;
}

} // namespace

void appendDhmCapsules(const host::DhmPose& pose, double bodyHeight, const glm::dvec3& shift, ShapeSet& out,
                       uint32_t trunk, uint32_t left, uint32_t right) {
    const float h = static_cast<float>(std::clamp(bodyHeight, 0.5, 2.5));
    for (int i = 0; i < host::DHM_POINTS; ++i) {
        const auto p = static_cast<host::DhmPoint>(i);
        const auto& info = host::dhmPointInfo(p);
        const glm::vec3 a = glm::vec3(pose.position[static_cast<size_t>(i)] + shift);
        const uint32_t colour = isLeft(p) ? left : isRight(p) ? right : trunk;
        const float r = radiusFraction(p) * h;
        if (p == host::DhmPoint::Pelvis) {
            out.spheres.push_back({a, 0.07f * h, {}, trunk});
            continue;
        }
        const glm::vec3 b = glm::vec3(pose.position[static_cast<size_t>(info.parent)] + shift);
        out.cylinders.push_back({b, r, a, colour});
        out.spheres.push_back({a, r, {}, colour});
    }
}

} // namespace ui
