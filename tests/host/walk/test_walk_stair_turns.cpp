// The stair patterns and the turns on the top landing: step-to puts both feet on each tread, and a walk that turns on
// the top landing onto the flight goes down one tread at a time, its trailing foot keeping its yaw.
#include "stair_walks.h"

#include "gait/database.h"
#include "walk/legs.h"
#include "walk/metrics_json.h"
#include "walk/reference.h"
#include "walk/terrain.h"
#include "walk/validate.h"
#include "walk/walk.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>

using namespace host;
using namespace host::walkdetail;
using namespace stairwalks;

namespace {

// Walks that turn on the top landing onto the flight going down, each with its metrics: (x of the walk along +y on
// the landing beyond the top nosing, radius of its quarter turn onto y = 0.8).
struct LandingTurn {
    double xc = 0, r = 0;
    WalkResult walk;
};
std::vector<LandingTurn> landingTurns(const WalkConfig& cfg = WalkConfig{}) {
    const auto model = flight();
    const double top = X0 + (RISERS - 1) * TREAD;
    std::vector<LandingTurn> out;
    for (const auto& [cx, r] : std::vector<std::pair<double, double>>{
             {0.3, 0.2}, {0.35, 0.3}, {0.5, 0.3}, {0.7, 0.2}, {0.95, 0.3}, {1.0, 0.2}}) {
        Trajectory t;
        auto add = [&](double x, double y) {
            const glm::dvec3 f(x, y, groundAt(x));
            t.floor.push_back(f);
            t.points.push_back(f + glm::dvec3(0, 0, 0.95));
        };
        const double xc = top + cx, y0 = 0.8 - r;
        for (double y = -0.6; y < y0; y += 0.05) add(xc, y);
        for (int k = 0; k <= 10; ++k) {
            const double a = 0.5 * 3.14159265358979 * k / 10.0;
            add(xc - r + r * std::cos(a), y0 + r * std::sin(a));
        }
        for (double x = xc - r - 0.05; x >= 0.5; x -= 0.05) add(x, 0.8);
        t.length = 0;
        for (size_t i = 1; i < t.floor.size(); ++i) t.length += glm::length(glm::dvec2(t.floor[i] - t.floor[i - 1]));
        Context ctx;
        auto w = synthesiseWalk(ctx, cfg, model, t, builtin(), builtin().motion.body);
        EXPECT_TRUE(w) << w.error().message;
        if (!w) continue;
        std::printf("turn at x %.2f, radius %.1f: penetration %.2f mm, float %.2f mm, slip %.2f mm\n", xc, r,
                    w->metrics.penetrationMm, w->metrics.floatMm, w->metrics.footSlipMm);
        out.push_back({xc, r, std::move(*w)});
    }
    return out;
}

} // namespace

// Step-to climbs the flight with both feet on each tread: the leading foot onto the next tread, the other beside it.
TEST(WalkStairs, StepToPutsBothFeetOnEachTread) {
    Context ctx;
    const auto model = flight();
    WalkConfig cfg;
    cfg.stairPattern = StairPattern::StepTo;
    auto w = synthesiseWalk(ctx, cfg, model, along(0.5, 7.5), builtin(), builtin().motion.body);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_TRUE(w->reachedGoal) << w->stopReason;
    std::map<int, int> onTread;
    for (const auto& f : w->footprints)
        if (f.step >= 0) onTread[int(std::lround(landsAt(*w, f) / RISER))]++;
    for (int k = 1; k < RISERS; ++k) EXPECT_EQ(onTread[k], 2) << "tread " << k << "\n" << describe(*w);
}

// A walk that turns on the top landing onto the flight going down: its last level step ends with the toe over the
// top nosing, and the stair step after it took the stance foot for one on the top tread and went down to the second
// (from these turns; on the office from the mezzanine to 3,6,0). One foot per tread: the stance foot stands on its
// heel's surface.
// Also with the stance foot twisting as the clip's (WalkConfig::stanceFootTwist): the last level step's heel lies 3-4
// cm further round the turn, and the step that turns on the landing first lands beside it (at x 6.47 it needed its heel
// 10 cm past the stance heel, and the stair step went 12.4 cm out of reach instead, the next foot past tread 9).
TEST(WalkStairs, ATurnOnTheTopLandingGoesDownOneTreadAtATime) {
    for (const bool twist : {false, true}) {
        WalkConfig cfg;
        cfg.stanceFootTwist = twist;
        for (const auto& [xc, r, w] : landingTurns(cfg)) {
            EXPECT_TRUE(w.reachedGoal) << w.stopReason;
            std::map<int, int> onTread; // a forefoot landing puts the heel up to 6 cm above its tread
            for (const auto& f : w.footprints)
                if (f.step >= 0 && f.heel.z > 0.08 && f.heel.z < RISERS * RISER - 0.05)
                    onTread[int((f.heel.z + 0.03) / RISER)]++;
            for (int k = 1; k < RISERS; ++k)
                EXPECT_EQ(onTread[k], 1) << (twist ? "twisting" : "held") << " stance foot, turn at x " << xc
                                         << ", radius " << r << ": tread " << k << "\n"
                                         << describe(w);
        }
    }
}

// The feet of those walks stand on their treads (the acceptance's 5 mm against the walk points, slip 1 mm). By turn
// (x, radius), penetration / float / slip in mm: 0.3/0.2: 1.8/1.9/0.07, 0.35/0.3: 0.0/1.9/0.5, 0.5/0.3: 1.1/1.7/0.1,
// 0.7/0.2: 0.0/1.9/0.1, 0.95/0.3: 0.2/1.9/0.1, 1.0/0.2: 0.0/1.9/0.1. The two tight turns' last level foot stands with
// its heel 4 cm inside the top nosing and its forefoot over the first tread, the ball drooping 11 mm below the landing
// in the air: the stair step took that ball for the stance foot's carrier (a forefoot landing) and laid the foot flat
// at its height, the heel 11 mm into the landing (11.0/6.2/0.8 and 10.6/6.3/0.8 before the ball had to rest on a
// surface to carry it). (122.3/37.7/18.4 at 0.95/0.3 before the step that turns on the landing first could land
// beside the stance heel; 0.7/1.9/3.1, 121.5/1.9/18.5 and 19.3/1.9/2.9 before the stair stance kept to the stair
// gait's ankle; 105.6/46.1/20.0 at 1.0/0.2 before the walker turned on the landing first: its first stair footprint,
// at the flight's direction while the pelvis had turned only part of the way, was 15 cm out of the swing leg's reach,
// and the next two feet stood 10 to 13 cm inside their treads).
TEST(WalkStairs, ATurnOnTheTopLandingKeepsTheFeetOnTheirTreads) {
    for (const auto& [xc, r, w] : landingTurns()) {
        EXPECT_LE(w.metrics.penetrationMm, 5.0) << "turn at x " << xc << ", radius " << r << "\n" << describe(w);
        EXPECT_LE(w.metrics.floatMm, 5.0) << "turn at x " << xc << ", radius " << r;
        EXPECT_LE(w.metrics.footSlipMm, 1.0) << "turn at x " << xc << ", radius " << r;
    }
}

// A walk that turns on the top landing onto the flight going down twists the trailing foot's leg: where the hip's
// rotation cannot hold the foot's yaw, the leg's IK reaches the ankle and toe joint with the foot rolled about the
// line between them, its heel sliding sideways over its tread (by 17.5 mm on the office-small scan, the foot rolled
// 21°). A pitch of the trailing foot counts only with its yaw held; otherwise its heel rises further, or it leaves
// its tread.
TEST(WalkStairs, TheTrailingFootKeepsItsYawWhenTheWalkTurnsOntoTheFlight) {
    double worst = 0;
    std::string at;
    for (const auto& [xc, r, walk] : landingTurns()) {
        const WalkResult* w = &walk;
        for (const auto& s : w->steps) {
            if (s.mode == StepMode::Level) continue;
            // The trailing foot's roll: the rise of its segment's left axis, from the step's first frame through
            // double support.
            const size_t foot = size_t(int(DhmPoint::AnkleL) + (s.leading == Side::Left ? 6 : 0));
            auto roll = [&](size_t f) {
                return (dhmForwardKinematics(w->motion.body, w->motion.frames[f]).rotation[foot] * glm::dvec3(0, 1, 0))
                    .z;
            };
            const double r0 = roll(s.startFrame);
            for (size_t f = s.startFrame + 1; f <= s.endFrame && w->phaseOfFrame[f] <= s.toeOffPhase; ++f)
                if (const double d = std::abs(roll(f) - r0); d > worst)
                    worst = d, at = "turn at x " + std::to_string(xc) + ", radius " + std::to_string(r) + ", step " +
                                    std::to_string(s.index) + "\n" + describe(*w);
        }
    }
    // 0.02 (1.1°): the yaw is held to 0.005 rad, and the roll that comes with it is a few times that.
    EXPECT_LE(worst, 0.02) << at;
}
