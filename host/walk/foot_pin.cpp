// The trailing foot on the ground: the stance foot's sole points pinned to their plants, and the swing foot's sample
// points for the clearance check (see walk.h for the method).
#include "walk/walker.h"

#include <algorithm>
#include <cmath>

namespace host::walkdetail {

namespace {

// Solves the n×n system in A (augmented with its right-hand side in column n) by Gaussian elimination with partial
// pivoting; n ≤ 5 and A symmetric positive definite (damped), so a pivot never vanishes.
void solveSmall(double (&A)[5][6], int n, double* x) {
    for (int c = 0; c < n; ++c) {
        int piv = c;
        for (int r = c + 1; r < n; ++r)
            if (std::abs(A[r][c]) > std::abs(A[piv][c])) piv = r;
        if (piv != c)
            for (int k = 0; k <= n; ++k) std::swap(A[c][k], A[piv][k]);
        for (int r = c + 1; r < n; ++r) {
            const double f = A[r][c] / A[c][c];
            for (int k = c; k <= n; ++k) A[r][k] -= f * A[c][k];
        }
    }
    for (int r = n - 1; r >= 0; --r) {
        double v = A[r][n];
        for (int k = r + 1; k < n; ++k) v -= A[r][k] * x[k];
        x[r] = v / A[r][r];
    }
}

// Metres above its plant at which a touched forefoot point beside a forefoot carrier is let go: twice the contact
// band it touched within (a hysteresis; the factor is tuned). Let go at the band itself, the point stopped holding the
// hip rotation and the foot's yaw went back to the clip's about the carrier in one frame: the twisting stance foot's
// trailing toe tip on the 1:6 ramp's foot, 1.0-1.1 mm over its plant in the last double-support frames, swung 5.1 mm
// sideways and the walk slipped 6.28 mm; at twice the band it stays held to toe-off (1.51 mm). Keeping the yaw until
// toe-off instead pinned the foot against the clips' turning forefoot (the hip rotation's max error up to 3 degrees
// worse on the shared clips).
constexpr double RELEASE_BAND = 2 * TOUCH_BAND;

} // namespace

std::array<glm::dvec3, 5> Walker::swingSamples(const DhmPose& pose, Side side) const {
    const auto s = solePoints(pose, side, m_geo);
    return {s[HEEL], glm::mix(s[HEEL], s[BALL], 1.0 / 3), glm::mix(s[HEEL], s[BALL], 2.0 / 3), s[BALL], s[TIP]};
}

// Weighted minimum-norm corrections (damped Gauss-Newton, numerical Jacobian)
// of hip flexion, abduction, knee, ankle dorsiflexion, toe extension and hip
// rotation that put the foot's carrying sole point (the one that would sink
// deepest) onto its plant. A touched toe tip or ball on its plant's height
// beside the one that holds the foot's place keeps its place too: the toe joint
// lets both stand while the heel rises, the hip rotation keeps the foot's yaw.
// (With the carrier alone, the toes coming down as the clip's do slid the ball
// or the tip by up to 1.8 mm at toe-off; without the hip rotation, holding both
// forced the yaw through the knee, up to 10° off the clip.) It is let go only at
// RELEASE_BAND above its plant. With heightOnly, only the
// deepest point's height: it rises onto its plant's height wherever it is, and
// the foot's plants stay as they are.
void Walker::pinLeg(DhmPosture& q, Side side, const DhmPose& pose, PlantedFoot& foot, bool heightOnly) const {
    constexpr int NJ = PIN_DOFS;
    const int dofs[NJ] = {dof(DhmDof::HipLFlexion, side),   dof(DhmDof::HipLAbduction, side),
                          dof(DhmDof::KneeLFlexion, side),  dof(DhmDof::AnkleLDorsiflexion, side),
                          dof(DhmDof::ToeLExtension, side), dof(DhmDof::HipLRotation, side)};
    // Inverse weights: how readily each joint takes a share (the knee near
    // extension is the most sensitive).
    double share[NJ] = {0.15, 0.3, 1.0, 1.0, 1.0, 1.0};
    // Only the leg below the hip changes: its FK from the pelvis of `pose`.
    DhmPose p = pose;
    p.position[0] = glm::dvec3(q[0], q[1], q[2]);
    auto sole = [&](const DhmPosture& x) {
        updateLeg(m_body, x, side, p);
        return solePoints(p, side, m_geo);
    };
    // A sole point that has not touched has its plant's height from the flat foot's layout, but comes down where the
    // leg brings it, off that place (the toe joint bent, the foot turned): it sinks no deeper than HEEL_SINK below the
    // walk points within the metrics' 3 cm of where it is. The office's door S-bend put a trailing toe tip 8 mm off
    // its layout's place over a patch of floor 7.6 mm high, and it went 6.1 mm into the patch as the heel rose.
    {
        const auto s0 = sole(q);
        for (int i = 0; i < 3; ++i) {
            if (foot.touched[size_t(i)]) continue;
            const glm::dvec3 at(s0[size_t(i)].x, s0[size_t(i)].y, foot.sole[size_t(i)].z);
            if (const auto h = m_query.surfaceHeight(at, 0.03, 0.05, 0.05))
                foot.sole[size_t(i)].z = std::max(foot.sole[size_t(i)].z, *h - HEEL_SINK);
        }
    }
    for (int it = 0; it < 6; ++it) {
        const auto s0 = sole(q);
        double deepest = 0;
        const int k = deepestSolePoint(foot, s0, deepest);
        // Until the deepest point has touched, the last carrier holds the foot's place and the deepest point
        // only its height; once it touches it holds both where it touched.
        const int hold = foot.touched[size_t(k)] ? k : foot.carrier;
        // The other forefoot point, where it has touched and stands within RELEASE_BAND of its plant's height.
        int also = -1;
        if (!heightOnly && hold != HEEL) {
            const int o = hold == BALL ? TIP : BALL;
            if (foot.touched[size_t(o)] && foot.sole[size_t(o)].z - s0[size_t(o)].z > -RELEASE_BAND) also = o;
        }
        const int n = heightOnly ? 1 : also >= 0 ? 5 : 3;
        auto pick = [&](const std::array<glm::dvec3, 3>& s, double* out) {
            out[0] = s[size_t(k)].z;
            if (n == 1) return;
            out[1] = s[size_t(hold)].x, out[2] = s[size_t(hold)].y;
            if (n == 5) out[3] = s[size_t(also)].x, out[4] = s[size_t(also)].y;
        };
        double e[5], c0[5];
        pick(s0, c0);
        {
            const auto& t = foot.sole;
            e[0] = t[size_t(k)].z - c0[0];
            // A point above its plant's height is not pulled down: the foot lifts off as the clip's does
            // before the toe-off detected on the clip (pulling it down straightened the knee by up to 8°).
            if (e[0] < 0) e[0] = 0;
            if (n > 1) e[1] = t[size_t(hold)].x - c0[1], e[2] = t[size_t(hold)].y - c0[2];
            if (n > 3) e[3] = t[size_t(also)].x - c0[3], e[4] = t[size_t(also)].y - c0[4];
        }
        double norm = 0;
        for (int r = 0; r < n; ++r) norm += e[r] * e[r];
        if (norm < 1e-8) break;
        double J[NJ][5];
        const double h = 1e-4;
        for (int j = 0; j < NJ; ++j) {
            DhmPosture x = q;
            x[size_t(dofs[j])] += h;
            double c1[5];
            pick(sole(x), c1);
            for (int r = 0; r < n; ++r) J[j][r] = (c1[r] - c0[r]) / h;
        }
        // Δθ = W⁻¹ Jᵀ (J W⁻¹ Jᵀ + λI)⁻¹ e
        double y[5];
        {
            double A[5][6];
            for (int r = 0; r < n; ++r) {
                for (int c = 0; c < n; ++c) {
                    A[r][c] = r == c ? 1e-6 : 0.0;
                    for (int j = 0; j < NJ; ++j) A[r][c] += share[j] * J[j][r] * J[j][c];
                }
                A[r][n] = e[r];
            }
            solveSmall(A, n, y);
        }
        for (int j = 0; j < NJ; ++j) {
            const int d = dofs[j];
            double t = 0;
            for (int r = 0; r < n; ++r) t += J[j][r] * y[r];
            t = std::clamp(share[j] * t, -0.2, 0.2);
            const double v = q[size_t(d)] + t, c = m_ref.clampToRange(d, v);
            if (c != v) share[j] = 0; // at its range limit: the other joints take over
            q[size_t(d)] = c;
        }
    }
    if (heightOnly) return;
    // Sole points on their plant's height now touch where they are; the deepest carries.
    const auto s1 = sole(q);
    int k = 0;
    double deepest = -1e300;
    for (int i = 0; i < 3; ++i) {
        const double d = foot.sole[size_t(i)].z - s1[size_t(i)].z;
        if (d > deepest) deepest = d, k = i;
        if (foot.touched[size_t(i)]) continue;
        // A point touches within the contact band of its plant's height, or of the walk points beneath it as the walk
        // metrics find them where those lie above the plant (the guard above lets a plant lie up to HEEL_SINK under
        // them): the walker's touch-down is then where the metrics see one, its plant no lower than those points or
        // the point itself. On office-small (3 M points, room C to room D) a trailing toe
        // tip's plant lay 2.3 mm under the highest walk point within 3 cm; the tip came down 1-1.7 mm above its plant,
        // under that point, and moved 2.5 mm over two frames, which the metrics counted as the loaded point sliding.
        bool touches = d > -TOUCH_BAND;
        if (!touches)
            if (const auto g = m_query.contactHeight(s1[size_t(i)]);
                g && *g > foot.sole[size_t(i)].z && s1[size_t(i)].z - *g < TOUCH_BAND) {
                foot.sole[size_t(i)].z = std::max(foot.sole[size_t(i)].z, std::min(s1[size_t(i)].z, *g));
                touches = true;
            }
        if (touches) {
            foot.sole[size_t(i)].x = s1[size_t(i)].x, foot.sole[size_t(i)].y = s1[size_t(i)].y;
            foot.touched[size_t(i)] = true;
        }
    }
    if (foot.touched[size_t(k)]) foot.carrier = k;
    // Points that have risen above the contact band have left the ground (touch down afresh); a forefoot point beside
    // a forefoot carrier above RELEASE_BAND.
    for (int i = 0; i < 3; ++i) {
        const double band = i != HEEL && foot.carrier != HEEL ? RELEASE_BAND : TOUCH_BAND;
        if (i != foot.carrier && foot.touched[size_t(i)] && foot.sole[size_t(i)].z - s1[size_t(i)].z < -band)
            foot.touched[size_t(i)] = false;
    }
}

} // namespace host::walkdetail
