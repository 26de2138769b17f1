#include "route/trajectory.h"

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include <algorithm>
#include <cmath>
#include <optional>

namespace host {

double FreeSpace::clearanceAscent(const glm::dvec3& p, glm::dvec3& direction) const {
    const double h = 0.02; // finite-difference step (m)
    const double cx = clearance(p + glm::dvec3(h, 0, 0)) - clearance(p - glm::dvec3(h, 0, 0));
    const double cy = clearance(p + glm::dvec3(0, h, 0)) - clearance(p - glm::dvec3(0, h, 0));
    const double len = std::sqrt(cx * cx + cy * cy);
    direction = len > 1e-9 * 2 * h ? glm::dvec3(cx / len, cy / len, 0) : glm::dvec3(0);
    return clearance(p);
}

CubicSpline1D::CubicSpline1D(std::vector<double> t, std::vector<double> y) : m_t(std::move(t)), m_y(std::move(y)) {
    const size_t n = m_t.size();
    m_m.assign(n, 0.0);
    if (n < 3) return;
    // Tridiagonal system for natural end conditions (m_0 = m_{n-1} = 0), Thomas algorithm.
    std::vector<double> a(n, 0), b(n, 1), c(n, 0), d(n, 0);
    for (size_t i = 1; i + 1 < n; ++i) {
        const double h0 = m_t[i] - m_t[i - 1], h1 = m_t[i + 1] - m_t[i];
        a[i] = h0;
        b[i] = 2 * (h0 + h1);
        c[i] = h1;
        d[i] = 6 * ((m_y[i + 1] - m_y[i]) / h1 - (m_y[i] - m_y[i - 1]) / h0);
    }
    for (size_t i = 1; i < n; ++i) {
        const double w = a[i] / b[i - 1];
        b[i] -= w * c[i - 1];
        d[i] -= w * d[i - 1];
    }
    m_m[n - 1] = d[n - 1] / b[n - 1];
    for (size_t i = n - 1; i-- > 0;) m_m[i] = (d[i] - c[i] * m_m[i + 1]) / b[i];
}

size_t CubicSpline1D::segment(double t) const {
    auto it = std::upper_bound(m_t.begin(), m_t.end(), t);
    size_t i = it == m_t.begin() ? 0 : static_cast<size_t>(it - m_t.begin() - 1);
    return std::min(i, m_t.size() - 2);
}

double CubicSpline1D::operator()(double t) const {
    if (m_t.empty()) return 0;
    if (m_t.size() == 1) return m_y[0];
    t = std::clamp(t, m_t.front(), m_t.back());
    const size_t i = segment(t);
    const double h = m_t[i + 1] - m_t[i], A = (m_t[i + 1] - t) / h, B = (t - m_t[i]) / h;
    return A * m_y[i] + B * m_y[i + 1] + ((A * A * A - A) * m_m[i] + (B * B * B - B) * m_m[i + 1]) * h * h / 6;
}

double CubicSpline1D::derivative(double t) const {
    if (m_t.size() < 2) return 0;
    t = std::clamp(t, m_t.front(), m_t.back());
    const size_t i = segment(t);
    const double h = m_t[i + 1] - m_t[i], A = (m_t[i + 1] - t) / h, B = (t - m_t[i]) / h;
    return (m_y[i + 1] - m_y[i]) / h + ((1 - 3 * A * A) * m_m[i] + (3 * B * B - 1) * m_m[i + 1]) * h / 6;
}

CubicSpline1D::Sample CubicSpline1D::sample(double t, size_t& seg) const {
    if (m_t.empty()) return {0, 0, 0};
    if (m_t.size() == 1) return {m_y[0], 0, 0};
    t = std::clamp(t, m_t.front(), m_t.back());
    size_t i = std::min(seg, m_t.size() - 2);
    if (m_t[i] > t) i = segment(t); // the hint is ahead of t: search
    while (i + 2 < m_t.size() && m_t[i + 1] <= t) ++i;
    seg = i;
    const double h = m_t[i + 1] - m_t[i], A = (m_t[i + 1] - t) / h, B = (t - m_t[i]) / h;
    return {A * m_y[i] + B * m_y[i + 1] + ((A * A * A - A) * m_m[i] + (B * B * B - B) * m_m[i + 1]) * h * h / 6,
            (m_y[i + 1] - m_y[i]) / h + ((1 - 3 * A * A) * m_m[i] + (3 * B * B - 1) * m_m[i + 1]) * h / 6,
            A * m_m[i] + B * m_m[i + 1]};
}

double CubicSpline1D::second(double t) const {
    if (m_t.size() < 2) return 0;
    t = std::clamp(t, m_t.front(), m_t.back());
    const size_t i = segment(t);
    const double h = m_t[i + 1] - m_t[i], A = (m_t[i + 1] - t) / h, B = (t - m_t[i]) / h;
    return A * m_m[i] + B * m_m[i + 1];
}

namespace {

double horizontal(const glm::dvec3& a, const glm::dvec3& b) {
    const double dx = a.x - b.x, dy = a.y - b.y;
    return std::sqrt(dx * dx + dy * dy);
}

std::vector<glm::dvec3> resample(const std::vector<glm::dvec3>& pts, double spacing) {
    std::vector<double> s(pts.size(), 0);
    for (size_t i = 1; i < pts.size(); ++i) s[i] = s[i - 1] + horizontal(pts[i], pts[i - 1]) + 1e-9;
    const double total = s.back();
    const size_t n = std::max<size_t>(2, static_cast<size_t>(std::ceil(total / spacing)) + 1);
    std::vector<glm::dvec3> out;
    out.reserve(n);
    size_t seg = 0;
    for (size_t k = 0; k < n; ++k) {
        const double target = total * static_cast<double>(k) / static_cast<double>(n - 1);
        while (seg + 2 < pts.size() && s[seg + 1] < target) ++seg;
        const double len = s[seg + 1] - s[seg];
        const double u = len > 0 ? std::clamp((target - s[seg]) / len, 0.0, 1.0) : 0.0;
        out.push_back(pts[seg] + u * (pts[seg + 1] - pts[seg]));
    }
    return out;
}

/// Banded Cholesky factor L (diagonal l0, sub-diagonals l1, l2) of a symmetric positive definite pentadiagonal A
/// (diagonal a0, super-diagonals a1, a2): factor once, then solve for several right-hand sides, O(n) each.
struct PentadiagonalCholesky {
    std::vector<double> l0, l1, l2, y;

    void factor(const std::vector<double>& a0, const std::vector<double>& a1, const std::vector<double>& a2) {
        const size_t n = a0.size();
        l0.assign(n, 0.0);
        l1.assign(n, 0.0);
        l2.assign(n, 0.0);
        for (size_t i = 0; i < n; ++i) {
            if (i >= 2) l2[i] = a2[i - 2] / l0[i - 2];
            if (i >= 1) l1[i] = (a1[i - 1] - (i >= 2 ? l2[i] * l1[i - 1] : 0.0)) / l0[i - 1];
            l0[i] = std::sqrt(std::max(1e-300, a0[i] - l1[i] * l1[i] - l2[i] * l2[i]));
        }
    }
    void solve(const std::vector<double>& b, std::vector<double>& x) {
        const size_t n = l0.size();
        y.resize(n);
        for (size_t i = 0; i < n; ++i)
            y[i] = (b[i] - (i >= 1 ? l1[i] * y[i - 1] : 0.0) - (i >= 2 ? l2[i] * y[i - 2] : 0.0)) / l0[i];
        x.assign(n, 0.0);
        for (size_t i = n; i-- > 0;)
            x[i] = (y[i] - (i + 1 < n ? l1[i + 1] * x[i + 1] : 0.0) - (i + 2 < n ? l2[i + 2] * x[i + 2] : 0.0)) / l0[i];
    }
};

// A flight of stairs is walked straight up its axis, as people do: the band's stretches that climb steeply (more than
// STAIR_SLOPE over ±0.4 m, so two risers or more) are found, and the flight's axis is read from its treads: at each
// steep band point, the floor within 0.5 m at that point's own height (sampled every 4 cm) is the tread's patch, a
// strip whose long axis runs along the risers, so its short axis (by the patch's second moments) is the flight's. The
// axes of the strips (patches at least 2.5× longer than wide) are averaged as doubled angles. The stretch, with 0.6 m
// of floor before and after so that the walker turns on the floor or the landing, gets targets on one line of that
// direction: through the stretch's mean lateral place, or the nearest lateral place where the line keeps the clearance
// the band promises. Stretches of one direction separated by a landing shorter than 2.5 m become one line; a flight
// whose treads disagree by more than about 10° (a curving flight) keeps the band's own targets.
constexpr double STAIR_SLOPE = 0.3;

struct StairLine {
    size_t i0 = 0, i1 = 0; // band points [i0, i1] may go onto the line
    size_t c0 = 0, c1 = 0; // ... and [c0, c1], the steep ones, must
    glm::dvec2 dir{0.0};
    glm::dvec2 doubled{0.0}; // Σ (cos 2φ, sin 2φ) of the treads' short axes
    int treads = 0;
};

// The short axis of the tread under p (the floor within 0.5 m at p's height ± 1 cm), as an angle, or nullopt where
// the patch is not a strip.
std::optional<double> treadAxis(const glm::dvec3& p, const FreeSpace& space) {
    constexpr double R = 0.5, H = 0.04;
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    int cnt = 0;
    for (double dx = -R; dx <= R + 1e-9; dx += H)
        for (double dy = -R; dy <= R + 1e-9; dy += H) {
            if (dx * dx + dy * dy > R * R) continue;
            const auto z = space.floorHeight(p + glm::dvec3(dx, dy, 0));
            if (!z || std::abs(*z - p.z) > 0.01) continue;
            sx += dx, sy += dy, sxx += dx * dx, syy += dy * dy, sxy += dx * dy, ++cnt;
        }
    if (cnt < 20) return std::nullopt;
    const double mx = sx / cnt, my = sy / cnt;
    const double cxx = sxx / cnt - mx * mx, cyy = syy / cnt - my * my, cxy = sxy / cnt - mx * my;
    const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy, disc = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
    const double l1 = 0.5 * tr + disc, l2 = 0.5 * tr - disc;
    if (!(l2 > 0) || l1 < 6 * l2) return std::nullopt; // the long side at least 2.5× the short one
    // The major axis's angle; the flight runs along the minor one.
    const double major = 0.5 * std::atan2(2 * cxy, cxx - cyy);
    return major + 0.5 * 3.14159265358979323846;
}

std::vector<StairLine> stairLines(const std::vector<glm::dvec3>& band, const std::vector<double>& floorZ,
                                  const std::vector<double>& s, const FreeSpace& space) {
    const size_t n = band.size();
    std::vector<StairLine> runs;
    if (n < 5) return runs;
    std::vector<char> steep(n, 0);
    for (size_t i = 0, j0 = 0, j1 = 0; i < n; ++i) {
        while (s[j0] < s[i] - 0.4) ++j0;
        while (j1 + 1 < n && s[j1 + 1] <= s[i] + 0.4) ++j1;
        const double ds = s[j1] - s[j0];
        steep[i] = ds > 0.3 && std::abs(floorZ[j1] - floorZ[j0]) > STAIR_SLOPE * ds;
    }
    for (size_t i = 0; i < n;) {
        if (!steep[i]) {
            ++i;
            continue;
        }
        StairLine r;
        r.i0 = i;
        while (i < n && steep[i]) {
            glm::dvec3 p = band[i];
            p.z = floorZ[i];
            if (const auto phi = treadAxis(p, space)) {
                r.doubled += glm::dvec2(std::cos(2 * *phi), std::sin(2 * *phi));
                ++r.treads;
            }
            r.i1 = i++;
        }
        runs.push_back(r);
    }
    // Coherent: the doubled angles' mean resultant ≥ cos 20°, the treads' axes within about ±10°.
    auto coherent = [](const StairLine& r) { return r.treads >= 2 && glm::length(r.doubled) >= 0.94 * r.treads; };
    std::vector<StairLine> merged;
    for (const auto& r : runs) {
        if (!coherent(r)) continue;
        if (!merged.empty()) {
            StairLine& m = merged.back();
            const double c = glm::dot(glm::normalize(m.doubled), glm::normalize(r.doubled)); // cos of twice the angle
            if (s[r.i0] - s[m.i1] < 2.5 && c > std::cos(2 * 10.0 * 3.14159265358979323846 / 180.0)) {
                m.i1 = r.i1, m.doubled += r.doubled, m.treads += r.treads;
                continue;
            }
        }
        merged.push_back(r);
    }
    for (auto& m : merged) {
        m.c0 = m.i0, m.c1 = m.i1;
        const double phi = 0.5 * std::atan2(m.doubled.y, m.doubled.x);
        m.dir = glm::dvec2(std::cos(phi), std::sin(phi));
        const glm::dvec2 way(band[m.i1].x - band[m.i0].x, band[m.i1].y - band[m.i0].y);
        if (glm::dot(way, m.dir) < 0) m.dir = -m.dir;
        const double a = s[m.i0] - 0.6, b = s[m.i1] + 0.6;
        while (m.i0 > 1 && s[m.i0 - 1] >= a) --m.i0;
        while (m.i1 + 2 < n && s[m.i1 + 1] <= b) ++m.i1;
    }
    // Extended stretches that now overlap give up the shared points to neither: the earlier one ends before.
    for (size_t k = 1; k < merged.size(); ++k)
        if (merged[k].i0 <= merged[k - 1].i1) merged[k - 1].i1 = std::max(merged[k - 1].c1, merged[k].i0 - 1);
    return merged;
}

// The targets of one stair line: every steep point on it, at the nearest lateral place where all of them keep the
// clearance the band promises, and the floor points before and after it as far out as they keep it too. False where
// no lateral place within 1.5 m does; `from`, `to` are the points put on the line.
bool straightenFlight(const StairLine& line, const std::vector<double>& bandS, const std::vector<double>& floorClear,
                      double required, const FreeSpace& space, std::vector<glm::dvec3>& target, size_t& from,
                      size_t& to) {
    if (line.c1 < line.c0 + 2) return false;
    const glm::dvec2 d = line.dir, nrm(-d.y, d.x);
    glm::dvec2 mean(0.0);
    for (size_t i = line.c0; i <= line.c1; ++i) mean += glm::dvec2(target[i].x, target[i].y);
    mean /= double(line.c1 - line.c0 + 1);
    // A steep point keeps its place along the line; a floor point before or after the flight is as far from the
    // flight's end along the line as it is along the band, so the walker leaves the line (turns) only that far past
    // the first or last riser, even where the band itself turns at the nosing.
    const double along0 = glm::dot(glm::dvec2(target[line.c0].x, target[line.c0].y) - mean, d);
    const double along1 = glm::dot(glm::dvec2(target[line.c1].x, target[line.c1].y) - mean, d);
    auto onLine = [&](size_t i, double offset) {
        double along = glm::dot(glm::dvec2(target[i].x, target[i].y) - mean, d);
        if (i < line.c0) along = along0 - (bandS[line.c0] - bandS[i]);
        if (i > line.c1) along = along1 + (bandS[i] - bandS[line.c1]);
        const glm::dvec2 x = mean + d * along + nrm * offset;
        return glm::dvec3(x.x, x.y, target[i].z);
    };
    auto keeps = [&](size_t i, double offset) {
        const double c = space.clearance(onLine(i, offset));
        return c > 0 && c + 1e-9 >= std::min(required, floorClear[i]);
    };
    for (int k = 0; k <= 60; ++k) {
        const double offset = 0.05 * double((k + 1) / 2) * (k % 2 ? 1.0 : -1.0); // nearest first
        bool all = true;
        for (size_t i = line.c0; i <= line.c1 && all; ++i) all = keeps(i, offset);
        if (!all) continue;
        from = line.c0, to = line.c1;
        while (from > line.i0 && keeps(from - 1, offset)) --from;
        while (to < line.i1 && keeps(to + 1, offset)) ++to;
        for (size_t i = from; i <= to; ++i) target[i] = onLine(i, offset);
        return true;
    }
    return false;
}

// 1. Targets: band points closer to a wall than `required` climb the clearance gradient (a few steps each). Each
// point may not end closer to a wall than the path itself took it (or than `required`): floorClear.
void pushTargets(const TrajectoryConfig& cfg, const std::vector<glm::dvec3>& band, const FreeSpace& space,
                 double required, std::vector<glm::dvec3>& target, std::vector<double>& floorClear) {
    const size_t n = band.size();
    target = band;
    floorClear.assign(n, 0.0);
    for (size_t i = 0; i < n; ++i) {
        glm::dvec3 g;
        double c = space.clearanceAscent(target[i], g);
        floorClear[i] = std::min(required, c);
        if (i == 0 || i + 1 == n) continue; // the ends stay where the walker starts and stops
        for (int step = 0; step < cfg.pushSteps && c < required; ++step) {
            if (g == glm::dvec3(0)) break;
            const glm::dvec3 cand = target[i] + g * std::min(cfg.bandSpacing, required - c);
            glm::dvec3 gc;
            const double cc = space.clearanceAscent(cand, gc);
            if (cc <= c) break;
            target[i] = {cand.x, cand.y, target[i].z};
            c = cc;
            g = gc;
        }
        floorClear[i] = std::max(floorClear[i], std::min(required, c));
    }
}

// 1b. Flights of stairs: their band points' targets on a straight line up the flight's axis; which points are.
std::vector<char> flightTargets(const std::vector<glm::dvec3>& band, const std::vector<double>& floorClear,
                                double required, const FreeSpace& space, std::vector<glm::dvec3>& target) {
    const size_t n = band.size();
    std::vector<double> bandS(n, 0.0), bandFloor(n);
    for (size_t i = 0; i < n; ++i) {
        if (i) bandS[i] = bandS[i - 1] + horizontal(band[i], band[i - 1]);
        const auto fh = space.floorHeight(band[i]);
        bandFloor[i] = fh ? *fh : band[i].z;
    }
    std::vector<char> onFlight(n, 0);
    for (const auto& line : stairLines(band, bandFloor, bandS, space))
        if (size_t from = 0, to = 0; straightenFlight(line, bandS, floorClear, required, space, target, from, to))
            for (size_t i = from; i <= to; ++i) onFlight[i] = 1;
    return onFlight;
}

} // namespace

Result<Trajectory> optimiseTrajectory(Context& ctx, const TrajectoryConfig& cfg,
                                      const std::vector<glm::dvec3>& waypoints, const FreeSpace& space) {
    if (waypoints.size() < 2) return Error::badInput("trajectory: needs at least two waypoints");
    for (const auto& p : waypoints)
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            return Error::badInput("trajectory: waypoint is not finite");
    if (!(cfg.spacing >= 0.01 && cfg.spacing <= 1)) return Error::badInput("trajectory: spacing outside [0.01, 1] m");
    if (!(cfg.smoothingLength >= 0.05 && cfg.smoothingLength <= 20))
        return Error::badInput("trajectory: smoothing length outside [0.05, 20] m");
    if (!(cfg.pelvisHeight > 0 && cfg.pelvisHeight <= 2))
        return Error::badInput("trajectory: pelvis height outside (0, 2] m");

    const double required = cfg.bodyHalfWidth + cfg.margin;
    if (!(cfg.bandSpacing >= cfg.spacing && cfg.bandSpacing <= 1))
        return Error::badInput("trajectory: band spacing outside [spacing, 1] m");
    std::vector<glm::dvec3> band = resample(waypoints, cfg.bandSpacing);
    const size_t n = band.size();

    // 1. Targets off the walls, each with the clearance it promises.
    std::vector<glm::dvec3> target;
    std::vector<double> floorClear;
    pushTargets(cfg, band, space, required, target, floorClear);
    if (ctx.isCancelled()) return Error::cancelled("trajectory: cancelled");

    // 1b. Flights of stairs: their band points on a straight line up the flight's axis, held there firmly.
    const std::vector<char> onFlight = flightTargets(band, floorClear, required, space, target);

    // 2. Smoothing: x = argmin Σ w_i |x_i − t_i|² + Σ |x_{i−1} − 2x_i + x_{i+1}|², a symmetric pentadiagonal system
    //    solved exactly (banded Cholesky, O(n), one factor for x and y). w = (bandSpacing / smoothingLength)^4 gives
    //    a smoothing length of about smoothingLength; the ends are pinned. 3. A point that would break its promised
    //    clearance is pinned to its target (w × 1e4) and the system solved again, until none does.
    const double baseWeight = std::pow(cfg.bandSpacing / cfg.smoothingLength, 4.0);
    std::vector<double> w(n, baseWeight);
    for (size_t i = 0; i < n; ++i)
        if (onFlight[i]) w[i] = 10.0;
    w[0] = w[n - 1] = 1e6;
    // The matrix diagonals: DᵀD of second differences (1, −2, 1) plus diag(w).
    std::vector<double> d0(n, 0.0), d1(n, 0.0), d2(n, 0.0);
    for (size_t r = 0; r + 2 < n; ++r) {
        d0[r] += 1;
        d0[r + 1] += 4;
        d0[r + 2] += 1;
        d1[r] += -2;
        d1[r + 1] += -2;
        d2[r] += 1;
    }
    std::vector<double> a0(n), rhsX(n), rhsY(n), solX(n), solY(n);
    PentadiagonalCholesky chol;
    for (int pass = 0; pass < 8; ++pass) {
        if (n < 3) break;
        for (size_t i = 0; i < n; ++i) {
            a0[i] = d0[i] + w[i];
            rhsX[i] = w[i] * target[i].x;
            rhsY[i] = w[i] * target[i].y;
        }
        chol.factor(a0, d1, d2);
        chol.solve(rhsX, solX);
        chol.solve(rhsY, solY);
        bool pinned = false;
        for (size_t i = 1; i + 1 < n; ++i) {
            const glm::dvec3 cand(solX[i], solY[i], target[i].z);
            const double c = space.clearance(cand);
            if (c + 1e-9 < floorClear[i] || c <= 0) {
                if (w[i] < 1e3) {
                    w[i] = std::max(w[i] * 1e4, 1.0);
                    pinned = true;
                }
                band[i] = target[i];
            } else {
                band[i] = cand;
            }
        }
        if (!pinned) break;
    }
    if (n < 3) band = target;

    // C2 interpolation in arc length, resampled uniformly.
    std::vector<double> s(n, 0), xs(n), ys(n), zs(n);
    for (size_t i = 0; i < n; ++i) {
        if (i) s[i] = s[i - 1] + std::max(1e-6, horizontal(band[i], band[i - 1]));
        xs[i] = band[i].x;
        ys[i] = band[i].y;
        zs[i] = band[i].z;
    }
    CubicSpline1D sx(s, xs), sy(s, ys);
    const double total = s.back();
    const size_t m = std::max<size_t>(2, static_cast<size_t>(std::ceil(total / cfg.spacing)) + 1);
    Trajectory out;
    out.length = 0;
    out.minClearance = 1e30;
    out.points.reserve(m);
    out.floor.reserve(m);
    out.clearance.reserve(m);
    out.promised.reserve(m);
    out.curvature.reserve(m);
    std::vector<double> floorZ(m);
    size_t segX = 0, segY = 0, near = 0;
    for (size_t k = 0; k < m; ++k) {
        const double t = total * static_cast<double>(k) / static_cast<double>(m - 1);
        const CubicSpline1D::Sample ex = sx.sample(t, segX), ey = sy.sample(t, segY);
        glm::dvec3 p(ex.value, ey.value, 0);
        // Floor height: nearest band point's layer (the first knot at or after t), then the surface under the point.
        while (near < n && s[near] < t) ++near;
        const size_t at = std::min(near, n - 1);
        p.z = zs[at];
        auto fh = space.floorHeight(p);
        if (fh) p.z = *fh;
        floorZ[k] = p.z;
        out.floor.push_back(p);
        const double c = space.clearance(p);
        out.clearance.push_back(c);
        // The band points keep their clearance; between them the spline may cut a corner by a little, so the promise
        // at a sample is also no more than the free space the graph proves there.
        out.promised.push_back(std::min({required, floorClear[at], c}));
        out.minClearance = std::min(out.minClearance, c);
        const double speed = std::sqrt(ex.first * ex.first + ey.first * ey.first);
        out.curvature.push_back(speed > 1e-9 ? (ex.first * ey.second - ey.first * ex.second) / (speed * speed * speed)
                                             : 0.0);
        if (k) out.length += horizontal(p, out.floor[k - 1]);
    }
    // The pelvis follows the floor with a short moving average, so it rises steadily over stair nosings.
    const int half = std::max(1, static_cast<int>(std::lround(0.3 / cfg.spacing)));
    for (size_t k = 0; k < m; ++k) {
        double sum = 0;
        int cnt = 0;
        for (int j = -half; j <= half; ++j) {
            const long idx = static_cast<long>(k) + j;
            if (idx < 0 || idx >= static_cast<long>(m)) continue;
            sum += floorZ[static_cast<size_t>(idx)];
            ++cnt;
        }
        glm::dvec3 p = out.floor[k];
        p.z = sum / cnt + cfg.pelvisHeight;
        out.points.push_back(p);
    }
    return out;
}

} // namespace host
