// The 41-DOF DHM: structure, range of motion, anthropometry, forward kinematics, the analytic helpers.
#include "dhm/dhm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <string>

namespace {
constexpr double DEG = 3.14159265358979323846 / 180.0;
}

TEST(DhmSkeleton, HasFortyOneDofWithFourteenInTheLegs) {
    EXPECT_EQ(host::DHM_DOFS, 41);
    int leg = 0;
    std::set<std::string> names;
    for (int d = 0; d < host::DHM_DOFS; ++d) {
        const auto& di = host::dhmDofInfo(d);
        names.insert(di.name);
        const auto j = di.joint;
        if (j == host::DhmPoint::HipL || j == host::DhmPoint::KneeL || j == host::DhmPoint::AnkleL ||
            j == host::DhmPoint::ToeL || j == host::DhmPoint::HipR || j == host::DhmPoint::KneeR ||
            j == host::DhmPoint::AnkleR || j == host::DhmPoint::ToeR)
            ++leg;
        EXPECT_LT(di.minValue, di.maxValue) << di.name;
        EXPECT_GT(std::string(di.romSource).size(), 5u) << di.name << " has a documented range source";
        EXPECT_EQ(host::dhmDofByName(di.name), d);
        EXPECT_EQ(host::dhmMirrorDof(host::dhmMirrorDof(d)), d);
    }
    EXPECT_EQ(leg, 14);
    EXPECT_EQ(host::DHM_LEG_DOFS, 14);
    EXPECT_EQ(names.size(), 41u) << "DOF names are unique";
    // Per-joint DOF counts as the method needs them.
    EXPECT_EQ(host::dhmPointInfo(host::DhmPoint::HipL).dofCount, 3);
    EXPECT_EQ(host::dhmPointInfo(host::DhmPoint::KneeL).dofCount, 1);
    EXPECT_EQ(host::dhmPointInfo(host::DhmPoint::AnkleL).dofCount, 2);
    EXPECT_EQ(host::dhmPointInfo(host::DhmPoint::ToeL).dofCount, 1);
    // Clinical knee range (AAOS 0–135°) is inside the DHM's.
    const auto& knee = host::dhmDofInfo(host::DhmDof::KneeLFlexion);
    EXPECT_LE(knee.minValue, 0.0);
    EXPECT_NEAR(knee.maxValue, 135 * DEG, 1e-12);
}

TEST(DhmAnthropometry, NeutralPostureStandsAtTheBodyHeight) {
    auto b = host::dhmBodyFromHeight(1.75);
    ASSERT_TRUE(b.ok());
    host::DhmPosture q{};
    const auto pose = host::dhmForwardKinematics(*b, q);
    // Feet flat on a floor at z = heel; the head top at the body height above it (Winter's ratios sum to 1.0 H).
    const double floor = pose.position[size_t(host::DhmPoint::HeelL)].z;
    EXPECT_NEAR(pose.position[size_t(host::DhmPoint::Head)].z - floor, 1.75, 1e-9);
    EXPECT_NEAR(pose.position[size_t(host::DhmPoint::KneeL)].z - floor, 0.285 * 1.75, 1e-9);
    EXPECT_NEAR(b->legLength(host::Side::Left), 0.491 * 1.75, 1e-9);
    // Symmetric: left and right points mirror in y.
    for (int p = 0; p < host::DHM_POINTS; ++p) {
        const auto m = host::dhmMirrorPoint(host::DhmPoint(p));
        EXPECT_NEAR(pose.position[size_t(p)].y, -pose.position[size_t(m)].y, 1e-12);
    }
    EXPECT_FALSE(host::dhmBodyFromHeight(3.0).ok());
    EXPECT_FALSE(host::dhmBodyFromHeightAndLeg(1.5, 2.0).ok());
    auto leg = host::dhmBodyFromHeightAndLeg(1.5, 0.75);
    ASSERT_TRUE(leg.ok());
    EXPECT_NEAR(leg->legLength(host::Side::Right), 0.75, 1e-12);
}

TEST(DhmKinematics, AnatomicalSignsMoveTheSegmentsTheWayClinicianMean) {
    auto b = host::dhmBodyFromHeight(1.75).value();
    host::DhmPosture q{};
    const auto p0 = host::dhmForwardKinematics(b, q);
    auto moved = [&](host::DhmDof d, host::DhmPoint p) {
        host::DhmPosture r{};
        r[size_t(d)] = 20 * DEG;
        return host::dhmForwardKinematics(b, r).position[size_t(p)] - p0.position[size_t(p)];
    };
    EXPECT_GT(moved(host::DhmDof::HipLFlexion, host::DhmPoint::KneeL).x, 0.05) << "hip flexion brings the knee forward";
    EXPECT_GT(moved(host::DhmDof::HipRFlexion, host::DhmPoint::KneeR).x, 0.05);
    EXPECT_LT(moved(host::DhmDof::KneeLFlexion, host::DhmPoint::AnkleL).x, -0.05)
        << "knee flexion takes the ankle back";
    EXPECT_GT(moved(host::DhmDof::HipLAbduction, host::DhmPoint::KneeL).y, 0.05) << "left abduction goes left";
    EXPECT_LT(moved(host::DhmDof::HipRAbduction, host::DhmPoint::KneeR).y, -0.05) << "right abduction goes right";
    EXPECT_GT(moved(host::DhmDof::AnkleLDorsiflexion, host::DhmPoint::ToeL).z, 0.02) << "dorsiflexion lifts the toes";
    EXPECT_GT(moved(host::DhmDof::ElbowLFlexion, host::DhmPoint::WristL).x, 0.05)
        << "elbow flexion brings the hand forward";
    EXPECT_GT(moved(host::DhmDof::LumbarFlexion, host::DhmPoint::Head).x, 0.1) << "trunk flexion leans forward";
    // Internal rotation of the left hip turns the (bent) shank's toe medially (to −y).
    host::DhmPosture r{};
    r[size_t(host::DhmDof::KneeLFlexion)] = 90 * DEG;
    const auto bent = host::dhmForwardKinematics(b, r).position[size_t(host::DhmPoint::AnkleL)];
    r[size_t(host::DhmDof::HipLRotation)] = 20 * DEG;
    EXPECT_GT(host::dhmForwardKinematics(b, r).position[size_t(host::DhmPoint::AnkleL)].y, bent.y)
        << "with the knee bent 90°, internal rotation swings the foot outwards";
}

TEST(DhmKinematics, JointAnglesInvertJointRotations) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int trial = 0; trial < 200; ++trial) {
        host::DhmPosture q{};
        for (int d = 3; d < host::DHM_DOFS; ++d) q[size_t(d)] = u(rng) * 70 * DEG; // away from gimbal lock
        for (int p = 0; p < host::DHM_POINTS; ++p) {
            const auto& pi = host::dhmPointInfo(host::DhmPoint(p));
            if (pi.dofCount == 0) continue;
            host::DhmPosture back{};
            host::dhmJointAngles(host::dhmJointRotation(q, host::DhmPoint(p)), host::DhmPoint(p), back);
            for (int k = 0; k < pi.dofCount; ++k) {
                const int d = pi.firstDof + k;
                if (host::dhmDofInfo(d).isTranslation) continue;
                EXPECT_NEAR(back[size_t(d)], q[size_t(d)], 1e-9) << host::dhmDofInfo(d).name;
            }
        }
    }
}

TEST(DhmKinematics, TwoAxisSolverReachesDirectionsWithinReach) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const glm::dvec3 a1(0, -1, 0), a2 = glm::normalize(glm::dvec3(0.68, -0.29, 0.67));
    const glm::dvec3 f = glm::normalize(glm::dvec3(0.9, 0.0, -0.4));
    for (int i = 0; i < 200; ++i) {
        const double t1 = u(rng) * 1.0, t2 = u(rng) * 0.6;
        const glm::dvec3 d = glm::angleAxis(t1, a1) * (glm::angleAxis(t2, a2) * f);
        const auto s = host::solveTwoAxis(a1, a2, f, d, 0.0);
        EXPECT_TRUE(s.exact);
        const glm::dvec3 got = glm::angleAxis(s.theta1, a1) * (glm::angleAxis(s.theta2, a2) * f);
        EXPECT_NEAR(glm::length(got - d), 0.0, 1e-9);
    }
}

TEST(DhmRange, ClampingKeepsEveryDofInsideItsRange) {
    host::DhmPosture q{};
    for (int d = 0; d < host::DHM_DOFS; ++d) q[size_t(d)] = (d % 2 ? 1 : -1) * 10.0;
    const auto c = host::dhmClampToRange(q);
    const auto excess = host::dhmRangeExcess(c);
    for (int d = 0; d < host::DHM_DOFS; ++d) EXPECT_EQ(excess[size_t(d)], 0.0) << host::dhmDofInfo(d).name;
    EXPECT_GT(host::dhmRangeExcess(q)[size_t(host::DhmDof::KneeLFlexion)], 0.0);
}

TEST(DhmLegIk, ReachesAnkleAndToeTargets) {
    auto b = host::dhmBodyFromHeight(1.75).value();
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < 200; ++i) {
        host::DhmPosture truth{};
        truth[2] = 0.9;
        truth[size_t(host::DhmDof::PelvisRotation)] = u(rng);
        // Within the hip's range (extension to −30°): dhmLegIk keeps hip flexion and abduction in range.
        truth[size_t(host::DhmDof::HipLFlexion)] = u(rng) * 28 * DEG;
        truth[size_t(host::DhmDof::HipLAbduction)] = u(rng) * 20 * DEG;
        truth[size_t(host::DhmDof::HipLRotation)] = u(rng) * 20 * DEG;
        truth[size_t(host::DhmDof::KneeLFlexion)] = (0.6 + u(rng) * 0.5) * 60 * DEG;
        truth[size_t(host::DhmDof::AnkleLDorsiflexion)] = u(rng) * 15 * DEG;
        const auto pose = host::dhmForwardKinematics(b, truth);
        const glm::dvec3 ankle = pose.position[size_t(host::DhmPoint::AnkleL)];
        const glm::dvec3 toe = pose.position[size_t(host::DhmPoint::ToeL)];
        host::DhmPosture start = truth; // same pelvis and hip rotation, different leg
        start[size_t(host::DhmDof::HipLFlexion)] = 0;
        start[size_t(host::DhmDof::KneeLFlexion)] = 0;
        start[size_t(host::DhmDof::AnkleLDorsiflexion)] = 0;
        const auto r = host::dhmLegIk(b, start, host::Side::Left, ankle, &toe);
        EXPECT_TRUE(r.reached);
        EXPECT_LT(r.ankleError, 1e-9);
        const auto got = host::dhmForwardKinematics(b, r.posture);
        EXPECT_LT(glm::length(got.position[size_t(host::DhmPoint::ToeL)] - toe), 1e-6);
        // The knee flexion is determined by the hip–ankle distance.
        EXPECT_NEAR(r.posture[size_t(host::DhmDof::KneeLFlexion)], truth[size_t(host::DhmDof::KneeLFlexion)], 1e-9);
        // The other leg is untouched.
        EXPECT_EQ(r.posture[size_t(host::DhmDof::KneeRFlexion)], start[size_t(host::DhmDof::KneeRFlexion)]);
    }
    // A target only a hip extension past its range (−30°) reaches: the hip stops at its limit and says so.
    {
        host::DhmPosture truth{};
        truth[2] = 0.9;
        truth[size_t(host::DhmDof::HipLFlexion)] = -40 * DEG;
        truth[size_t(host::DhmDof::KneeLFlexion)] = 20 * DEG;
        const glm::dvec3 ankle = host::dhmForwardKinematics(b, truth).position[size_t(host::DhmPoint::AnkleL)];
        host::DhmPosture start = truth;
        start[size_t(host::DhmDof::HipLFlexion)] = 0;
        start[size_t(host::DhmDof::KneeLFlexion)] = 0;
        const auto r = host::dhmLegIk(b, start, host::Side::Left, ankle);
        EXPECT_FALSE(r.reached);
        EXPECT_NEAR(r.posture[size_t(host::DhmDof::HipLFlexion)], -30 * DEG, 1e-9);
    }
    // Out of reach: the leg stretches towards the target and says so.
    host::DhmPosture q{};
    q[2] = 0.9;
    const auto far = host::dhmLegIk(b, q, host::Side::Right, glm::dvec3(0, -0.0875, -2.0));
    EXPECT_FALSE(far.reached);
    EXPECT_NEAR(far.posture[size_t(host::DhmDof::KneeRFlexion)], 0.0, 1e-6);
}
