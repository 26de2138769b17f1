// The stair step's internals shared by its parts (stairs.cpp, stair_stance.cpp, stair_trailing.cpp,
// stair_swing.cpp): the state one step carries from stage to stage and the secant solves' first step.
#pragma once

#include "walk/spline.h"
#include "walk/walker.h"

#include <array>
#include <cmath>

namespace host::walkdetail {

// The first step of a secant solve from x0: by a slope the last solve found where there is one (the tilt and roll of
// the next frame's foot change with their angle nearly as in the last), else a 0.05 rad probe.
inline double firstSecantStep(double x0, double f0, const double* slope) {
    return slope && std::abs(*slope) > 1e-9 ? x0 - f0 / *slope : x0 + 0.05;
}

// Keeps the slope of the last secant step, where it is one.
inline void keepSlope(double* slope, double x0, double f0, double x1, double f1) {
    if (slope && std::abs(x1 - x0) > 1e-12 && std::abs(f1 - f0) > 1e-12) *slope = (f1 - f0) / (x1 - x0);
}

// The state one stair step carries from stage to stage.
struct StairStep {
    const StairPlan& plan;
    Side stance, sw;
    DhmPosture qCur;
    DhmPose poseCur;
    bool up;
    double h0, h1, turn;
    WalkStep st;
    StairFoot sf;        // the stance foot
    DhmPosture target{}; // A7
    std::array<DhmPosture, FRAMES_PER_STEP> frames;
    std::array<DhmPose, FRAMES_PER_STEP> poses;
    std::array<double, FRAMES_PER_STEP> heading{};
    int iTo = 0;       // the trailing foot's toe-off frame
    double phiOff = 0; // ... and phase
    DhmPosture atToeOff{};
    std::array<ClampedSpline, 3> path; // the swing ankle's path (A9)
    double p2 = 0;                     // its last inner knot
    glm::dvec3 ankleAtContact{0.0};
    double landingPitch = 0;     // radians toe down at contact (A7)
    bool trailCap = false;       // the trailing foot's ankle keeps to the stair gait's
    bool flightAhead = false;    // the stance foot's surface has a riser ahead (a landing)
    bool offLanding = false;     // the swing foot leaves a landing between two flights, or the top floor going down
    bool stepOffLanding = false; // ... going down onto the first tread below it, from a stance foot on it too
    std::array<double, FRAMES_PER_STEP> raise{}; // metres the path rises for clearance, per frame
    StairStep(const StairPlan& p, Side s) : plan(p), stance(s), sw(other(s)), up(p.riser > 0), h0(0), h1(0), turn(0) {}
    double G(StairJoint j, double cycle) const { return stairAngle(up, j, cycle, plan.riser); }
    int hipSt() const { return dof(DhmDof::HipLFlexion, stance); }
    int kneeSt() const { return dof(DhmDof::KneeLFlexion, stance); }
};

} // namespace host::walkdetail
