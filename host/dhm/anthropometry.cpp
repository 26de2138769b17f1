// Segment lengths from body height.
//
// Ratios of Winter (2009), Biomechanics and Motor Control of Human Movement, 4th ed., Fig. 4.1, after Drillis &
// Contini (1966), as fractions of standing height H:
//   trochanter (hip) height 0.530, knee height 0.285, ankle height 0.039, foot length 0.152, shoulder height 0.818,
//   shoulder width 0.259, upper arm 0.186, forearm 0.146, hand 0.108, chin height 0.870.
// Model choices of this project (no table gives joint centres for them):
//   hip joint centres 0.05 H either side of the midline (17.5 cm apart at H = 1.75 m);
//   lumbar joint (L5/S1) 0.05 H above the hip centres, thorax joint (T12/L1) at 0.70 H, neck joint (C7) at the
//   shoulder height 0.818 H, head top at 1.0 H; shoulder joint centres 0.02 H below the shoulder height and 0.11 H
//   either side (inside the 0.259 H acromial width);
//   heel 0.2 foot lengths behind the ankle, toe joint (first MTP) 0.73 foot lengths from the heel at 0.012 H above the
//   sole, toe tip at the foot's length and the same height.
#include "dhm/dhm.h"

#include <cmath>
#include <cstdio>

namespace host {

namespace {

DhmBody scaled(double H, double thigh, double shank) {
    DhmBody b;
    b.height = H;
    auto set = [&](DhmPoint p, double x, double y, double z) { b.offset[size_t(p)] = glm::dvec3(x, y, z); };
    const double ankleH = 0.039 * H, footL = 0.152 * H, heelBack = 0.2 * footL, toeX = 0.73 * footL - heelBack;
    const double toeH = 0.012 * H;
    const double hipZ = ankleH + shank + thigh;
    // Trunk heights scale with what is left above the hips so that a given leg length keeps the total height.
    const double trunk = (H - hipZ) / (1.0 - 0.530);
    auto zAbove = [&](double ratio) { return (ratio - 0.530) * trunk; };
    for (Side s : {Side::Left, Side::Right}) {
        const double y = s == Side::Left ? 1.0 : -1.0;
        const bool l = s == Side::Left;
        set(l ? DhmPoint::HipL : DhmPoint::HipR, 0, y * 0.05 * H, 0);
        set(l ? DhmPoint::KneeL : DhmPoint::KneeR, 0, 0, -thigh);
        set(l ? DhmPoint::AnkleL : DhmPoint::AnkleR, 0, 0, -shank);
        set(l ? DhmPoint::ToeL : DhmPoint::ToeR, toeX, 0, toeH - ankleH);
        set(l ? DhmPoint::ToeTipL : DhmPoint::ToeTipR, footL - heelBack - toeX, 0, 0);
        set(l ? DhmPoint::HeelL : DhmPoint::HeelR, -heelBack, 0, -ankleH);
        set(l ? DhmPoint::ShoulderL : DhmPoint::ShoulderR, 0, y * 0.11 * H, zAbove(0.798) - zAbove(0.70));
        set(l ? DhmPoint::ElbowL : DhmPoint::ElbowR, 0, 0, -0.186 * H);
        set(l ? DhmPoint::WristL : DhmPoint::WristR, 0, 0, -0.146 * H);
        set(l ? DhmPoint::HandL : DhmPoint::HandR, 0, 0, -0.108 * H);
    }
    set(DhmPoint::Lumbar, 0, 0, zAbove(0.580));
    set(DhmPoint::Thorax, 0, 0, zAbove(0.70) - zAbove(0.580));
    set(DhmPoint::Neck, 0, 0, zAbove(0.818) - zAbove(0.70));
    set(DhmPoint::Head, 0, 0, zAbove(1.0) - zAbove(0.818));
    b.soleHeight = ankleH;
    return b;
}

} // namespace

Result<DhmBody> dhmBodyFromHeight(double height) {
    if (!(height >= 0.5 && height <= 2.5))
        return Error::badInput("body height " + std::to_string(height) + " m is outside [0.5, 2.5] m");
    DhmBody b = scaled(height, 0.245 * height, 0.246 * height);
    char buf[96];
    std::snprintf(buf, sizeof buf, "height %.3f m (Winter 2009 segment ratios)", height);
    b.source = buf;
    return b;
}

Result<DhmBody> dhmBodyFromHeightAndLeg(double height, double legLength) {
    if (!(height >= 0.5 && height <= 2.5))
        return Error::badInput("body height " + std::to_string(height) + " m is outside [0.5, 2.5] m");
    if (!(legLength >= 0.3 * height && legLength <= 0.65 * height))
        return Error::badInput("leg length " + std::to_string(legLength) + " m is implausible for a height of " +
                               std::to_string(height) + " m (expected 0.3-0.65 of the height)");
    // Thigh and shank split the hip-to-ankle length in Winter's 0.245 : 0.246 proportion.
    const double thigh = legLength * 0.245 / 0.491, shank = legLength * 0.246 / 0.491;
    DhmBody b = scaled(height, thigh, shank);
    char buf[128];
    std::snprintf(buf, sizeof buf, "height %.3f m, leg %.3f m (Winter 2009 segment ratios)", height, legLength);
    b.source = buf;
    return b;
}

} // namespace host
