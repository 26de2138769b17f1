// The ground along a walk's trajectory, and the built-in stair gait (see terrain.h).
#include "walk/terrain.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace host::walkdetail {

namespace {

constexpr double DEG = 3.14159265358979323846 / 180.0;
// Metres: the shortest part a riser-free segment splits into at a change of slope. Tuned: a tread is never split and
// the profile's few-centimetre bumps stay inside their segment; at 0.3 m the sparse 1:6 ramp of the ramps preset
// broke into short pieces whose steps read no slope (0.12 m penetration).
constexpr double SLOPE_BREAK_MIN = 1.0;
constexpr double MAX_RAMP_SLOPE = 0.36397; // tan 20°: the walk-surface slope limit
// Metres: the longest gap in the profile between two level treads that is read as the treads of a flight between them
// (fillProfileGaps), and the most treads put back in one riser (restoreHiddenTreads). Chosen: three unseen treads of
// 0.3 m (a steep flight's 0.25 m and a shallow one's 0.35 m alike); a longer gap is no flight's the scan saw.
constexpr double MAX_HIDDEN_RUN = 1.2;
constexpr int MAX_HIDDEN_TREADS = 3;
// Metres: the longest segment between two risers taken for a tread of a flight (a level is longer: a landing).
constexpr double MAX_TREAD = 0.6;

double median5(const std::vector<double>& h, size_t i) {
    std::array<double, 5> w{};
    int n = 0;
    for (long j = long(i) - 2; j <= long(i) + 2; ++j)
        if (j >= 0 && size_t(j) < h.size() && std::isfinite(h[size_t(j)])) w[size_t(n++)] = h[size_t(j)];
    if (n == 0) return std::numeric_limits<double>::quiet_NaN();
    std::sort(w.begin(), w.begin() + n);
    return w[size_t(n / 2)];
}

// Least-squares line z = a + b (s − s0) over samples [i0, i1].
GroundSegment fitSegment(const std::vector<double>& s, const std::vector<double>& h, size_t i0, size_t i1) {
    GroundSegment g;
    g.s0 = s[i0], g.s1 = s[i1];
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double n = double(i1 - i0 + 1);
    for (size_t i = i0; i <= i1; ++i) {
        const double x = s[i] - g.s0;
        sx += x, sy += h[i], sxx += x * x, sxy += x * h[i];
    }
    const double den = n * sxx - sx * sx;
    g.slope = den > 1e-12 && i1 - i0 >= 4 ? (n * sxy - sx * sy) / den : 0.0;
    g.z0 = (sy - g.slope * sx) / n;
    return g;
}

// Key points (% of cycle, degrees) of one joint's curve; the spline runs over [0, 1] with the slope at both ends
// taken across the wrap, so the cycle closes smoothly.
ClampedSpline periodic(std::initializer_list<std::pair<double, double>> pts) {
    double t[ClampedSpline::MAX_KNOTS], y[ClampedSpline::MAX_KNOTS];
    int n = 0;
    for (const auto& [c, v] : pts) t[n] = c / 100.0, y[n] = v * DEG, ++n;
    // Close the cycle: the value at 100 % equals the value at 0 %.
    t[n] = 1.0, y[n] = y[0], ++n;
    const double slope = (y[1] - y[n - 2]) / (t[1] + 1.0 - t[n - 2]);
    return ClampedSpline(t, y, n, slope, slope);
}

// A widened strip's height: the median of the walk points of one surface in it. Widened across the path, the strip
// can reach across a riser: at a turn on a landing, where the path runs along the nosing, it lies along the flight and
// holds the landing and the treads below it. Its points split into height clusters at gaps wider than half a riser,
// and the cluster of the point nearest the path's line gives the height (the surface the path is on), where that
// cluster lies on both sides of the line: a surface under the path reaches out to both sides of it (a tread the scan
// covered only near its ends has points at both), a tread beside a landing lies on one side only. `count` is the
// cluster's size (0 where it is one-sided).
std::optional<double> surfaceInStrip(const WalkPointQuery& ground, const glm::dvec3& p, const glm::dvec3& f,
                                     double halfAlong, double halfAcross, double below, double above, double gap,
                                     int& count) {
    thread_local std::vector<std::pair<float, float>> pts; // (height, signed distance across, + left)
    pts.clear();
    const WalkPointGrid& grid = ground.grid();
    grid.forEachInStrip(p.x, p.y, f.x, f.y, halfAlong, halfAcross, p.z - below, p.z + above, [&](uint32_t k) {
        const glm::vec3& q = grid.point(k);
        pts.emplace_back(q.z, float((double(q.y) - p.y) * f.x - (double(q.x) - p.x) * f.y));
    });
    count = 0;
    if (pts.empty()) return std::nullopt;
    std::sort(pts.begin(), pts.end());
    size_t nearest = 0;
    for (size_t i = 1; i < pts.size(); ++i)
        if (std::abs(pts[i].second) < std::abs(pts[nearest].second)) nearest = i;
    size_t b = nearest, e = nearest + 1;
    while (b > 0 && double(pts[b].first) - double(pts[b - 1].first) <= gap) --b;
    while (e < pts.size() && double(pts[e].first) - double(pts[e - 1].first) <= gap) ++e;
    float lo = 0, hi = 0;
    for (size_t i = b; i < e; ++i) lo = std::min(lo, pts[i].second), hi = std::max(hi, pts[i].second);
    if (lo >= 0 || hi <= 0) return std::nullopt;
    count = int(e - b);
    return double(pts[b + (e - b) / 2].first);
}

// The height of a slope under p: the local walk surface's plane (WalkPointQuery::localSurfaceHeight over a disc of
// `SLOPE_RADIUS`) where it fits a sloped surface there, nullopt elsewhere (a level surface, an edge or a step: the
// plane does not fit a riser and its treads). Where the path crosses a ramp's foot obliquely the widened strips reach
// the level floor beside the ramp, whose points outnumber the ramp's and whose heights run on into the ramp's foot
// without a gap, so their cluster's median reads the floor for the first metre of the ramp.
std::optional<double> slopeUnder(const WalkPointQuery& ground, const glm::dvec3& p, double below, double above) {
    // Tuned: the ramps preset's default density puts the ramp's walk points in lines 0.1-0.25 m apart; at 0.1 and
    // 0.15 m the disc held too few of them along the 1:12 ramp's first metre, at 0.2 m it missed some going down.
    constexpr double SLOPE_RADIUS = 0.25;
    const auto top = ground.surfaceHeight(p, SLOPE_RADIUS, below, above);
    if (!top) return std::nullopt;
    const double z = ground.localSurfaceHeight(p, SLOPE_RADIUS, below, above, *top);
    // localSurfaceHeight returns the highest point itself where no sloped plane fits.
    if (z >= *top - 1e-4) return std::nullopt;
    return z;
}

// The height change across the riser at sample r: lines fitted to the profile 4-12 cm before and after it (clear of
// the face the median filter and the ±3 cm difference smear, and of the risers before and after, samples lo and hi),
// each evaluated at r. A segment's own line spans everything between two risers: a platform and the ramp down from
// it fitted as one line misses the foot of the ramp by centimetres, and a profile that runs down a ramp in the
// plateaus of a sparse scan steps by up to 4.6 cm at once; the two segments' lines there differed by 6 and 27 cm,
// and the walker took the foot of a 1:6 ramp and a stretch of a 1:12 one as stair steps. NaN where a side holds
// fewer than three samples.
double localRiser(const std::vector<double>& s, const std::vector<double>& h, size_t r, size_t lo, size_t hi) {
    auto lineAt = [&](double from, double to) {
        double sx = 0, sy = 0, sxx = 0, sxy = 0;
        int n = 0;
        for (size_t i = lo; i <= hi; ++i) {
            const double x = s[i] - s[r];
            if (x < from || x > to || s[i] < s[lo] + 0.04 || s[i] > s[hi] - 0.04) continue;
            sx += x, sy += h[i], sxx += x * x, sxy += x * h[i], ++n;
        }
        if (n < 3) return std::numeric_limits<double>::quiet_NaN();
        const double den = n * sxx - sx * sx;
        const double b = den > 1e-12 ? (n * sxy - sx * sy) / den : 0.0;
        return (sy - b * sx) / n;
    };
    return lineAt(0.04, 0.12) - lineAt(-0.12, -0.04);
}

// The profile's gaps (NaN heights), filled. A gap up to 0.3 m long between two heights takes the lower one. Next to a
// riser the walk points stop short on the lower side (the normals there see the riser's face) and run to the nosing
// on the upper one, so the riser lands at the upper tread's edge, where it is. A longer gap takes the floor line's own
// height (the graph's floor under the trajectory), except where the cases below know better. `gapRisers` gets the ends
// (arc length) of each gap filled as a step between a level and a flight (placeRisersInGaps places its riser).
void fillProfileGaps(const TerrainConfig& cfg, const Polyline& floorLine, const std::vector<double>& s,
                     std::vector<double>& h, std::vector<std::pair<double, double>>& gapRisers) {
    const size_t n = h.size();
    for (size_t i = 0; i < n;) {
        if (std::isfinite(h[i])) {
            ++i;
            continue;
        }
        size_t j = i;
        while (j < n && !std::isfinite(h[j])) ++j;
        const bool left = i > 0, right = j < n;
        // Two sides within half a riser of each other are one surface the scan left bare (a shadow on a landing),
        // however long the gap: it goes on from one side to the other.
        bool sameSurface = left && right && std::abs(h[j] - h[i - 1]) < 0.5 * cfg.minRiser;
        // So are two sides on one sloping line, a ramp the scan saw in sparse lines (a gap of 0.25 m rises 4 cm on
        // 1:6): the slope over the 10 cm before the gap (already filled) carried across it meets the far side within
        // half a riser, and the slope from the far side to the next height found (5 to 35 cm on) carried back meets
        // the near side. A riser has a level tread on either side, whose slope carries neither side to the other.
        const size_t m = size_t(std::max(1L, std::lround(0.1 / cfg.sampleStep)));
        if (left && right && !sameSurface && i >= m + 1 && std::isfinite(h[i - 1 - m])) {
            size_t b = j + 1;
            while (b < n && (!std::isfinite(h[b]) || s[b] - s[j] < 0.05) && s[b] - s[j] <= 0.35) ++b;
            if (b < n && std::isfinite(h[b]) && s[b] - s[j] <= 0.35) {
                const double before = (h[i - 1] - h[i - 1 - m]) / (s[i - 1] - s[i - 1 - m]);
                const double after = (h[b] - h[j]) / (s[b] - s[j]);
                const double run = s[j] - s[i - 1];
                sameSurface = std::abs(h[i - 1] + before * run - h[j]) < 0.5 * cfg.minRiser &&
                              std::abs(h[j] - after * run - h[i - 1]) < 0.5 * cfg.minRiser;
            }
        }
        // Two level sides a riser or more apart are treads of a flight with the treads between them unseen (a coarse
        // scan keeps one walk point per voxel, and the path's strip misses a tread's few): the lower height runs on
        // to the upper side, as across a short gap, and the riser found there is put back as the flight's risers and
        // treads (restoreHiddenTreads). The floor line over a flight is the graph's, a slope off the treads by up
        // to a tread's height, and the profile took it for sloped treads with risers of 0.4 m and -0.2 m within one
        // ascending flight of office-small at its default density.
        // Each side's slope over its own surface: up to 10 cm from the gap, no further than a jump of half a riser (a
        // coarse scan's treads hold a voxel's few samples, the cell at a nosing another height beside them).
        auto sideSlope = [&](size_t e, long dir) {
            size_t k = e;
            for (long q = long(e) + dir;
                 q >= 0 && size_t(q) < n && std::isfinite(h[size_t(q)]) && std::abs(s[size_t(q)] - s[e]) <= 0.1 &&
                 std::abs(h[size_t(q)] - h[size_t(q - dir)]) < 0.5 * cfg.minRiser;
                 q += dir)
                k = size_t(q);
            return k == e ? 0.0 : (h[k] - h[e]) / (s[k] - s[e]);
        };
        const double level = std::tan(cfg.rampSlopeDeg * DEG);
        // The gap rises as a flight does, steeper than a walkable ramp: one riser across a longer gap is the edge of a
        // level the scan saw only beyond it (the top landing of office-small at its default density, its first walk
        // points 0.6 m past the top nosing along the path), where the floor line knows the level better.
        // (A gap at either end of the profile has one side only: nothing to measure.)
        const double rise = left && right ? std::abs(h[j] - h[i - 1]) : 0.0,
                     gapRun = left && right ? s[j] - s[i - 1] : 0.0;
        const bool levelSides = left && right && !sameSurface && rise >= cfg.minRiser && gapRun <= MAX_HIDDEN_RUN &&
                                rise > MAX_RAMP_SLOPE * gapRun && std::abs(sideSlope(i - 1, -1)) <= level &&
                                std::abs(sideSlope(j, 1)) <= level;
        // One riser across a longer gap between two levels, a flight going on beyond one of them (the lower side
        // goes lower still within a tread's 0.6 m beyond it, or the upper side higher): the edge of a landing or a
        // floor the scan did not see near its nosing (office-small's upper landing at its default density under
        // S15's blind cone, 0.9 m along the path down from it). The floor line there is the graph's, a slope from the
        // level down to the first tread, and the profile that took it read the level sagging into the flight, no
        // riser in it: the top riser stood 0.32 m late, past the first tread, and the level steps over the gap went
        // down the slope 8 cm under the floor. The gap is a step: the upper level to where the floor line crosses
        // the middle height, the lower one beyond; the riser found there is placed by the flight's tread depth
        // (placeRisersInGaps).
        bool flightBeside = false;
        if (left && right && !sameSurface && !levelSides && rise >= cfg.minRiser && gapRun <= MAX_HIDDEN_RUN &&
            std::abs(sideSlope(i - 1, -1)) <= level && std::abs(sideSlope(j, 1)) <= level) {
            const double zLo = std::min(h[i - 1], h[j]), zHi = std::max(h[i - 1], h[j]);
            for (size_t q = j; q < n && s[q] - s[j] <= MAX_TREAD && !flightBeside; ++q)
                if (std::isfinite(h[q]))
                    flightBeside = h[j] == zLo ? h[q] <= zLo - cfg.minRiser : h[q] >= zHi + cfg.minRiser;
            for (long q = long(i) - 1; q >= 0 && s[i - 1] - s[size_t(q)] <= MAX_TREAD && !flightBeside; --q)
                if (std::isfinite(h[size_t(q)]))
                    flightBeside =
                        h[i - 1] == zLo ? h[size_t(q)] <= zLo - cfg.minRiser : h[size_t(q)] >= zHi + cfg.minRiser;
        }
        size_t stepAt = j; // the first sample of the gap at the far side's height
        if (flightBeside) {
            const double mid = 0.5 * (h[i - 1] + h[j]);
            while (stepAt > i && (floorLine.at(s[stepAt - 1]).z - mid) * (h[i - 1] - mid) <= 0.0) --stepAt;
            if (stepAt == i) stepAt = (i + j) / 2; // the floor line already past the middle: the gap's middle
            gapRisers.emplace_back(s[i - 1], s[j]);
        }
        for (size_t k = i; k < j; ++k) {
            if (sameSurface)
                h[k] = h[i - 1] + (h[j] - h[i - 1]) * (s[k] - s[i - 1]) / (s[j] - s[i - 1]);
            else if (left && right && (s[j] - s[i - 1] <= 0.3 + 2 * cfg.sampleStep || levelSides))
                h[k] = std::min(h[i - 1], h[j]);
            else if (flightBeside)
                h[k] = k < stepAt ? h[i - 1] : h[j];
            else
                h[k] = floorLine.at(s[k]).z;
        }
        i = j;
    }
}

// A coarse scan's cell at a nosing holds part of the tread and part of the riser below it, its walk point between the
// two treads' heights (at 14 cm voxels 6.6 cm over the lower tread and 9.4 cm under the upper one): no surface is
// there. A run of the profile (samples within half a riser of the one before) shorter than a voxel whose heights lie
// between those on either side of it, at least a riser from each, is such a cell, and its samples become a gap
// (fillProfileGaps then puts the riser at the upper tread's edge). A tread the scan saw in one column of cells is one
// too; it comes back as a tread the riser twice the flight's hides (restoreHiddenTreads).
void eraseStraddlingCells(const TerrainConfig& cfg, double voxel, const std::vector<double>& s,
                          std::vector<double>& h) {
    const size_t n = h.size();
    std::vector<size_t> erase;
    for (size_t a = 0; a < n;) {
        if (!std::isfinite(h[a])) {
            ++a;
            continue;
        }
        size_t b = a;
        while (b + 1 < n && std::isfinite(h[b + 1]) && std::abs(h[b + 1] - h[b]) < 0.5 * cfg.minRiser) ++b;
        long before = long(a) - 1, after = long(b) + 1;
        while (before >= 0 && !std::isfinite(h[size_t(before)])) --before;
        while (size_t(after) < n && !std::isfinite(h[size_t(after)])) ++after;
        if (s[b] - s[a] < voxel && before >= 0 && size_t(after) < n) {
            const double lo = std::min(h[size_t(before)], h[size_t(after)]);
            const double hi = std::max(h[size_t(before)], h[size_t(after)]);
            bool between = true;
            for (size_t k = a; k <= b; ++k) between = between && h[k] >= lo + cfg.minRiser && h[k] <= hi - cfg.minRiser;
            if (between)
                for (size_t k = a; k <= b; ++k) erase.push_back(k);
        }
        a = b + 1;
    }
    for (size_t k : erase) h[k] = std::numeric_limits<double>::quiet_NaN();
}

// The unit vector along the floor line at arc length s (its chord over ±5 cm, horizontal); +x where it has none.
glm::dvec3 pathDirection(const Polyline& floorLine, double s, double L) {
    const glm::dvec3 a = floorLine.at(std::max(0.0, s - 0.05)), b = floorLine.at(std::min(L, s + 0.05));
    glm::dvec3 f(b.x - a.x, b.y - a.y, 0);
    const double fl = std::hypot(f.x, f.y);
    return fl > 1e-9 ? f / fl : glm::dvec3(1, 0, 0);
}

// The profile's raw height at p (path direction f): the strip's median height. Where the strip holds fewer than
// three points, a slope's plane under p gives the height (slopeUnder); else the strip widens (0.2 m, 0.5 m, then
// 1 m across): a tread the scan covered sparsely, whose walk points may lie only near its ends. NaN where none holds
// three points.
double sampleHeight(const TerrainConfig& cfg, const WalkPointQuery& ground, const glm::dvec3& p, const glm::dvec3& f) {
    std::optional<double> g;
    // The widened strips reach at least half a voxel along the path: the walk points lie one per voxel, so a strip
    // shorter than a voxel misses whole columns of them (at 14 cm voxels one sample in four or more held none, and the
    // profile's gaps ran over whole treads).
    const double along = std::max(cfg.stripAlong, 0.5 * ground.grid().voxelSize());
    for (double across : {cfg.stripAcross, 0.2, 0.5, 1.0}) {
        int count = 0;
        if (across <= cfg.stripAcross)
            g = ground.stripHeight(p, f, cfg.stripAlong, cfg.stripAcross, 0.22, 0.22, &count);
        else if (across == 0.2 && (g = slopeUnder(ground, p, 0.22, 0.22)))
            break;
        else
            g = surfaceInStrip(ground, p, f, along, across, 0.22, 0.22, 0.5 * cfg.minRiser, count);
        if (count >= 3) break;
        g.reset();
    }
    return g ? *g : std::numeric_limits<double>::quiet_NaN();
}

// The filtered, gap-filled profile: arc lengths `s`, heights `h`, and `k`, the samples in 3 cm (the half-width of
// the riser test's difference, and of a riser's face in a fit).
struct Profile {
    const std::vector<double>& s;
    const std::vector<double>& h;
    size_t k;
    size_t size() const { return h.size(); }
    // The segment from sample a to b: a line fitted to its samples clear of the risers' faces (k samples in from an
    // end that is a riser, where the segment is long enough), spanning [s[a], s[b]].
    GroundSegment fitBetween(size_t a, size_t b) const {
        const size_t n = size();
        size_t a2 = a, b2 = b;
        if (b - a > size_t(2 * k + 4)) a2 = a == 0 ? a : a + k, b2 = b + 1 == n ? b : b - k;
        GroundSegment g = fitSegment(s, h, a2, b2);
        g.z0 = g.zAt(s[a]);
        g.s0 = s[a], g.s1 = s[b];
        return g;
    }
};

// Risers: where the height 3 cm ahead differs from the height 3 cm behind by at least 80 % of a riser, at the largest
// such difference within 6 cm (a ramp rises 1 cm over 6 cm at 1:6; a riser all at once). A sharp riser gives a
// plateau of equal differences 6 cm wide; it sits at the plateau's middle. Sample indices, ascending.
std::vector<size_t> findRisers(const TerrainConfig& cfg, const Profile& p) {
    const size_t n = p.size(), k = p.k;
    const int nms = std::max(1, int(std::lround(0.06 / cfg.sampleStep)));
    std::vector<double> J(n, 0.0);
    for (size_t i = k; i + k < n; ++i) J[i] = p.h[i + k] - p.h[i - k];
    std::vector<size_t> risers;
    for (size_t i = 0; i < n; ++i) {
        if (std::abs(J[i]) < 0.8 * cfg.minRiser) continue;
        bool isMax = true;
        for (long j = long(i) - nms; j <= long(i) + nms && isMax; ++j)
            if (j >= 0 && size_t(j) < n && j != long(i))
                isMax = std::abs(J[size_t(j)]) < std::abs(J[i]) ||
                        (std::abs(J[size_t(j)]) == std::abs(J[i]) && j > long(i));
        if (!isMax) continue;
        size_t b = i;
        while (b + 1 < n && std::abs(J[b + 1]) >= 0.98 * std::abs(J[i]) && (J[b + 1] > 0) == (J[i] > 0)) ++b;
        risers.push_back((i + b) / 2);
    }
    return risers;
}

// Drops the first riser whose two sides' fits (the segments between the risers, Profile::fitBetween) differ by less
// than minRiser, or whose profile steps by less than that right beside it (localRiser): its segments are then fitted
// as one. Whether one was dropped (the caller repeats until none is).
bool dropFirstLowRiser(const TerrainConfig& cfg, const Profile& p, std::vector<size_t>& risers) {
    const size_t n = p.size();
    std::vector<GroundSegment> segs;
    size_t prev = 0;
    for (size_t r : risers) segs.push_back(p.fitBetween(prev, r)), prev = r;
    segs.push_back(p.fitBetween(prev, n - 1));
    for (size_t i = 0; i < risers.size(); ++i) {
        const double d = segs[i + 1].z0 - segs[i].zAt(segs[i].s1);
        const double local =
            localRiser(p.s, p.h, risers[i], i == 0 ? 0 : risers[i - 1], i + 1 < risers.size() ? risers[i + 1] : n - 1);
        if (std::abs(d) < cfg.minRiser || std::abs(local) < cfg.minRiser) {
            risers.erase(risers.begin() + long(i));
            return true;
        }
    }
    return false;
}

// The riser-free stretch [a, b] as segments, appended to `split` (riserEnds: false for each). A sloping stretch
// (steeper than rampSlopeDeg) may hold surfaces of different slope: a floor, the ramp from it and the platform at its
// head. It splits where its samples stand furthest (over half a riser, at least SLOPE_BREAK_MIN from its ends) from
// its line, until each part is one line: with the ramp and the floors fitted as one line, the whole walk sloped and
// no step found level ground (Terrain::levelWithin; the walk down the 1:12 ramp then sank 22 mm at the hall's cable).
// A level stretch is not split (office-small's sparse stair walks no longer reached the mezzanine).
void splitAtSlopeChanges(const TerrainConfig& cfg, const Profile& p, size_t a, size_t b,
                         std::vector<GroundSegment>& split, std::vector<bool>& riserEnds) {
    const GroundSegment g = p.fitBetween(a, b);
    size_t worst = a;
    double dev = 0;
    for (size_t i = a; i <= b; ++i)
        if (p.s[i] - p.s[a] >= SLOPE_BREAK_MIN && p.s[b] - p.s[i] >= SLOPE_BREAK_MIN &&
            std::abs(p.h[i] - g.zAt(p.s[i])) > dev)
            dev = std::abs(p.h[i] - g.zAt(p.s[i])), worst = i;
    // Only into walkable slopes (at most 20°, a ramp's limit): a flight whose risers the profile missed is no floor
    // and ramp, and stays one segment.
    bool walkable = dev > 0.5 * cfg.minRiser && std::abs(g.slope) > std::tan(cfg.rampSlopeDeg * DEG);
    if (walkable) {
        const GroundSegment l = p.fitBetween(a, worst), r = p.fitBetween(worst, b);
        walkable = std::abs(l.slope) <= MAX_RAMP_SLOPE && std::abs(r.slope) <= MAX_RAMP_SLOPE;
    }
    if (!walkable) {
        split.push_back(g), riserEnds.push_back(false);
        return;
    }
    splitAtSlopeChanges(cfg, p, a, worst, split, riserEnds);
    splitAtSlopeChanges(cfg, p, worst, b, split, riserEnds);
}

// The segments between the risers (each stretch split at its changes of slope) and the risers' heights into `out`.
void segmentsBetween(const TerrainConfig& cfg, const Profile& p, const std::vector<size_t>& risers, Terrain& out) {
    std::vector<GroundSegment> split;
    std::vector<bool> riserEnds; // the segment ends at a riser (not at a change of slope)
    size_t from = 0;
    for (size_t i = 0; i <= risers.size(); ++i) {
        const size_t to = i < risers.size() ? risers[i] : p.size() - 1;
        splitAtSlopeChanges(cfg, p, from, to, split, riserEnds);
        riserEnds.back() = i < risers.size();
        from = to;
    }
    out.segments = std::move(split);
    out.riserAfter.assign(out.segments.size(), 0.0);
    for (size_t i = 0; i + 1 < out.segments.size(); ++i)
        if (riserEnds[i]) out.riserAfter[i] = out.segments[i + 1].z0 - out.segments[i].zAt(out.segments[i].s1);
}

// A riser about twice the flight's usual one (or three or four times it), between two treads of a flight, hides the
// treads the scan left without walk points (a shadow, or a coarse scan's sparse treads): they are put back on the
// riser's lower side, the riser split evenly between them, one usual tread deep each (or sharing the lower tread's
// run, below), and marked inferred.
void restoreHiddenTreads(Terrain& out) {
    std::vector<double> rs, depths;
    for (size_t i = 0; i + 1 < out.segments.size(); ++i)
        if (out.riserAfter[i] != 0.0) rs.push_back(std::abs(out.riserAfter[i]));
    for (size_t i = 1; i + 1 < out.segments.size(); ++i)
        if (out.riserAfter[i - 1] != 0.0 && out.riserAfter[i] != 0.0 && out.segments[i].length() < MAX_TREAD)
            depths.push_back(out.segments[i].length());
    if (rs.size() < 3 || depths.size() < 2) return;
    std::sort(rs.begin(), rs.end());
    std::sort(depths.begin(), depths.end());
    const double r = rs[rs.size() / 2], d = depths[depths.size() / 2];
    for (size_t i = 0; i + 1 < out.segments.size(); ++i) {
        const double a = std::abs(out.riserAfter[i]);
        const int risers = int(std::lround(a / r));
        if (risers < 2 || risers > MAX_HIDDEN_TREADS + 1 || std::abs(a / r - risers) > 0.4) continue;
        // The missing treads lie on the riser's lower side (the gap before it took the lower height, so the riser
        // found is the upper tread's edge): before it going up, after it going down.
        const bool up = out.riserAfter[i] > 0;
        const int hidden = risers - 1;
        // Where that side is itself a tread (a riser at its other end too), it and the treads it hides share its run
        // evenly: the riser edges found bound them, and the usual depth along a path that crosses the flight
        // obliquely or a first tread seen late left the tread found shorter than a foot (office-small at its default
        // density: 0.17 m of 0.28, the toe then on the next riser).
        const GroundSegment& lower = up ? out.segments[i] : out.segments[i + 1];
        const bool lowerIsTread =
            up ? i > 0 && out.riserAfter[i - 1] != 0.0 : i + 2 < out.segments.size() && out.riserAfter[i + 1] != 0.0;
        const double dd = lowerIsTread ? lower.length() / (hidden + 1) : d;
        const double at = out.segments[i].s1, span = hidden * dd;
        if ((up && at - span <= out.segments[i].s0 + 0.05) || (!up && at + span >= out.segments[i + 1].s1 - 0.05))
            continue;
        const double step = out.riserAfter[i] / risers, zAt = out.segments[i].zAt(at);
        std::vector<GroundSegment> treads(static_cast<size_t>(hidden));
        for (int k = 0; k < hidden; ++k) {
            GroundSegment& g = treads[size_t(k)];
            g.s0 = up ? at - span + k * dd : at + k * dd;
            g.s1 = g.s0 + dd;
            g.z0 = zAt + (k + 1) * step, g.slope = 0, g.inferred = true;
        }
        if (up) {
            out.segments[i].s1 = at - span;
        } else {
            out.segments[i + 1].z0 = out.segments[i + 1].zAt(at + span);
            out.segments[i + 1].s0 = at + span;
        }
        out.segments.insert(out.segments.begin() + long(i) + 1, treads.begin(), treads.end());
        out.riserAfter[i] = step;
        out.riserAfter.insert(out.riserAfter.begin() + long(i) + 1, size_t(hidden), step);
        i += size_t(hidden);
    }
}

// A riser that fillProfileGaps put in a gap between a level and a flight (`gaps`: the gaps' ends, arc length) stands
// where the floor line crossed between the two heights, which is no measure of where it is: the flight's tread next to
// it is as deep as the flight's others (their median along the path), so the riser goes that far from the tread's
// other riser, within the gap (the tread keeps the walk points seen on it). Left where the floor line put it, the first
// tread down from office-small's upper landing read 0.53 m deep, a level, and the top riser 0.23 m early. The profile
// between the riser's two places takes the height of the segment that now holds it.
void placeRisersInGaps(Terrain& out, const std::vector<std::pair<double, double>>& gaps) {
    const size_t n = out.segments.size();
    auto isTread = [&](size_t i) {
        return i > 0 && i + 1 < n && out.riserAfter[i - 1] != 0.0 && out.riserAfter[i] != 0.0 &&
               (out.riserAfter[i - 1] > 0) == (out.riserAfter[i] > 0) && out.segments[i].length() < MAX_TREAD;
    };
    auto inGap = [&](double at) {
        for (const auto& g : gaps)
            if (at >= g.first - 0.03 && at <= g.second + 0.03) return &g;
        return static_cast<const std::pair<double, double>*>(nullptr);
    };
    std::vector<double> depths;
    for (size_t i = 1; i + 1 < n; ++i)
        if (isTread(i) && !out.segments[i].inferred && !inGap(out.segments[i].s0) && !inGap(out.segments[i].s1))
            depths.push_back(out.segments[i].length());
    if (depths.size() < 2) return;
    std::sort(depths.begin(), depths.end());
    const double d = depths[depths.size() / 2];
    for (size_t r = 0; r + 1 < n; ++r) {
        const double at = out.segments[r].s1;
        const auto* g = out.riserAfter[r] != 0.0 ? inGap(at) : nullptr;
        if (!g) continue;
        // The tread beside the riser: the segment after it where a riser of the same sense ends that one (the flight
        // goes on after the gap), else the one before it where one begins it.
        const bool after = r + 2 < n && out.riserAfter[r + 1] != 0.0 &&
                           (out.riserAfter[r + 1] > 0) == (out.riserAfter[r] > 0) &&
                           out.segments[r + 1].length() < MAX_TREAD + d,
                   before = !after && r > 0 && out.riserAfter[r - 1] != 0.0 &&
                            (out.riserAfter[r - 1] > 0) == (out.riserAfter[r] > 0) &&
                            out.segments[r].length() < MAX_TREAD + d;
        if (!after && !before) continue;
        const double to = std::clamp(after ? out.segments[r + 1].s1 - d : out.segments[r].s0 + d, g->first, g->second);
        GroundSegment &a = out.segments[r], &b = out.segments[r + 1];
        const double z1 = b.zAt(to);
        a.s1 = to;
        b.z0 = z1, b.s0 = to;
        for (size_t k = 0; k < out.profile.size(); ++k) {
            const double sk = double(k) * out.profileStep;
            if (sk > std::min(at, to) && sk < std::max(at, to)) out.profile[k] = sk < to ? a.zAt(sk) : b.zAt(sk);
        }
    }
}

} // namespace

double Terrain::heightAt(double s) const {
    if (profile.empty()) return segments.empty() ? 0.0 : segments[size_t(segmentAt(s))].zAt(s);
    const double x = std::clamp(s / profileStep, 0.0, double(profile.size() - 1));
    const size_t i = std::min(profile.size() - 1, size_t(x));
    const size_t j = std::min(profile.size() - 1, i + 1);
    return profile[i] + (x - double(i)) * (profile[j] - profile[i]);
}

bool Terrain::levelWithin(double s0, double s1, double maxSlope) const {
    for (const auto& g : segments)
        if (g.s1 >= s0 && g.s0 <= s1 && std::abs(g.slope) > maxSlope) return false;
    return true;
}

int Terrain::segmentAt(double s) const {
    int lo = 0;
    for (int i = 0; i < int(segments.size()); ++i)
        if (segments[size_t(i)].s0 <= s) lo = i;
    return lo;
}

// The profile's stages: the raw height at each sample, a five-sample median, the gaps filled; the risers in it, less
// those too low to be risers; the segments between them; the treads a shadow hid, put back.
Terrain analyseTerrain(const TerrainConfig& cfg, const Polyline& floorLine, const WalkPointQuery& ground) {
    Terrain out;
    const double L = floorLine.length();
    const size_t n = std::max<size_t>(2, size_t(std::ceil(L / cfg.sampleStep)) + 1);
    std::vector<double> s(n), raw(n), h(n);
    for (size_t i = 0; i < n; ++i) {
        s[i] = L * double(i) / double(n - 1);
        raw[i] = sampleHeight(cfg, ground, floorLine.at(s[i]), pathDirection(floorLine, s[i], L));
    }
    for (size_t i = 0; i < n; ++i) h[i] = median5(raw, i);
    eraseStraddlingCells(cfg, ground.grid().voxelSize(), s, h);
    std::vector<std::pair<double, double>> gapRisers;
    fillProfileGaps(cfg, floorLine, s, h, gapRisers);
    const Profile profile{s, h, size_t(std::max(1, int(std::lround(0.03 / cfg.sampleStep))))};
    std::vector<size_t> risers = findRisers(cfg, profile);
    while (dropFirstLowRiser(cfg, profile, risers)) {
    }
    segmentsBetween(cfg, profile, risers, out);
    out.profile = h;
    out.profileStep = n > 1 ? L / double(n - 1) : cfg.sampleStep;
    restoreHiddenTreads(out);
    placeRisersInGaps(out, gapRisers);
    return out;
}

const StairGaitCurves& builtInStairGait() {
    // Peaks from Camargo et al. (2021) (degrees at % of cycle, phase 0 at foot contact on the new tread):
    // ascent hip 54.5 (89 %) / 0.2 (50 %), knee 85.8 (79 %) / 9.2 (47 %), ankle 13.9 (7 %) / -12.1 (61 %);
    // descent hip 31.2 (64 %) / 3.9 (25 %), knee 87.0 (56 %) / 12.0 (89 %), ankle 25.8 (40 %) / -29.1 (85 %).
    // The other key points are this model's: the ascending stance knee near 60° at contact, the descending foot
    // landing plantarflexed, forefoot first, on an almost straight knee.
    static const StairGaitCurves curves = [] {
        StairGaitCurves c;
        c.up[0] = periodic({{0, 50}, {12, 42}, {30, 20}, {50, 0.2}, {62, 12}, {76, 42}, {89, 54.5}});
        c.up[1] = periodic({{0, 58}, {12, 52}, {30, 24}, {47, 9.2}, {58, 22}, {68, 62}, {79, 85.8}, {90, 70}});
        c.up[2] = periodic({{0, 4}, {7, 13.9}, {25, 10}, {45, 2}, {61, -12.1}, {72, 4}, {85, 9}});
        c.down[0] = periodic({{0, 16}, {12, 8}, {25, 3.9}, {42, 10}, {54, 24}, {64, 31.2}, {78, 26}, {90, 18}});
        c.down[1] = periodic({{0, 14}, {12, 30}, {28, 45}, {44, 72}, {56, 87.0}, {68, 68}, {80, 30}, {89, 12.0}});
        c.down[2] = periodic({{0, -16}, {12, 8}, {25, 18}, {40, 25.8}, {55, 12}, {70, -20}, {85, -29.1}});
        return c;
    }();
    return curves;
}

double stairAngle(bool ascent, StairJoint j, double cycle, double riser) {
    const auto& c = builtInStairGait();
    cycle -= std::floor(cycle);
    const double a = (ascent ? c.up : c.down)[size_t(j)].value(cycle);
    // The hip and knee flex further on higher risers; the ankle's curve is kept.
    if (j == StairJoint::AnkleDorsiflexion) return a;
    const double scale = std::clamp(0.7 + 0.3 * std::abs(riser) / 0.16, 0.6, 1.3);
    return a * scale;
}

} // namespace host::walkdetail
