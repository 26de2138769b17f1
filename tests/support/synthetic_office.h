#pragma once
// A large office from analytic geometry for benchmarks: rooms of 6 m × 5 m on both sides of a 2 m corridor, `rooms`
// per side, on two storeys 3 m apart (not connected), doors of 0.9 m with 2 cm thresholds.
#include "synthetic_model.h"

namespace testsupport {

inline SyntheticModel syntheticOffice(double voxel, int rooms) {
    SyntheticModel g(voxel);
    const double RW = 6.0, RD = 5.0, CW = 2.0, T = 0.1;
    const double W = rooms * RW, D = 2 * RD + CW;
    for (int s = 0; s < 2; ++s) {
        const double z = 3.0 * s, H = z + 2.9;
        g.floor(0, 0, W, D, z, s);
        if (s == 0) g.ceiling(0, 0, W, D, 2.95);
        g.solid(-T, -T, W + T, 0, z, H);
        g.solid(-T, D, W + T, D + T, z, H);
        g.solid(-T, -T, 0, D + T, z, H);
        g.solid(W, -T, W + T, D + T, z, H);
        for (int side = 0; side < 2; ++side) {
            const double wy = side == 0 ? RD : RD + CW; // corridor wall line
            for (int r = 0; r < rooms; ++r) {
                const double x0 = r * RW, dx = x0 + 2.0;
                g.solid(x0, wy - T / 2, dx, wy + T / 2, z, H);
                g.solid(dx + 0.9, wy - T / 2, x0 + RW, wy + T / 2, z, H);
                g.solid(dx, wy - T / 2, dx + 0.9, wy + T / 2, z + 2.1, H);
                g.bump(dx, wy - 0.1, dx + 0.9, wy + 0.1, z, 0.02);
                if (r > 0) {
                    const double y0 = side == 0 ? 0 : RD + CW, y1 = side == 0 ? RD : D;
                    g.solid(x0 - T / 2, y0, x0 + T / 2, y1, z, H);
                }
            }
        }
    }
    return g;
}

} // namespace testsupport
