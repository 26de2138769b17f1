// The leg geometry of the micro level (host/walk/legs.h) with the built-in body: the leg kinematics that reuse a
// link's rotation give the full kinematics' values, and the stance hip's rotation holds the foot's yaw exactly.
#include "gait/database.h"
#include "walk/legs.h"

#include <gtest/gtest.h>

#include <random>

using namespace host;
using namespace host::walkdetail;

namespace {

const GaitReference& builtin() {
    static const GaitReference ref = [] {
        Context ctx;
        auto r = defaultReferenceGait(ctx);
        EXPECT_TRUE(r) << r.error().message;
        return r ? std::move(r).value() : GaitReference{};
    }();
    return ref;
}

bool legPoint(int p) {
    return p == int(DhmPoint::Pelvis) || (p >= int(DhmPoint::HipL) && p <= int(DhmPoint::HeelR));
}

} // namespace

TEST(WalkLegs, LegPoseGivesTheFullKinematicsWhateverTheCallsBefore) {
    const GaitReference& ref = builtin();
    ASSERT_FALSE(ref.motion.frames.empty());
    const DhmBody& body = ref.motion.body;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> angle(-0.4, 0.4);
    std::uniform_int_distribution<int> legDof(DHM_LEG_DOF_FIRST, DHM_DOFS - 1);
    DhmPosture q = ref.motion.frames.front();
    for (int trial = 0; trial < 200; ++trial) {
        // Mostly one leg angle changed since the last call (as the solvers do), sometimes all of them.
        if (trial % 10 == 0)
            for (int d = 3; d < DHM_DOFS; ++d) q[size_t(d)] = angle(rng);
        else
            q[size_t(legDof(rng))] = angle(rng);
        const DhmPose full = dhmForwardKinematics(body, q);
        const DhmPose legs = legPose(body, q);
        for (int p = 0; p < DHM_POINTS; ++p) {
            if (!legPoint(p)) continue;
            for (int a = 0; a < 3; ++a) ASSERT_EQ(legs.position[size_t(p)][a], full.position[size_t(p)][a]) << p;
            for (int a = 0; a < 4; ++a) ASSERT_EQ(legs.rotation[size_t(p)][a], full.rotation[size_t(p)][a]) << p;
        }
        // One leg updated in place after a change of its hip gives the same as posing afresh.
        DhmPose moved = legs;
        DhmPosture x = q;
        x[size_t(dof(DhmDof::HipLFlexion, Side::Right))] += 0.1;
        updateLeg(body, x, Side::Right, moved);
        const DhmPose fresh = dhmForwardKinematics(body, x);
        for (int a = 0; a < 3; ++a)
            ASSERT_EQ(moved.position[size_t(DhmPoint::ToeR)][a], fresh.position[size_t(DhmPoint::ToeR)][a]);
    }
}

TEST(WalkLegs, TheStanceHipsRotationHoldsTheFootsYawExactly) {
    const GaitReference& ref = builtin();
    ASSERT_FALSE(ref.motion.frames.empty());
    const DhmBody& body = ref.motion.body;
    const FootGeometry g = footGeometry(body);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> turn(-0.35, 0.35); // up to 20° from the posture's own foot yaw
    int held = 0;
    for (size_t f = 0; f < ref.motion.frames.size(); f += 3) {
        for (Side stance : {Side::Left, Side::Right}) {
            DhmPosture q = ref.motion.frames[f];
            const DhmPose start = legPose(body, q);
            const double yaw = wrapPi(footYaw(start, stance, g) + turn(rng));
            PlantedFoot foot = plantFoot(solePoints(start, stance, g), yaw, HEEL, stance, g, nullptr);
            const DhmPosture before = q;
            const DhmPose p = standOnFoot(body, q, stance, foot, g, true);
            EXPECT_NEAR(wrapPi(footYaw(p, stance, g) - yaw), 0.0, 1e-9) << "frame " << f;
            // Only the stance hip's rotation (and the pelvis's place) changed.
            for (int d = 3; d < DHM_DOFS; ++d) {
                if (d != dof(DhmDof::HipLRotation, stance)) {
                    EXPECT_EQ(q[size_t(d)], before[size_t(d)]) << d;
                }
            }
            ++held;
        }
    }
    EXPECT_GT(held, 20);
}
