#pragma once
// The stair walks' shared scene and helpers (tests/host/walk/test_walk_stair*.cpp): a straight flight on analytic
// geometry, trajectories along it, the built-in reference gait, and what a failure's message shows of a walk.

#include "synthetic_model.h"

#include "builtin_gait.h"
#include "walk/legs.h"
#include "walk/terrain.h"
#include "walk/walk.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

namespace stairwalks {

// The stair tests read as the walker's own code does.
using namespace host;
using namespace host::walkdetail;

inline const GaitReference& builtin() {
    return testsupport::builtinGait();
}

inline constexpr double RISER = 0.16, TREAD = 0.28, X0 = 3.0; // the first riser at x = X0
inline constexpr int RISERS = 10;

// A straight flight along +x across y ∈ [0, 1.6] into `m`: floor to X0, RISERS risers of RISER, treads of TREAD, up
// to the head riser at x = X0 + (RISERS - 1) · TREAD (the top landing is the caller's). `skipTread` (1-based) leaves
// one tread without walk points (a scan shadow); `bareFront` metres of each tread's front (by the riser above it) have
// none, as where a coarse scan's walk points stop short of the riser.
inline void flightToTheHeadRiser(testsupport::SyntheticModel& m, int skipTread = 0, double bareFront = 0) {
    m.floor(0, 0, X0, 1.6, 0.0, 0);
    for (int k = 1; k < RISERS; ++k) {
        const double x = X0 + (k - 1) * TREAD;
        if (k != skipTread) m.floor(x, 0, x + TREAD - bareFront, 1.6, k * RISER, k);
        m.riserAcrossY(0, 1.6, x, (k - 1) * RISER, k * RISER, false);
    }
    const double top = X0 + (RISERS - 1) * TREAD;
    m.riserAcrossY(0, 1.6, top, (RISERS - 1) * RISER, RISERS * RISER, false);
}

// The flight above with a top landing 3 m long; `voxel` spaces the walk points.
inline EnvironmentModel flight(int skipTread = 0, double voxel = 0.03, double bareFront = 0) {
    testsupport::SyntheticModel m(voxel);
    flightToTheHeadRiser(m, skipTread, bareFront);
    const double top = X0 + (RISERS - 1) * TREAD;
    m.floor(top, 0, top + 3.0, 1.6, RISERS * RISER, RISERS);
    return m.build();
}

inline double groundAt(double x) {
    if (x < X0) return 0;
    const int k = std::min(RISERS, 1 + int(std::floor((x - X0) / TREAD)));
    return k * RISER;
}

// A trajectory along y = 0.8 from x0 to x1 over the flight, with its floor points.
inline Trajectory along(double x0, double x1) {
    Trajectory t;
    const double dir = x1 > x0 ? 1 : -1;
    for (double x = x0; dir * (x1 - x) >= -1e-9; x += 0.1 * dir) {
        const glm::dvec3 f(x, 0.8, groundAt(x));
        t.floor.push_back(f);
        t.points.push_back(f + glm::dvec3(0, 0, 0.95));
    }
    t.length = std::abs(x1 - x0);
    return t;
}

// What each step did, for a failure's message.
inline std::string describe(const WalkResult& w) {
    std::string out;
    char buf[256];
    for (size_t i = 0; i < w.steps.size(); ++i) {
        const auto& s = w.steps[i];
        const Footprint* f = nullptr;
        for (const auto& x : w.footprints)
            if (x.step == s.index) f = &x;
        std::snprintf(buf, sizeof buf,
                      "step %d %s riser %.3f heel %.3f %.3f %.3f yaw %.1f ik %.4f clr %.1f pen %.1f slip %.1f %s\n",
                      s.index, stepModeName(s.mode), s.riser, f ? f->heel.x : 0.0, f ? f->heel.y : 0.0,
                      f ? f->heel.z : 0.0, f ? f->yaw * 57.29578 : 0.0, s.ikResidual, s.minClearance * 1000,
                      s.penetrationMm, s.slipMm, s.fallback.c_str());
        out += buf;
    }
    return out;
}

// The sole points (heel, ball, toe tip) of a footprint at its contact, and the height of the lower of heel and ball
// (the one that lands: the heel on the level, the ball where a foot lands on its forefoot on a tread).
inline std::array<glm::dvec3, 3> soleAtContact(const WalkResult& w, const Footprint& f) {
    return solePoints(legPose(w.motion.body, w.motion.frames[f.frame]), f.side, footGeometry(w.motion.body));
}
inline double landsAt(const WalkResult& w, const Footprint& f) {
    const auto sole = soleAtContact(w, f);
    return std::min(sole[HEEL].z, sole[BALL].z);
}

inline Terrain terrainOf(const EnvironmentModel& model, const Trajectory& t) {
    auto grid = WalkPointGrid::build(model);
    EXPECT_TRUE(grid) << grid.error().message;
    WalkPointQuery q(*grid);
    return analyseTerrain(TerrainConfig{}, makePolyline(t.floor), q);
}

} // namespace stairwalks
