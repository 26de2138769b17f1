// The built-in reference gait: a normal adult walk synthesised by this project, so that the main job runs without
// external data.
//
// Joint angles over the gait cycle are periodic cubic curves through key values of normal adult gait at free speed as
// Perry & Burnfield (2010), Gait Analysis: Normal and Pathological Function, 2nd ed., chapters 4–7, describe them:
//   hip: 30° flexion at initial contact, 10° extension at the end of terminal stance (≈ 50 %), 35° peak flexion in
//        terminal swing (≈ 85 %);
//   knee: 5° at contact, 15–20° in loading response (≈ 15 %), near extension in terminal stance (≈ 40 %), 40° at
//        toe-off (≈ 62 %), 60° peak in initial swing (≈ 73 %), extended again at the end of swing;
//   ankle: neutral at contact, 5° plantarflexion in loading response (≈ 7 %), 10° dorsiflexion in terminal stance
//        (≈ 48 %), 15–20° plantarflexion at toe-off, neutral from mid-swing;
//   toe (MTP): about 25° extension in pre-swing; pelvis: ±4° rotation and obliquity, 10° anterior tilt.
// Frontal and transverse hip angles, trunk counter-rotation and arm swing are small illustrative values of the same
// chapters (hip adduction ≈ 6° in loading, abduction ≈ 5° in initial swing; arms ±15° out of phase with the legs).
// The pelvis's path is not prescribed: each frame the body is placed so that the lowest sole point rests on the floor
// (z = 0) and does not slide, so speed and stride follow from the angles and the body (1.75 m, Winter 2009 ratios)
// at the chosen cadence of 110 steps/min.
#include "gait/database.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace host {
namespace {

constexpr double PI = 3.14159265358979323846;

struct Key {
    double pct, deg;
};
using Keys = std::vector<Key>;

// Periodic cubic Hermite (Catmull-Rom slopes) through keys over 0..100 % (the 100 % key repeats the 0 % one).
double periodic(const Keys& k, double phase) {
    const size_t n = k.size() - 1; // last key is the wrap of the first
    double x = std::fmod(phase, 1.0) * 100.0;
    if (x < 0) x += 100.0;
    size_t i = 0;
    while (i + 1 < n && k[i + 1].pct <= x) ++i;
    auto at = [&](long j, double& px) {
        long m = long(n);
        long jj = ((j % m) + m) % m;
        px = k[size_t(jj)].pct + 100.0 * double((j - jj) / m);
        return k[size_t(jj)].deg;
    };
    double x0, x1, xm, xp;
    const double y0 = at(long(i), x0), y1 = at(long(i) + 1, x1), ym = at(long(i) - 1, xm), yp = at(long(i) + 2, xp);
    const double m0 = (y1 - ym) / (x1 - xm), m1 = (yp - y0) / (xp - x0);
    const double h = x1 - x0, t = (x - x0) / h;
    const double t2 = t * t, t3 = t2 * t;
    return (2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * h * m0 + (-2 * t3 + 3 * t2) * y1 + (t3 - t2) * h * m1;
}

const Keys HIP_FLEX = {{0, 30}, {10, 26}, {30, 9}, {52, -10}, {62, 2}, {72, 22}, {85, 35}, {100, 30}};
const Keys KNEE_FLEX = {{0, 5},   {15, 15}, {35, 5},  {45, 4}, {52, 8}, {62, 40},
                        {73, 62}, {80, 54}, {87, 28}, {97, 3}, {100, 5}};
const Keys ANKLE_DF = {{0, 0}, {7, -4}, {15, 2}, {30, 8}, {48, 11}, {62, -17}, {72, -6}, {80, 2}, {87, 3}, {100, 0}};
const Keys TOE_EXT = {{0, 0}, {35, 0}, {55, 25}, {62, 20}, {72, 12}, {85, 6}, {95, 0}, {100, 0}};
const Keys HIP_ABD = {{0, 0}, {15, -6}, {40, -3}, {55, 2}, {67, 5}, {85, 1}, {100, 0}};
const Keys HIP_ROT = {{0, 2}, {15, 4}, {50, -3}, {70, -5}, {90, 1}, {100, 2}};
const Keys PELVIS_OBL = {
    {0, 0}, {15, 3}, {50, 0}, {65, -3}, {100, 0}}; // left side up in left stance  // left side up in left stance

double rad(double deg) {
    return deg * PI / 180.0;
}
constexpr double STANCE_END = 0.62;

// The posture (angles only; pelvis position left at 0) at left-cycle phase φ. Right side: half a cycle later.
DhmPosture postureAt(double phiL) {
    DhmPosture q{};
    const double phiR = phiL + 0.5;
    auto set = [&](DhmDof d, double deg) { q[size_t(d)] = rad(deg); };
    set(DhmDof::PelvisRotation, -4.0 * std::cos(2 * PI * phiL));
    // Clinical hip angles are measured against a pelvis tilted about 10° forward (Perry & Burnfield: thigh about
    // 20° ahead of vertical at contact while the hip reads 30°); the lumbar spine brings the trunk back upright.
    set(DhmDof::PelvisTilt, 10.0 + 1.0 * std::sin(4 * PI * phiL));
    set(DhmDof::PelvisObliquity, periodic(PELVIS_OBL, phiL));
    set(DhmDof::LumbarFlexion, -8.0);
    set(DhmDof::LumbarLateral, -0.5 * periodic(PELVIS_OBL, phiL));
    set(DhmDof::LumbarRotation, 3.0 * std::cos(2 * PI * phiL));
    set(DhmDof::ThoraxRotation, 3.0 * std::cos(2 * PI * phiL));
    set(DhmDof::NeckRotation, -2.0 * std::cos(2 * PI * phiL)); // the head keeps facing the walking direction
    set(DhmDof::NeckFlexion, -2.0);
    for (int side = 0; side < 2; ++side) {
        const double phi = side == 0 ? phiL : phiR;
        const bool l = side == 0;
        set(l ? DhmDof::HipLFlexion : DhmDof::HipRFlexion, periodic(HIP_FLEX, phi));
        set(l ? DhmDof::HipLAbduction : DhmDof::HipRAbduction, periodic(HIP_ABD, phi));
        set(l ? DhmDof::HipLRotation : DhmDof::HipRRotation, periodic(HIP_ROT, phi));
        set(l ? DhmDof::KneeLFlexion : DhmDof::KneeRFlexion, periodic(KNEE_FLEX, phi));
        set(l ? DhmDof::AnkleLDorsiflexion : DhmDof::AnkleRDorsiflexion, periodic(ANKLE_DF, phi));
        set(l ? DhmDof::ToeLExtension : DhmDof::ToeRExtension, periodic(TOE_EXT, phi));
        // Arms swing against the leg of their side: back at its contact, forward half a cycle later.
        set(l ? DhmDof::ShoulderLFlexion : DhmDof::ShoulderRFlexion, -15.0 * std::cos(2 * PI * phi));
        set(l ? DhmDof::ShoulderLAbduction : DhmDof::ShoulderRAbduction, 6.0);
        set(l ? DhmDof::ElbowLFlexion : DhmDof::ElbowRFlexion, 25.0 - 8.0 * std::cos(2 * PI * phi));
    }
    return q;
}

} // namespace

DhmMotion defaultGaitMotion(const DefaultGaitConfig& cfg) {
    DhmMotion m;
    m.body = dhmBodyFromHeight(std::clamp(cfg.height, 0.5, 2.5)).value();
    m.name = "builtin_normal";
    m.source = "built-in reference gait (synthesised from Perry & Burnfield 2010 normal-gait key values)";
    m.frameTime = 1.0 / std::clamp(cfg.frameRate, 10.0, 1000.0);
    const double cycle = 120.0 / std::clamp(cfg.cadence, 40.0, 200.0); // two steps per cycle
    const size_t frames = size_t(std::lround(std::max(1.0, cfg.cycles) * cycle / m.frameTime)) + 1;
    const double H = m.body.height, toeH = 0.012 * H;
    // Sole points relative to the pelvis for a posture: heel, ball and toe tip of each foot, on the sole.
    auto sole = [&](const DhmPosture& q, std::array<glm::dvec3, 6>& out) {
        const DhmPose p = dhmForwardKinematics(m.body, q);
        for (int s = 0; s < 2; ++s) {
            const DhmPoint heel = s == 0 ? DhmPoint::HeelL : DhmPoint::HeelR,
                           toe = s == 0 ? DhmPoint::ToeL : DhmPoint::ToeR;
            const DhmPoint tip = s == 0 ? DhmPoint::ToeTipL : DhmPoint::ToeTipR;
            out[size_t(3 * s)] = p.position[size_t(heel)];
            out[size_t(3 * s + 1)] = p.position[size_t(toe)] + p.rotation[size_t(heel)] * glm::dvec3(0, 0, -toeH);
            out[size_t(3 * s + 2)] = p.position[size_t(tip)] + p.rotation[size_t(tip)] * glm::dvec3(0, 0, -toeH);
        }
    };
    m.frames.resize(frames);
    glm::dvec2 xy(0.0);
    std::array<glm::dvec3, 6> prev{}, cur{};
    bool prevStance[2] = {true, true};
    for (size_t f = 0; f < frames; ++f) {
        const double phiL = double(f) * m.frameTime / cycle;
        DhmPosture q = postureAt(phiL);
        sole(q, cur);
        // Feet in stance by design (toe-off at 62 % of the cycle, Perry & Burnfield); only they carry the body.
        const double pl = phiL - std::floor(phiL), pr = pl + 0.5 - std::floor(pl + 0.5);
        const bool stance[2] = {pl < STANCE_END, pr < STANCE_END};
        if (f > 0) {
            // The stance sole points on the ground in the previous frame (within 5 mm of the lowest) stay where they
            // were, on average: in double support the two feet share what the key-value curves do not quite close.
            double lowPrev = 1e300;
            for (size_t k = 0; k < 6; ++k)
                if (prevStance[k / 3]) lowPrev = std::min(lowPrev, prev[k].z);
            glm::dvec2 shift(0.0);
            int n = 0;
            for (size_t k = 0; k < 6; ++k)
                if (prevStance[k / 3] && prev[k].z <= lowPrev + 0.005) {
                    shift += glm::dvec2(cur[k].x - prev[k].x, cur[k].y - prev[k].y);
                    ++n;
                }
            xy -= shift / double(n);
        }
        double low = 1e300;
        for (size_t k = 0; k < 6; ++k)
            if (stance[k / 3]) low = std::min(low, cur[k].z);
        prevStance[0] = stance[0], prevStance[1] = stance[1];
        q[0] = xy.x, q[1] = xy.y, q[2] = -low;
        m.frames[f] = q;
        prev = cur;
    }
    return m;
}

Result<GaitReference> defaultReferenceGait(Context& ctx) {
    return analyseGait(ctx, GaitConfig{}, defaultGaitMotion(), 0.0);
}

} // namespace host
