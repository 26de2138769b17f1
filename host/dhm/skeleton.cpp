// The DHM's fixed structure: points, degrees of freedom, axes and ranges of motion.
//
// Ranges of motion are the normal adult values of the American Academy of Orthopaedic Surgeons (AAOS, "Joint Motion:
// Method of Measuring and Recording", 1965, as tabulated in Greene & Heckman, "The Clinical Measurement of Joint
// Motion", AAOS 1994). Soucie et al. (2011, Haemophilia 17:500–507) measured healthy subjects with the same
// goniometric protocol; their means lie inside these ranges. Where the DHM splits one anatomical motion over two
// joints (thoracolumbar spine over lumbar and thorax) each joint gets half. Limits marked "model" are choices of
// this project where the AAOS gives no value.
#include "dhm/dhm.h"

#include <cmath>
#include <cstring>

namespace host {
namespace {

constexpr double DEG = 3.14159265358979323846 / 180.0;
constexpr const char* AAOS = "AAOS 1965 (Greene & Heckman 1994)";
constexpr const char* AAOS_HALF = "AAOS 1965 thoracolumbar range, half per DHM spine joint";
constexpr const char* FREE = "global pose, unconstrained";

// Subtalar axis: 42° above the horizontal and 23° medial to the foot's long axis (Inman 1976, The Joints of the
// Ankle). Inversion turns the sole medially, a negative turn about the forward-up-medial axis on the left.
const double ST_C = std::cos(42 * DEG), ST_S = std::sin(42 * DEG), ST_M = std::sin(23 * DEG), ST_F = std::cos(23 * DEG);
const double ST_X = ST_C * ST_F, ST_Y = ST_C * ST_M;
const glm::dvec3 SUBTALAR_L = -glm::dvec3(ST_X, -ST_Y, ST_S);
const glm::dvec3 SUBTALAR_R = glm::dvec3(ST_X, ST_Y, ST_S);

const glm::dvec3 X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);

using P = DhmPoint;
const DhmPointInfo POINTS[DHM_POINTS] = {
    {"pelvis", P::Pelvis, 0, 6},      {"lumbar", P::Pelvis, 6, 3},      {"thorax", P::Lumbar, 9, 3},
    {"neck", P::Thorax, 12, 3},       {"head", P::Neck, -1, 0},         {"shoulder_l", P::Thorax, 15, 3},
    {"elbow_l", P::ShoulderL, 18, 1}, {"wrist_l", P::ElbowL, 19, 2},    {"hand_l", P::WristL, -1, 0},
    {"shoulder_r", P::Thorax, 21, 3}, {"elbow_r", P::ShoulderR, 24, 1}, {"wrist_r", P::ElbowR, 25, 2},
    {"hand_r", P::WristR, -1, 0},     {"hip_l", P::Pelvis, 27, 3},      {"knee_l", P::HipL, 30, 1},
    {"ankle_l", P::KneeL, 31, 2},     {"toe_l", P::AnkleL, 33, 1},      {"toe_tip_l", P::ToeL, -1, 0},
    {"heel_l", P::AnkleL, -1, 0},     {"hip_r", P::Pelvis, 34, 3},      {"knee_r", P::HipR, 37, 1},
    {"ankle_r", P::KneeR, 38, 2},     {"toe_r", P::AnkleR, 40, 1},      {"toe_tip_r", P::ToeR, -1, 0},
    {"heel_r", P::AnkleR, -1, 0},
};

const DhmDofInfo DOFS[DHM_DOFS] = {
    {"pelvis_x", P::Pelvis, true, X, -1e4, 1e4, FREE},
    {"pelvis_y", P::Pelvis, true, Y, -1e4, 1e4, FREE},
    {"pelvis_z", P::Pelvis, true, Z, -1e4, 1e4, FREE},
    {"pelvis_rotation", P::Pelvis, false, Z, -180 * DEG, 180 * DEG, FREE},
    {"pelvis_tilt", P::Pelvis, false, Y, -90 * DEG, 90 * DEG, FREE},
    {"pelvis_obliquity", P::Pelvis, false, X, -90 * DEG, 90 * DEG, FREE},
    {"lumbar_flexion", P::Lumbar, false, Y, -12.5 * DEG, 40 * DEG, AAOS_HALF},
    {"lumbar_lateral_bending", P::Lumbar, false, -X, -17.5 * DEG, 17.5 * DEG, AAOS_HALF},
    {"lumbar_rotation", P::Lumbar, false, Z, -22.5 * DEG, 22.5 * DEG, AAOS_HALF},
    {"thorax_flexion", P::Thorax, false, Y, -12.5 * DEG, 40 * DEG, AAOS_HALF},
    {"thorax_lateral_bending", P::Thorax, false, -X, -17.5 * DEG, 17.5 * DEG, AAOS_HALF},
    {"thorax_rotation", P::Thorax, false, Z, -22.5 * DEG, 22.5 * DEG, AAOS_HALF},
    {"neck_flexion", P::Neck, false, Y, -45 * DEG, 45 * DEG, AAOS},
    {"neck_lateral_bending", P::Neck, false, -X, -45 * DEG, 45 * DEG, AAOS},
    {"neck_rotation", P::Neck, false, Z, -60 * DEG, 60 * DEG, AAOS},
    {"shoulder_l_flexion", P::ShoulderL, false, -Y, -60 * DEG, 180 * DEG, AAOS},
    {"shoulder_l_abduction", P::ShoulderL, false, X, -30 * DEG, 180 * DEG, "AAOS 1965; adduction limit: model"},
    {"shoulder_l_internal_rotation", P::ShoulderL, false, -Z, -90 * DEG, 70 * DEG, AAOS},
    {"elbow_l_flexion", P::ElbowL, false, -Y, 0, 150 * DEG, AAOS},
    {"wrist_l_flexion", P::WristL, false, -X, -70 * DEG, 80 * DEG, AAOS},
    {"wrist_l_radial_deviation", P::WristL, false, -Y, -30 * DEG, 20 * DEG, AAOS},
    {"shoulder_r_flexion", P::ShoulderR, false, -Y, -60 * DEG, 180 * DEG, AAOS},
    {"shoulder_r_abduction", P::ShoulderR, false, -X, -30 * DEG, 180 * DEG, "AAOS 1965; adduction limit: model"},
    {"shoulder_r_internal_rotation", P::ShoulderR, false, Z, -90 * DEG, 70 * DEG, AAOS},
    {"elbow_r_flexion", P::ElbowR, false, -Y, 0, 150 * DEG, AAOS},
    {"wrist_r_flexion", P::WristR, false, X, -70 * DEG, 80 * DEG, AAOS},
    {"wrist_r_radial_deviation", P::WristR, false, -Y, -30 * DEG, 20 * DEG, AAOS},
    {"hip_l_flexion", P::HipL, false, -Y, -30 * DEG, 120 * DEG, AAOS},
    {"hip_l_abduction", P::HipL, false, X, -30 * DEG, 45 * DEG, AAOS},
    {"hip_l_internal_rotation", P::HipL, false, -Z, -45 * DEG, 45 * DEG, AAOS},
    {"knee_l_flexion", P::KneeL, false, Y, -10 * DEG, 135 * DEG,
     "AAOS 1965 (0-135); 10 deg hyperextension allowed: model (gait-lab data show -5 deg)"},
    {"ankle_l_dorsiflexion", P::AnkleL, false, -Y, -50 * DEG, 20 * DEG, AAOS},
    {"ankle_l_inversion", P::AnkleL, false, SUBTALAR_L, -15 * DEG, 35 * DEG, AAOS},
    {"toe_l_extension", P::ToeL, false, -Y, -45 * DEG, 70 * DEG, "AAOS 1965, first MTP joint"},
    {"hip_r_flexion", P::HipR, false, -Y, -30 * DEG, 120 * DEG, AAOS},
    {"hip_r_abduction", P::HipR, false, -X, -30 * DEG, 45 * DEG, AAOS},
    {"hip_r_internal_rotation", P::HipR, false, Z, -45 * DEG, 45 * DEG, AAOS},
    {"knee_r_flexion", P::KneeR, false, Y, -10 * DEG, 135 * DEG,
     "AAOS 1965 (0-135); 10 deg hyperextension allowed: model (gait-lab data show -5 deg)"},
    {"ankle_r_dorsiflexion", P::AnkleR, false, -Y, -50 * DEG, 20 * DEG, AAOS},
    {"ankle_r_inversion", P::AnkleR, false, SUBTALAR_R, -15 * DEG, 35 * DEG, AAOS},
    {"toe_r_extension", P::ToeR, false, -Y, -45 * DEG, 70 * DEG, "AAOS 1965, first MTP joint"},
};

} // namespace

const DhmPointInfo& dhmPointInfo(DhmPoint p) {
    return POINTS[int(p)];
}
const DhmDofInfo& dhmDofInfo(int dof) {
    return DOFS[dof];
}

int dhmDofByName(const std::string& name) {
    for (int i = 0; i < DHM_DOFS; ++i)
        if (name == DOFS[i].name) return i;
    return -1;
}

int dhmMirrorDof(int dof) {
    if (dof >= int(DhmDof::ShoulderLFlexion) && dof < int(DhmDof::ShoulderRFlexion)) return dof + 6;
    if (dof >= int(DhmDof::ShoulderRFlexion) && dof < int(DhmDof::HipLFlexion)) return dof - 6;
    if (dof >= int(DhmDof::HipLFlexion) && dof < int(DhmDof::HipRFlexion)) return dof + 7;
    if (dof >= int(DhmDof::HipRFlexion)) return dof - 7;
    return dof;
}

DhmPoint dhmMirrorPoint(DhmPoint p) {
    const int i = int(p);
    if (i >= int(P::ShoulderL) && i <= int(P::HandL)) return DhmPoint(i + 4);
    if (i >= int(P::ShoulderR) && i <= int(P::HandR)) return DhmPoint(i - 4);
    if (i >= int(P::HipL) && i <= int(P::HeelL)) return DhmPoint(i + 6);
    if (i >= int(P::HipR) && i <= int(P::HeelR)) return DhmPoint(i - 6);
    return p;
}

double DhmBody::segmentLength(DhmPoint p) const {
    return glm::length(offset[int(p)]);
}

double DhmBody::legLength(Side s) const {
    const bool l = s == Side::Left;
    return segmentLength(l ? P::KneeL : P::KneeR) + segmentLength(l ? P::AnkleL : P::AnkleR);
}

std::array<double, DHM_DOFS> dhmRangeExcess(const DhmPosture& posture) {
    std::array<double, DHM_DOFS> e{};
    for (int i = 0; i < DHM_DOFS; ++i) {
        const double v = posture[size_t(i)];
        e[size_t(i)] = v < DOFS[i].minValue ? DOFS[i].minValue - v : (v > DOFS[i].maxValue ? v - DOFS[i].maxValue : 0);
    }
    return e;
}

DhmPosture dhmClampToRange(const DhmPosture& posture) {
    DhmPosture out = posture;
    for (int i = 0; i < DHM_DOFS; ++i)
        out[size_t(i)] = std::min(std::max(out[size_t(i)], DOFS[i].minValue), DOFS[i].maxValue);
    return out;
}

} // namespace host
