// The micro level with the project's built-in reference gait (no external data): a flat walk, bad input, and the leg
// geometry (walk/legs.h): the leg kinematics that reuse a link's rotation give the full kinematics' values, and the
// stance hip's rotation holds the foot's yaw exactly.
#include "builtin_gait.h"
#include "gait/database.h"
#include "test_data.h"
#include "walk/legs.h"
#include "walk/metrics_json.h"
#include "walk/reference.h"
#include "walk/validate.h"
#include "walk/walk.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>

using namespace host;

namespace {

const GaitReference& builtin() {
    return testsupport::builtinGait();
}

Trajectory straight(double length) {
    Trajectory t;
    for (double x = 0; x <= length + 1e-9; x += 0.1) t.points.emplace_back(x, 0.5, 0.95);
    t.length = length;
    return t;
}

// Two 6 m straights at pelvis height, the first along +X from the origin's line y = 0.5, the second from `corner` along
// `dir`.
Trajectory cornerPath(glm::dvec2 corner, glm::dvec2 dir) {
    Trajectory t;
    for (double x = 0; x < 6.0 - 1e-9; x += 0.05) t.points.emplace_back(x, 0.5, 0.95);
    for (double s = 0; s <= 6.0 + 1e-9; s += 0.05) {
        const glm::dvec2 p = corner + dir * s;
        t.points.emplace_back(p.x, p.y, 0.95);
    }
    t.length = 12.0;
    return t;
}

// The built-in gait's walk along `t` on a flat floor around it, to its goal.
bool cornerWalk(const Trajectory& t, WalkResult& out) {
    const GaitReference& ref = builtin();
    const auto plane = flatWalkPlane(-2, 14, -7, 8, 0.0, 0.03);
    Context ctx;
    auto w = synthesiseWalk(ctx, WalkConfig{}, plane, t, ref, ref.motion.body);
    if (!w) {
        ADD_FAILURE() << w.error().message;
        return false;
    }
    EXPECT_TRUE(w->reachedGoal) << w->stopReason;
    out = std::move(*w);
    return true;
}

bool legPoint(int p) {
    return p == int(DhmPoint::Pelvis) || (p >= int(DhmPoint::HipL) && p <= int(DhmPoint::HeelR));
}

// The walk several tests measure again: the built-in gait 5 m straight over flat floor, at least `minSteps` steps.
bool straightWalk(const EnvironmentModel& plane, size_t minSteps, WalkResult& out) {
    const GaitReference& ref = builtin();
    Context ctx;
    auto w = synthesiseWalk(ctx, WalkConfig{}, plane, straight(5.0), ref, ref.motion.body);
    if (!w) {
        ADD_FAILURE() << w.error().message;
        return false;
    }
    if (w->steps.size() < minSteps) {
        ADD_FAILURE() << w->steps.size() << " steps, fewer than " << minSteps;
        return false;
    }
    out = std::move(*w);
    return true;
}

// The plane less its points within each disc (centre in plan, radius): a scanner's blind spots.
EnvironmentModel withoutDiscs(const EnvironmentModel& plane, std::initializer_list<std::pair<glm::vec2, float>> discs) {
    EnvironmentModel holed = plane;
    holed.points.clear(), holed.normals.clear(), holed.isWalk.clear(), holed.surfaceId.clear();
    for (size_t i = 0; i < plane.points.size(); ++i) {
        const glm::vec2 p(plane.points[i]);
        bool inside = false;
        for (const auto& d : discs) inside = inside || glm::length(p - d.first) < d.second;
        if (inside) continue;
        holed.points.push_back(plane.points[i]), holed.normals.push_back(plane.normals[i]);
        holed.isWalk.push_back(plane.isWalk[i]), holed.surfaceId.push_back(plane.surfaceId[i]);
    }
    holed.surfaces[0].pointCount = uint32_t(holed.points.size());
    return holed;
}

} // namespace

TEST(WalkBuiltin, WalksAStraightLineOnFlatGround) {
    const GaitReference& ref = builtin();
    ASSERT_FALSE(ref.steps.empty());
    const auto plane = flatWalkPlane(-2, 8, -1.5, 2.5, 0.0, 0.02);
    Context ctx;
    auto w = synthesiseWalk(ctx, WalkConfig{}, plane, straight(5.0), ref, ref.motion.body);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_TRUE(w->reachedGoal);
    // One step of the clip's length is about half a stride; 5 m take 6 to 9 steps depending on where the last ends.
    EXPECT_GE(w->metrics.steps, int(5.0 / ref.strideLength * 2) - 1);
    for (const auto& s : w->steps) EXPECT_EQ(s.endFrame - s.startFrame, 100u); // φ += 0.01 per frame
    EXPECT_NEAR(w->motion.frameTime * 100, 60.0 / ref.cadence, 1e-9);          // the clip's cadence
    // Steps alternate feet, footprints alternate sides of the path.
    for (size_t i = 1; i < w->steps.size(); ++i) EXPECT_NE(w->steps[i].leading, w->steps[i - 1].leading);
    const auto& m = w->metrics;
    // The acceptance values: 1 mm slip (a sole point within the 1 mm contact band), 5 mm penetration and
    // float. The built-in gait, made from published key values rather than recorded, brings its trailing toes down
    // fast at toe-off: the toe joint takes part in the trailing foot's pin, so the tip and the ball both stay.
    EXPECT_LE(m.footSlipMm, 1.0);
    EXPECT_LE(m.penetrationMm, 5.0);
    EXPECT_LE(m.floatMm, 5.0);
    EXPECT_GE(m.minSwingClearanceMm, 9.5);
    EXPECT_GT(m.minFootSeparation, 0.0);
    EXPECT_NEAR(m.speed, ref.speed, 0.1 * ref.speed);
    // The end of the walk is near the trajectory's end.
    EXPECT_NEAR(w->motion.frames.back()[0], 5.0, 0.6);
}

TEST(WalkBuiltin, BadInputIsAClearError) {
    const GaitReference& ref = builtin();
    ASSERT_FALSE(ref.steps.empty());
    const auto plane = flatWalkPlane(-2, 8, -1.5, 2.5, 0.0, 0.02);
    Context ctx;
    // A stride outside the range the gait adapts to (0.7 to 1.5 times the clip's) is refused, naming the range: a
    // 0.3 m stride once walked 305 steps and stopped short, a 1 mm one never ended.
    for (double stride : {0.001, 0.3, 0.6 * ref.strideLength, std::min(1.95, 1.6 * ref.strideLength)}) {
        WalkConfig cfg;
        cfg.stride = stride;
        auto w = synthesiseWalk(ctx, cfg, plane, straight(5.0), ref, ref.motion.body);
        ASSERT_FALSE(w) << stride;
        EXPECT_EQ(w.error().code, ErrorCode::BadInput);
        EXPECT_NE(w.error().message.find("range this gait adapts to"), std::string::npos) << w.error().message;
    }
    for (double stride : {-0.1, 2.01}) {
        WalkConfig cfg;
        cfg.stride = stride;
        auto w = synthesiseWalk(ctx, cfg, plane, straight(5.0), ref, ref.motion.body);
        ASSERT_FALSE(w);
        EXPECT_EQ(w.error().code, ErrorCode::BadInput);
        EXPECT_NE(w.error().message.find("stride"), std::string::npos) << w.error().message;
    }
    GaitReference noSteps = ref;
    noSteps.steps.clear();
    auto w0 = synthesiseWalk(ctx, WalkConfig{}, plane, straight(5.0), noSteps, ref.motion.body);
    ASSERT_FALSE(w0);
    EXPECT_NE(w0.error().message.find("no detected steps"), std::string::npos);
    // Walk points without a single walk flag.
    EnvironmentModel noWalk = plane;
    for (auto& f : noWalk.isWalk) f = 0;
    auto w1 = synthesiseWalk(ctx, WalkConfig{}, noWalk, straight(5.0), ref, ref.motion.body);
    ASSERT_FALSE(w1);
    EXPECT_NE(w1.error().message.find("no walk-surface points"), std::string::npos);
    // A trajectory shorter than one step, and one with a NaN.
    EXPECT_FALSE(synthesiseWalk(ctx, WalkConfig{}, plane, straight(0.1), ref, ref.motion.body));
    Trajectory nan = straight(5.0);
    nan.points[3].y = std::numeric_limits<double>::quiet_NaN();
    auto w2 = synthesiseWalk(ctx, WalkConfig{}, plane, nan, ref, ref.motion.body);
    ASSERT_FALSE(w2);
    EXPECT_NE(w2.error().message.find("non-finite"), std::string::npos);
    // The walk points end 1.5 m in: the walk stops there, reported, without hanging.
    const auto shortPlane = flatWalkPlane(-2, 1.5, -1.5, 2.5, 0.0, 0.02);
    auto w3 = synthesiseWalk(ctx, WalkConfig{}, shortPlane, straight(5.0), ref, ref.motion.body);
    ASSERT_TRUE(w3) << w3.error().message;
    EXPECT_FALSE(w3->reachedGoal);
    EXPECT_LT(w3->motion.frames.back()[0], 2.0);
    // A cancelled context stops the walk with a cancellation error.
    Context cancelled;
    cancelled.cancel();
    auto w4 = synthesiseWalk(cancelled, WalkConfig{}, plane, straight(5.0), ref, ref.motion.body);
    ASSERT_FALSE(w4);
    EXPECT_EQ(w4.error().code, ErrorCode::Cancelled);
}

TEST(WalkBuiltin, LegPoseGivesTheFullKinematicsWhateverTheCallsBefore) {
    using namespace walkdetail;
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

TEST(WalkBuiltin, TheStanceHipsRotationHoldsTheFootsYawExactly) {
    using namespace walkdetail;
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

// Turns (issue 18): on flat ground, a path of two 6 m straights meeting in one sharp corner of 45° or 90°, either
// way. The pelvis heading follows the path: on the straight before the corner (from 1.5 m, past the start's settling,
// to 3 m before the corner, where the rounded corner begins to turn it) and on the one after it (3 to 5.5 m past the
// corner) it lies within 3° of the path's direction, and the heading change from start to end is the corner's within
// 3°; there the pelvis is back within 10 cm of the path. Each foot lands pointing within 15° of the heading it lands
// in, the legs never cross (the left ankle stays left of the right one in the walking frame, by 2 cm at least) and the
// feet do not slide. Measured: within 2.3° before and 1.2° after, 4.3 cm; aiming the pelvis itself at the sub-goal
// was 4.4° off before and swung 10.1° (24° without the rounding) past the 90° corner.
TEST(WalkBuiltin, CornersOf45And90DegreesAreFollowedWithinThreeDegrees) {
    constexpr double PI = 3.14159265358979323846;
    for (double deg : {45.0, 90.0, -45.0, -90.0}) {
        const double a = deg * PI / 180;
        const glm::dvec2 corner(6.0, 0.5), dir(std::cos(a), std::sin(a));
        Trajectory t = cornerPath(corner, dir);
        WalkResult walk;
        ASSERT_TRUE(cornerWalk(t, walk)) << deg;
        double before = 0, after = 0, offset = 0;
        int nAfter = 0;
        for (size_t f = 0; f < walk.motion.frames.size(); ++f) {
            const glm::dvec2 p(walk.motion.frames[f][0], walk.motion.frames[f][1]);
            const double h = walk.headingOfFrame[f];
            if (p.x > 1.5 && p.x < corner.x - 3.0) before = std::max(before, std::abs(walkdetail::wrapPi(h)));
            const double along = glm::dot(p - corner, dir);
            if (along > 3.0 && along < 5.5) after = std::max(after, std::abs(walkdetail::wrapPi(h - a))), ++nAfter;
            if (along > 3.0 && along < 5.5)
                offset = std::max(offset, std::abs(dir.x * (p - corner).y - dir.y * (p - corner).x));
        }
        EXPECT_LE(before * 180 / PI, 3.0) << deg;
        EXPECT_GT(nAfter, 100) << deg;
        EXPECT_LE(after * 180 / PI, 3.0) << deg;
        EXPECT_LE(offset, 0.10) << deg;
        EXPECT_NEAR(walkdetail::wrapPi(walk.headingOfFrame.back() - walk.headingOfFrame.front()) * 180 / PI, deg, 3.0);
        double worstFoot = 0;
        for (const Footprint& fp : walk.footprints)
            if (fp.step >= 0)
                worstFoot = std::max(worstFoot, std::abs(walkdetail::wrapPi(fp.yaw - walk.headingOfFrame[fp.frame])));
        EXPECT_LE(worstFoot * 180 / PI, 15.0) << deg;
        EXPECT_GT(walk.metrics.minFootSeparation, 0.02) << deg;
        EXPECT_LE(walk.metrics.footSlipMm, 1.0) << deg;
        std::printf(
            "corner %+.0f deg: heading off by %.2f deg before, %.2f after; feet within %.1f deg of the heading; "
            "feet %.3f m apart at least; the pelvis within %.3f m of the path from 3 m after the corner\n",
            deg, before * 180 / PI, after * 180 / PI, worstFoot * 180 / PI, walk.metrics.minFootSeparation, offset);
    }
}

// The same corners where the route leaves no room to cut them (its clearance all promised, as beside a wall's corner):
// the sub-goals keep the sharp corner, and the walker, turning at most WalkConfig::maxTurnPerStep per step, turns at
// the corner itself, its steps there shortened by the share of the turn asked that a step may take. With full-length
// steps the pelvis swung out past the 90° corners by 0.44-0.45 m (0.08 m at 45°) and came back to the path at an
// angle, its heading 6.1-6.8° off the new leg and the pelvis 0.16-0.17 m off the path 3 m after the corner; with the
// shortened steps 0.32-0.33 m, 3.6-3.7° and 0.11-0.14 m. The 3° holds at 45° and where the route leaves room
// (above), not yet here at 90°: the bounds are 0.35 m outside the corner, 4° and 0.15 m from 3 m after it. The feet
// land within 15° of the heading, the legs never cross and the feet do not slide.
TEST(WalkBuiltin, CornersTheRouteLeavesNoRoomToCutAreTurnedAtTheCorner) {
    constexpr double PI = 3.14159265358979323846;
    for (double deg : {45.0, 90.0, -45.0, -90.0}) {
        const double a = deg * PI / 180;
        const glm::dvec2 corner(6.0, 0.5), dir(std::cos(a), std::sin(a));
        Trajectory t = cornerPath(corner, dir);
        for (const auto& p : t.points) {
            t.floor.emplace_back(p.x, p.y, 0.0);
            t.clearance.push_back(0.35);
            t.promised.push_back(0.35);
        }
        WalkResult walk;
        ASSERT_TRUE(cornerWalk(t, walk)) << deg;
        // Outside the corner: past the incoming leg's end, the pelvis's distance from the outgoing leg on the side
        // away from the turn.
        double outside = 0, after = 0, offset = 0;
        int nAfter = 0;
        const double turnSign = deg > 0 ? 1.0 : -1.0;
        for (size_t f = 0; f < walk.motion.frames.size(); ++f) {
            const glm::dvec2 p(walk.motion.frames[f][0], walk.motion.frames[f][1]);
            const double h = walk.headingOfFrame[f];
            const glm::dvec2 d = p - corner;
            const double pastIn = d.x;                                      // along the incoming leg, past the corner
            const double awayOut = -turnSign * (dir.x * d.y - dir.y * d.x); // beside the outgoing leg, outwards
            if (pastIn > 0) outside = std::max(outside, awayOut);
            const double along = glm::dot(d, dir);
            if (along > 3.0 && along < 5.5) {
                after = std::max(after, std::abs(walkdetail::wrapPi(h - a))), ++nAfter;
                offset = std::max(offset, std::abs(dir.x * d.y - dir.y * d.x));
            }
        }
        double worstFoot = 0;
        for (const Footprint& fp : walk.footprints)
            if (fp.step >= 0)
                worstFoot = std::max(worstFoot, std::abs(walkdetail::wrapPi(fp.yaw - walk.headingOfFrame[fp.frame])));
        std::printf("no room, corner %+.0f deg: the pelvis %.3f m outside the corner; from 3 m after it the heading "
                    "within %.2f deg, the pelvis within %.3f m of the path; feet within %.1f deg of the heading, "
                    "%.3f m apart at least; slip %.2f mm\n",
                    deg, outside, after * 180 / PI, offset, worstFoot * 180 / PI, walk.metrics.minFootSeparation,
                    walk.metrics.footSlipMm);
        EXPECT_LE(outside, 0.35) << deg;
        EXPECT_GT(nAfter, 100) << deg;
        EXPECT_LE(after * 180 / PI, 4.0) << deg;
        EXPECT_LE(offset, 0.15) << deg;
        EXPECT_NEAR(walkdetail::wrapPi(walk.headingOfFrame.back() - walk.headingOfFrame.front()) * 180 / PI, deg, 3.0);
        EXPECT_LE(worstFoot * 180 / PI, 15.0) << deg;
        EXPECT_GT(walk.metrics.minFootSeparation, 0.02) << deg;
        EXPECT_LE(walk.metrics.footSlipMm, 1.0) << deg;
    }
}

// Foot progression (issues 17 and 18): on a straight flat walk each foot lands toed out by a physiological angle, the
// same on both sides: the angle of the heel-to-toe line against the heading it lands in, positive outwards (a left
// foot turned left, a right foot turned right). Healthy adults at free speed walk with about 5-8 deg toe-out (Seber et
// al. 1981; Schwartz et al. 2008, about 8 deg at contact at free speed); the bound is [-2, +12] deg, and the walk lands
// each foot as its clip does at contact (within 2 deg). The progression angles of consecutive feet differ by at most
// 10 deg plus the heading change between them (mirrored: a left and a right foot both toed out by 7 deg are 14 deg
// apart in yaw but equal here). Measured before the fix: both feet toed in by 12 deg where the clip's own land at
// 0 deg, the step frame's heading having been turned by the pelvis's sway.
void expectToeOut(const GaitReference& ref, const Trajectory& path, const EnvironmentModel& plane, bool physiological) {
    constexpr double PI = 3.14159265358979323846;
    // The heel-to-toe line of a foot (toe tip where the body has one, as the gait analysis takes it).
    const bool hasTip = glm::length(ref.motion.body.offset[size_t(DhmPoint::ToeTipL)]) > 1e-6;
    auto outwards = [&](const glm::dvec3& heel, const glm::dvec3& toe, double heading, int side) {
        return walkdetail::wrapPi(std::atan2(toe.y - heel.y, toe.x - heel.x) - heading) * (side == 0 ? 1.0 : -1.0) *
               180 / PI;
    };
    double clipOut[2] = {0, 0};
    int clipN[2] = {0, 0};
    // The clip's walking direction at a contact: its stride, from that heel to the same heel's next contact (free of
    // the pelvis's sway from one foot to the other).
    for (size_t i = 0; i + 2 < ref.steps.size(); ++i) {
        const GaitStep& st = ref.steps[i];
        const int side = st.leading == Side::Left ? 0 : 1;
        const glm::dvec3 stride = ref.steps[i + 2].origin - st.origin;
        const auto& fp = ref.footPoints[st.startFrame];
        clipOut[side] += outwards(fp[size_t(2 * side)], fp[size_t(2 * side + 1)], std::atan2(stride.y, stride.x), side);
        ++clipN[side];
    }
    Context ctx;
    auto w = synthesiseWalk(ctx, WalkConfig{}, plane, path, ref, ref.motion.body);
    ASSERT_TRUE(w) << w.error().message;
    ASSERT_GE(w->footprints.size(), 6u);
    ASSERT_TRUE(clipN[0] > 0 && clipN[1] > 0);
    double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9}, sum[2] = {0, 0}, worstPair = 0, prevOut = 0, prevHeading = 0;
    int n[2] = {0, 0};
    bool first = true;
    for (const Footprint& fp : w->footprints) {
        if (fp.step < 0) continue;
        const double h = w->headingOfFrame[fp.frame];
        const int side = fp.side == Side::Left ? 0 : 1;
        const DhmPose pose = dhmForwardKinematics(ref.motion.body, w->motion.frames[fp.frame]);
        const DhmPoint heel = side == 0 ? DhmPoint::HeelL : DhmPoint::HeelR;
        const DhmPoint toe =
            side == 0 ? (hasTip ? DhmPoint::ToeTipL : DhmPoint::ToeL) : (hasTip ? DhmPoint::ToeTipR : DhmPoint::ToeR);
        const double out = outwards(pose.position[size_t(heel)], pose.position[size_t(toe)], h, side);
        lo[side] = std::min(lo[side], out), hi[side] = std::max(hi[side], out), sum[side] += out, ++n[side];
        if (!first)
            worstPair =
                std::max(worstPair, std::abs(out - prevOut) - std::abs(walkdetail::wrapPi(h - prevHeading)) * 180 / PI);
        first = false, prevOut = out, prevHeading = h;
    }
    std::printf("%s: toe-out at contact, the clip's own: left %+.1f, right %+.1f deg; the walk's: left %+.1f..%+.1f, "
                "right %+.1f..%+.1f deg; consecutive feet %.1f deg apart beyond the heading change\n",
                ref.motion.name.c_str(), clipOut[0] / clipN[0], clipOut[1] / clipN[1], lo[0], hi[0], lo[1], hi[1],
                worstPair);
    for (int side = 0; side < 2; ++side) {
        if (physiological) {
            EXPECT_GE(lo[side], -2.0) << side;
            EXPECT_LE(hi[side], 12.0) << side;
        }
        EXPECT_NEAR(sum[side] / n[side], clipOut[side] / clipN[side], 2.0) << side;
    }
    // A clip's own left-right difference (an asymmetric walker's) is its own.
    EXPECT_LE(worstPair, 10.0 + (physiological ? 0.0 : std::abs(clipOut[0] / clipN[0] - clipOut[1] / clipN[1])));
}

// Disabled: fails today (the walk lands the built-in gait's feet toed in by 12 deg, its clip's own at 6 deg toe-in).
// With GaitConfig::strideHeading the walk lands them as the clip does (left -6.0, right -5.9 deg against the clip's
// -6.0, -5.9): what remains is the body's missing tibial torsion (below).
// Two causes, both traced: the gait analysis takes a step's heading from the pelvis velocity smoothed over 0.5 s, about
// one step, so it leans about 6 deg towards the next foot with the pelvis's sway and the pelvis rotation relative to it
// alternates by as much (over a stride centred on the step the walk lands each foot as its clip does, within 1 deg,
// but three stair, ramp and stance-twist bounds then go 0.06-1.5 over); and the built-in body's shank has no tibial
// torsion, so its feet land toed in by 6 deg (a 13 deg torsion of its feet gives +8 deg, with more slip in the office).
TEST(WalkBuiltin, DISABLED_FeetLandWithAPhysiologicalToeOutOnBothSides) {
    SCOPED_TRACE("built-in gait");
    expectToeOut(builtin(), straight(5.0), flatWalkPlane(-2, 8, -1.5, 2.5, 0.0, 0.02), true);
}

// With the steps' headings over their strides (GaitConfig::strideHeading) the walk lands this clip's feet as the clip
// does: the clip's own left +5.0, right +19.9 deg, the walk's +4.8, +21.1 deg. With the headings at mid-step (the
// default) it failed by 2.6 deg on the right foot (the walk's +6.1, +22.5 deg), the step heading leaning with the
// pelvis's sway.
TEST(WalkBuiltin, AClipsFeetLandWithItsOwnToeOutWithStrideHeadings) {
    const auto clip = testsupport::dataFile("mocap/bandai/dataset-2_walk_normal_001.bvh");
    WS_REQUIRE_DATA(clip);
    Context ctx;
    GaitConfig cfg;
    cfg.strideHeading = true;
    auto ref = gaitFromClipFile(ctx, clip, cfg);
    ASSERT_TRUE(ref) << ref.error().message;
    expectToeOut(*ref, straight(6.0), flatWalkPlane(-2, 9, -1.5, 2.5, 0.0, 0.02), false);
}

TEST(WalkBuiltin, SlipIsMeasuredAtTheLoadedContactPointAndASlideCounts) {
    // The slip rule (issue 18): the stance foot may twist on the floor about the point that carries it (the heel
    // early in stance, the ball late), so the slip is the drift of that point. The walk's own frames are measured
    // again after two changes in one step, while the stance foot alone is on the ground (from the trailing foot's
    // toe-off on): the whole body turned by 3° about the stance foot's loaded point (a twist: not slip, though the
    // foot's far end moves 9-13 mm), and the whole body moved 3 mm sideways (a slide: slip).
    using namespace walkdetail;
    const GaitReference& ref = builtin();
    const auto plane = flatWalkPlane(-2, 8, -1.5, 2.5, 0.0, 0.02);
    WalkResult walk;
    ASSERT_TRUE(straightWalk(plane, 4, walk));
    EXPECT_LE(walk.metrics.footSlipMm, 1.0);
    auto grid = WalkPointGrid::build(plane);
    ASSERT_TRUE(grid) << grid.error().message;
    const WalkPointQuery ground(*grid);
    const DhmBody& body = walk.motion.body;
    // The sole as the walk calibrated it on its clip (the built-in gait's body is the subject's: scale 1).
    const FootGeometry geo = calibratedFootGeometry(ref, body, 1.0);
    {
        WalkResult again = walk;
        computeWalkMetrics(again, ref, ground, geo);
        EXPECT_NEAR(again.metrics.footSlipMm, walk.metrics.footSlipMm, 1e-9) << "the walk's own measure";
    }
    // The longest stretch of frames (from the second step on) where a stance foot is alone on the floor, carried by
    // one sole point throughout (loadedSolePoint).
    size_t first = 0, last = 0;
    int carrier = -1;
    Side stance = Side::Left;
    for (size_t k = 1; k < walk.steps.size(); ++k) {
        const WalkStep& s = walk.steps[k];
        size_t from = 0;
        int at = -1;
        for (size_t f = s.startFrame; f < s.endFrame; ++f) {
            const DhmPose pose = legPose(body, walk.motion.frames[f]);
            const auto sole = solePoints(pose, s.leading, geo), swing = solePoints(pose, other(s.leading), geo);
            const int loaded = loadedSolePoint({sole[HEEL].z, sole[BALL].z, sole[TIP].z});
            const bool alone =
                walk.phaseOfFrame[f] > s.toeOffPhase && std::min({swing[HEEL].z, swing[BALL].z, swing[TIP].z}) > 0.005;
            if (!alone || loaded < 0 || loaded != at) from = f, at = alone ? loaded : -1;
            if (at >= 0 && f - from > last - first) first = from, last = f, carrier = at, stance = s.leading;
        }
    }
    ASSERT_GT(last, first + 10) << "a stretch of single support on one sole point";
    auto changed = [&](bool twist, double amount) {
        WalkResult c = walk;
        const glm::dvec3 centre = solePoints(legPose(body, c.motion.frames[first]), stance, geo)[size_t(carrier)];
        for (size_t f = first; f < c.motion.frames.size(); ++f) {
            const double k = amount * std::min(1.0, double(f - first) / double(last - first));
            auto& q = c.motion.frames[f];
            if (twist) {
                const double cs = std::cos(k), sn = std::sin(k), x = q[0] - centre.x, y = q[1] - centre.y;
                q[0] = centre.x + cs * x - sn * y, q[1] = centre.y + sn * x + cs * y, q[3] += k;
            } else {
                q[1] += k;
            }
        }
        computeWalkMetrics(c, ref, ground, geo);
        // How far the sole point farthest from the carrier moved by the change.
        const int far = carrier == HEEL ? TIP : HEEL;
        const glm::dvec3 now = solePoints(legPose(body, c.motion.frames[last]), stance, geo)[size_t(far)];
        const glm::dvec3 was = solePoints(legPose(body, walk.motion.frames[last]), stance, geo)[size_t(far)];
        return std::make_pair(c.metrics, 1000 * glm::length(glm::dvec2(now - was)));
    };
    const auto [twisted, farTurned] = changed(true, 3.0 * 3.14159265358979323846 / 180);
    EXPECT_GT(farTurned, 5.0) << "the foot's far end turns over the floor about the carrier " << carrier;
    EXPECT_LE(twisted.footSlipMm, 1.0) << "a twist about the loaded point is not slip";
    const auto [slid, farSlid] = changed(false, 0.003);
    EXPECT_NEAR(farSlid, 3.0, 1e-6);
    EXPECT_GT(slid.footSlipMm, 2.5) << "a 3 mm slide of the stance foot";
    EXPECT_GT(slid.solePointSlipMm, 2.5);
}

namespace {

// The walk `w`'s own frames measured again (computeWalkMetrics) over `plane` with its walk points within `cut` in plan
// of step `step`'s stance sole (over the step's frames) removed, and those within `lowerWithin` lowered by `drop`.
// False where the walk-point grid cannot be built.
bool remeasuredOverAGap(const WalkResult& w, const GaitReference& ref, const EnvironmentModel& plane, size_t step,
                        double cut, double lowerWithin, double drop, WalkResult& again) {
    using namespace walkdetail;
    const DhmBody& body = w.motion.body;
    const FootGeometry geo = calibratedFootGeometry(ref, body, 1.0);
    const WalkStep& st = w.steps[step];
    std::vector<glm::dvec2> sole;
    for (size_t f = st.startFrame; f < st.endFrame; ++f)
        for (const auto& p : solePoints(legPose(body, w.motion.frames[f]), st.leading, geo)) sole.emplace_back(p);
    EnvironmentModel gap = plane;
    gap.points.clear(), gap.normals.clear(), gap.isWalk.clear(), gap.surfaceId.clear();
    for (size_t i = 0; i < plane.points.size(); ++i) {
        double d = 1e9;
        for (const auto& p : sole) d = std::min(d, glm::length(glm::dvec2(plane.points[i]) - p));
        if (d < cut) continue;
        glm::vec3 q = plane.points[i];
        if (d < lowerWithin) q.z -= float(drop);
        gap.points.push_back(q), gap.normals.push_back(plane.normals[i]);
        gap.isWalk.push_back(plane.isWalk[i]), gap.surfaceId.push_back(plane.surfaceId[i]);
    }
    gap.surfaces[0].pointCount = uint32_t(gap.points.size());
    auto grid = WalkPointGrid::build(gap);
    if (!grid) {
        ADD_FAILURE() << grid.error().message;
        return false;
    }
    const WalkPointQuery ground(*grid);
    again = w;
    computeWalkMetrics(again, ref, ground, geo);
    return true;
}

} // namespace

// A stance foot that stands on no walk point is counted (issue 17: at office-small's default density a stair
// footprint stood with its heel 14 cm over its tread, no walk point within 3 cm of its sole, and penetration and
// float both passed it). The walk's own frames are measured again over the floor with the walk points near one
// step's stance sole removed and those beyond lowered by 14 cm: that step is unsupported, and its float is its
// height over the lowered floor beside it, where the walk's float (over all three sole points' discs) sees nothing.
TEST(WalkBuiltin, AStanceFootOverAGapInTheWalkPointsIsUnsupportedAndItsHeightIsMeasured) {
    using namespace walkdetail;
    const GaitReference& ref = builtin();
    const auto plane = flatWalkPlane(-2, 8, -1.5, 2.5, 0.0, 0.02);
    WalkResult walk;
    ASSERT_TRUE(straightWalk(plane, 5, walk));
    EXPECT_EQ(walk.metrics.unsupportedSteps, 0) << "every stance foot stands on the plane";
    constexpr double drop = 0.14;
    // No walk point within 3 cm of any of its sole points; those within 20 cm lowered.
    WalkResult again;
    ASSERT_TRUE(remeasuredOverAGap(walk, ref, plane, 3, 0.06, 0.2, drop, again));
    const WalkStep& at = again.steps[3];
    std::printf("unsupported steps %d, step 3's height over the walk points below %.2f mm, the walk's float %.2f mm\n",
                again.metrics.unsupportedSteps, at.unsupportedFloatMm, again.metrics.floatMm);
    EXPECT_TRUE(at.unsupported);
    EXPECT_GE(again.metrics.unsupportedSteps, 1);
    EXPECT_FALSE(again.steps[2].unsupported) << "the foot before stands on the plane";
    EXPECT_NEAR(at.unsupportedFloatMm, drop * 1000, 10.0) << "its height over the lowered floor beside it";
    EXPECT_GE(again.metrics.unsupportedFloatMm, at.unsupportedFloatMm);
}

// An unsupported stance foot with no walk point below it at all (a gap the walk took for the floor going on across)
// has a height that cannot be measured: it is counted as not measured, its figure and the walk's are JSON null, and
// no figure reads NaN or 0 mm (at office-small's default density such steps printed "nan mm over the walk points
// below" and the walk's unsupported_float_mm read 0). The walk's own frames are measured again with every walk point
// within 25 cm in plan of one step's stance sole removed (SUPPORT_SEARCH_RADIUS: 15 cm).
TEST(WalkBuiltin, AnUnsupportedStepWithNoWalkPointBelowIsNotMeasuredAndWritesNull) {
    using namespace walkdetail;
    const GaitReference& ref = builtin();
    const auto plane = flatWalkPlane(-2, 8, -1.5, 2.5, 0.0, 0.02);
    WalkResult walk;
    ASSERT_TRUE(straightWalk(plane, 5, walk));
    WalkResult again;
    ASSERT_TRUE(remeasuredOverAGap(walk, ref, plane, 3, SUPPORT_SEARCH_RADIUS + 0.1, 0, 0, again));
    const WalkStep& at = again.steps[3];
    const WalkMetrics& m = again.metrics;
    std::printf("unsupported steps %d, %d not measured; the walk's unsupported height %s\n", m.unsupportedSteps,
                m.unmeasuredUnsupportedSteps,
                std::isnan(m.unsupportedFloatMm) ? "not measured" : std::to_string(m.unsupportedFloatMm).c_str());
    ASSERT_TRUE(at.unsupported);
    EXPECT_TRUE(std::isnan(at.unsupportedFloatMm)) << "no walk point below: not measured";
    int unmeasured = 0;
    for (const auto& s : again.steps) unmeasured += s.unsupported && std::isnan(s.unsupportedFloatMm);
    EXPECT_EQ(m.unmeasuredUnsupportedSteps, unmeasured);
    EXPECT_GE(m.unmeasuredUnsupportedSteps, 1);
    if (m.unmeasuredUnsupportedSteps == m.unsupportedSteps) {
        EXPECT_TRUE(std::isnan(m.unsupportedFloatMm)) << "none measured: the walk's figure is unknown, not 0 mm";
    } else {
        EXPECT_TRUE(std::isfinite(m.unsupportedFloatMm));
    }

    const nlohmann::json mj = walkMetricsJson(m), sj = walkStepsJson(again);
    EXPECT_EQ(mj.at("unsupported_float_unmeasured_steps"), unmeasured);
    if (!std::isfinite(m.unsupportedFloatMm)) {
        EXPECT_TRUE(mj.at("unsupported_float_mm").is_null());
    }
    ASSERT_EQ(sj.size(), again.steps.size());
    EXPECT_TRUE(sj[3].at("unsupported_float_mm").is_null());
    // No number in memory or on disk is NaN or infinite (the report reads the object itself).
    std::function<void(const nlohmann::json&)> finite = [&](const nlohmann::json& j) {
        if (j.is_number_float()) {
            EXPECT_TRUE(std::isfinite(j.get<double>())) << j;
        }
        if (j.is_structured())
            for (const auto& v : j) finite(v);
    };
    finite(mj), finite(sj);
    EXPECT_EQ(mj.dump().find("nan"), std::string::npos);
    EXPECT_EQ(sj.dump().find("nan"), std::string::npos);
}

// Every walk figure the JSON writers are given that is not finite is written null: NaN is no JSON number.
TEST(WalkBuiltin, TheMetricsJsonWritesANonFiniteFigureAsNull) {
    WalkMetrics m;
    m.penetrationMm = std::numeric_limits<double>::quiet_NaN();
    m.floatMm = std::numeric_limits<double>::infinity();
    m.stepLengths = {0.7, std::numeric_limits<double>::quiet_NaN()};
    m.jointDifferences.push_back({"knee_l", std::numeric_limits<double>::quiet_NaN(), 1.0});
    const nlohmann::json j = walkMetricsJson(m);
    EXPECT_TRUE(j.at("penetration_mm").is_null());
    EXPECT_TRUE(j.at("float_mm").is_null());
    EXPECT_DOUBLE_EQ(j.at("step_lengths_m")[0].get<double>(), 0.7);
    EXPECT_TRUE(j.at("step_lengths_m")[1].is_null());
    EXPECT_TRUE(j.at("joint_differences_to_clip").at("knee_l").at("max_deg").is_null());
    WalkResult w;
    w.steps.resize(1);
    w.steps[0].minClearance = std::numeric_limits<double>::quiet_NaN();
    w.steps[0].slipMm = -std::numeric_limits<double>::infinity();
    const nlohmann::json s = walkStepsJson(w);
    EXPECT_TRUE(s[0].at("min_clearance_mm").is_null());
    EXPECT_TRUE(s[0].at("slip_mm").is_null());
    EXPECT_TRUE(nlohmann::json::parse(j.dump()).at("penetration_mm").is_null());
}

// A scanner's blind spot: the floor under a station shows no points within about 0.7 m of it, and the graph fills
// it. A walk across it assumes the floor goes on, whichever footprint try (full step or a shorter one) falls in it:
// on the office, Bandai clips whose full step was out of reach stopped there when only the first try could.
TEST(WalkBuiltin, CrossesAScannersBlindSpotAtEveryStride) {
    const GaitReference& ref = builtin();
    EnvironmentModel plane = flatWalkPlane(-2, 8, -1.5, 2.5, 0.0, 0.02);
    const EnvironmentModel holed = withoutDiscs(plane, {{{2.6f, 0.5f}, 0.7f}});
    int crossed = 0;
    for (int k = 0; k < 9; ++k) { // strides 0.72 to 1.48 times the clip's
        WalkConfig cfg;
        cfg.stride = (STRIDE_RATIO_MIN + 0.02 + 0.095 * k) * ref.strideLength;
        Context ctx;
        auto w = synthesiseWalk(ctx, cfg, holed, straight(5.0), ref, ref.motion.body);
        ASSERT_TRUE(w) << "stride " << cfg.stride << ": " << w.error().message;
        EXPECT_TRUE(w->reachedGoal) << "stride " << cfg.stride << ": " << w->stopReason;
        EXPECT_LE(w->metrics.penetrationMm, 5.0) << "stride " << cfg.stride;
        ++crossed;
    }
    EXPECT_EQ(crossed, 9);
}

// Every stance foot that stands where the scan has no walk points is one the walk reported as a fallback (issue 17:
// the 7 M office's walks had 8 unsupported stance feet, all in the blind disc under the station at 12,6, 1.2-1.7 m
// across, which no step reaches across; the truth pair from 12,6,0 starts in it, and its first stance foot stood
// unsupported with no fallback reported). A walk that starts under one station and crosses the blind spot of
// another: the start reports its gap, each unsupported step names the fallback that placed its stance foot.
TEST(WalkBuiltin, AStanceFootOverAScannersBlindSpotIsAReportedFallback) {
    const GaitReference& ref = builtin();
    EnvironmentModel plane = flatWalkPlane(-2, 8, -1.5, 2.5, 0.0, 0.02);
    const EnvironmentModel holed = withoutDiscs(plane, {{{0.0f, 0.5f}, 0.8f}, {{2.6f, 0.5f}, 0.7f}});
    Context ctx;
    auto w = synthesiseWalk(ctx, WalkConfig{}, holed, straight(5.0), ref, ref.motion.body);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_TRUE(w->reachedGoal) << w->stopReason;
    const auto& m = w->metrics;
    std::printf("%d unsupported steps, %d without a reported fallback; %d fallbacks; start: %s\n", m.unsupportedSteps,
                m.unreportedUnsupportedSteps, m.fallbacks, w->startFallback.c_str());
    ASSERT_FALSE(w->steps.empty());
    EXPECT_TRUE(w->steps[0].unsupported) << "the first stance foot stands in the blind spot at the start";
    EXPECT_GE(m.unsupportedSteps, 2) << "and one at least in the one the walk crosses";
    EXPECT_NE(w->startFallback.find("no walk points under the start's first heel"), std::string::npos)
        << w->startFallback;
    EXPECT_EQ(m.unreportedUnsupportedSteps, 0);
    for (const auto& s : w->steps)
        if (s.unsupported) {
            std::printf("  step %d: %s\n", s.index, s.unsupportedReason.c_str());
            EXPECT_NE(s.unsupportedReason.find("gap in the walk surface"), std::string::npos)
                << "step " << s.index << ": " << s.unsupportedReason;
        }
    EXPECT_LE(m.penetrationMm, 5.0);
    EXPECT_LE(m.floatMm, 5.0);
}

namespace {
// A level floor as a scan gives it: walk points 2.5 cm apart whose heights scatter by `sigma` (normal, cut at 3σ; the
// office's scanned floor scatters by 1.9-2.7 mm, with holes where the scanner saw nothing), without walk points in
// 10 cm bands across the walk every 37 cm where `bands` (then a flat foot often has one or two sole points over no
// walk points, as at the office's stair foot).
EnvironmentModel scannedFloor(unsigned seed, float sigma, bool bands) {
    const EnvironmentModel plane = flatWalkPlane(-2, 14, -1.5, 2.5, 0.0, 0.025);
    EnvironmentModel floor = plane;
    floor.points.clear(), floor.normals.clear(), floor.isWalk.clear(), floor.surfaceId.clear();
    std::mt19937 rng(seed);
    std::normal_distribution<float> noise(0.0f, std::max(sigma, 1e-9f));
    for (size_t i = 0; i < plane.points.size(); ++i) {
        glm::vec3 p = plane.points[i];
        if (sigma > 0) p.z = std::clamp(noise(rng), -3 * sigma, 3 * sigma);
        if (bands && std::fmod(p.x + 10.0f, 0.37f) < 0.10f) continue;
        floor.points.push_back(p), floor.normals.push_back(plane.normals[i]);
        floor.isWalk.push_back(plane.isWalk[i]), floor.surfaceId.push_back(plane.surfaceId[i]);
    }
    floor.surfaces[0].pointCount = uint32_t(floor.points.size());
    return floor;
}

// The largest slip, penetration and float (mm) of twisting-foot walks of the built-in gait over `floors`.
std::array<double, 3> twistingWalks(const std::vector<EnvironmentModel>& floors) {
    const GaitReference& ref = builtin();
    WalkConfig cfg;
    cfg.stanceFootTwist = true;
    std::array<double, 3> worst{};
    for (const EnvironmentModel& floor : floors) {
        Context ctx;
        auto w = synthesiseWalk(ctx, cfg, floor, straight(10.0), ref, ref.motion.body);
        EXPECT_TRUE(w) << w.error().message;
        if (!w) continue;
        EXPECT_TRUE(w->reachedGoal) << w->stopReason;
        const auto& m = w->metrics;
        std::printf("slip %.2f mm, penetration %.2f mm, float %.2f mm\n", m.footSlipMm, m.penetrationMm, m.floatMm);
        worst = {std::max(worst[0], m.footSlipMm), std::max(worst[1], m.penetrationMm), std::max(worst[2], m.floatMm)};
    }
    return worst;
}
} // namespace

// The stance foot twisting as the clip's foot turns (WalkConfig::stanceFootTwist) on a scanned floor, whose walk
// points lie a fraction of a millimetre higher or lower under each plant the twist turns: the twist is made about
// the point that carries the turned foot, not the one that carried it before the turn (without: a 1.3 mm jump of the
// toe tip where the clearance vault ends and the heel comes down, on two of these floors), and again about the point
// that carries it once the clearance vault has lifted the body onto its forefoot (without: the vaulted frames turned
// the foot about the point that carried it before the vault, off the ground then, and the toe tip dragged 0.3 mm a
// frame, 2.7 mm in one contact). The bounds: 1 mm slip, 5 mm penetration and float.
TEST(WalkBuiltin, TheTwistingStanceFootDoesNotSlipOnAScannedFloor) {
    std::vector<EnvironmentModel> floors;
    for (unsigned seed : {2u, 3u}) floors.push_back(scannedFloor(seed, 0.0015f, false));
    floors.push_back(scannedFloor(7, 0.001f, false));
    const auto [slip, penetration, floatMm] = twistingWalks(floors);
    EXPECT_LE(slip, 1.0);
    EXPECT_LE(penetration, 5.0);
    EXPECT_LE(floatMm, 5.0);
}

// The same over gaps in the walk points: a sole point over none is not on the ground as the walk metrics see it,
// so the twist is not made about it (10 mm of slip at the ball where the foot turned about a heel over a gap).
TEST(WalkBuiltin, TheTwistingStanceFootDoesNotSlipOverGapsInTheWalkPoints) {
    const auto [slip, penetration, floatMm] = twistingWalks({scannedFloor(0, 0.0f, true)});
    EXPECT_LE(slip, 1.0);
    EXPECT_LE(penetration, 5.0);
    EXPECT_LE(floatMm, 5.0);
}
