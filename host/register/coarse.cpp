// Stage "register: coarse": yaw and translation of a levelled scan onto the levelled map from their own structure.
//   1. Yaw: the histograms of the wall normals' directions (modulo 180°: a wall's two sides are one direction) are
//      correlated circularly; every clear peak is a yaw hypothesis, and so is its turn by 180°.
//   2. x, y per yaw: the walls in plan, as occupancy images, are cross-correlated by FFT; the map's image is dilated by
//      one cell so that a wall a little off still meets. The best shifts are hypotheses.
//   3. z per hypothesis: the height differences of floor and ceiling samples paired where the plans overlap.
// The hypotheses go to the ICP, which decides among them by overlap: a rectangular room's four turns score alike here.
#include "register/register.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <unordered_map>

namespace host {

namespace {

constexpr double DEG = M_PI / 180.0;
constexpr int SHIFTS_PER_YAW = 2;         ///< best distinct shifts kept per yaw hypothesis
constexpr int SHIFT_SEPARATION = 4;       ///< cells between two kept shifts of one yaw
constexpr double HEIGHT_CELL = 0.5;       ///< plan cell (metres) of the height pairs
constexpr double MAX_HEIGHT_REACH = 10.0; ///< metres: the height shifts looked at when maxHeightShift is 0
constexpr size_t MAX_FFT_SIDE = 4096;     ///< cells: a plan of 4096 × cellSize per side at most (410 m at 0.1 m)

using cfloat = std::complex<float>;

glm::dmat3 yawRotation(double yaw) {
    return glm::dmat3(std::cos(yaw), std::sin(yaw), 0, -std::sin(yaw), std::cos(yaw), 0, 0, 0, 1);
}

/// In-place radix-2 FFT of n = 2^k values with the given stride; inverse without the 1/n.
void fft(cfloat* a, size_t n, size_t stride, bool inverse) {
    for (size_t i = 1, j = 0; i < n; ++i) {
        size_t bit = n >> 1;
        for (; j & bit; bit >>= 1) j ^= bit;
        j ^= bit;
        if (i < j) std::swap(a[i * stride], a[j * stride]);
    }
    for (size_t len = 2; len <= n; len <<= 1) {
        const double ang = 2 * M_PI / double(len) * (inverse ? 1 : -1);
        const cfloat wl(float(std::cos(ang)), float(std::sin(ang)));
        for (size_t i = 0; i < n; i += len) {
            // The twiddle recomputed in double every 64 steps keeps float's drift below 1e-6.
            cfloat w(1.f, 0.f);
            for (size_t k = 0; k < len / 2; ++k) {
                if ((k & 63) == 0) {
                    const double a2 = ang * double(k);
                    w = cfloat(float(std::cos(a2)), float(std::sin(a2)));
                }
                cfloat& x = a[(i + k) * stride];
                cfloat& y = a[(i + k + len / 2) * stride];
                const cfloat t = y * w;
                y = x - t;
                x += t;
                w *= wl;
            }
        }
    }
}

void fft2(std::vector<cfloat>& img, size_t nx, size_t ny, bool inverse) {
    for (size_t y = 0; y < ny; ++y) fft(img.data() + y * nx, nx, 1, inverse);
    for (size_t x = 0; x < nx; ++x) fft(img.data() + x, ny, nx, inverse);
}

size_t pow2AtLeast(size_t n) {
    size_t p = 1;
    while (p < n) p <<= 1;
    return p;
}

/// Wall directions modulo 180°, smoothed over three bins.
std::vector<double> directionHistogram(const std::vector<glm::vec3>& normals, double maxNz, int bins) {
    std::vector<double> h(size_t(bins), 0.0);
    for (const auto& n : normals) {
        if (std::fabs(double(n.z)) >= maxNz) continue;
        double a = std::atan2(double(n.y), double(n.x));
        if (a < 0) a += M_PI;
        if (a >= M_PI) a -= M_PI;
        h[size_t(std::min(bins - 1, int(a / M_PI * bins)))] += 1;
    }
    std::vector<double> s(h.size());
    for (int b = 0; b < bins; ++b)
        s[size_t(b)] = 0.5 * h[size_t(b)] + 0.25 * (h[size_t((b + 1) % bins)] + h[size_t((b + bins - 1) % bins)]);
    return s;
}

/// The vertex offset (−0.5, 0.5) of the parabola through three values around a peak.
double parabolaPeak(double l, double c, double r) {
    const double d = l - 2 * c + r;
    return d < 0 ? std::clamp(0.5 * (l - r) / d, -0.5, 0.5) : 0.0;
}

struct Plan {
    glm::ivec2 lo{0}, hi{-1}; ///< occupied cell range (inclusive)
    std::vector<glm::ivec2> cells;
};

Plan planCells(const std::vector<glm::dvec3>& pts, const std::vector<glm::vec3>& normals, double maxNz, double cell,
               const glm::dmat3& rot, const glm::dvec3& move) {
    Plan p;
    p.lo = glm::ivec2(std::numeric_limits<int>::max());
    p.hi = glm::ivec2(std::numeric_limits<int>::min());
    for (size_t i = 0; i < pts.size(); ++i) {
        if (std::fabs(double(normals[i].z)) >= maxNz) continue;
        const glm::dvec3 q = rot * pts[i] + move;
        const glm::ivec2 c(int(std::floor(q.x / cell)), int(std::floor(q.y / cell)));
        p.cells.push_back(c);
        p.lo = glm::min(p.lo, c);
        p.hi = glm::max(p.hi, c);
    }
    std::sort(p.cells.begin(), p.cells.end(),
              [](glm::ivec2 a, glm::ivec2 b) { return a.x != b.x ? a.x < b.x : a.y < b.y; });
    p.cells.erase(std::unique(p.cells.begin(), p.cells.end()), p.cells.end());
    return p;
}

/// The z shift that best lays the scan's horizontal samples on the map's where they overlap in plan (metres): a
/// histogram of the height differences of the pairs in each plan cell of HEIGHT_CELL, its peak refined; 0 when no
/// cell overlaps. Local pairs, not whole-scan histograms: a floor never meets a ceiling across the building.
double heightShift(const CoarseConfig& cfg, const std::vector<glm::dvec3>& mapPoints,
                   const std::vector<glm::vec3>& mapNormals, const std::vector<glm::dvec3>& scanPoints,
                   const std::vector<glm::vec3>& scanNormals) {
    std::unordered_map<uint64_t, std::vector<double>> cells;
    auto key = [](const glm::dvec3& p) {
        const int64_t x = int64_t(std::floor(p.x / HEIGHT_CELL)), y = int64_t(std::floor(p.y / HEIGHT_CELL));
        return uint64_t(x) << 32 ^ uint64_t(uint32_t(y));
    };
    for (size_t i = 0; i < mapPoints.size(); ++i)
        if (std::fabs(double(mapNormals[i].z)) >= cfg.floorMinNz) cells[key(mapPoints[i])].push_back(mapPoints[i].z);
    const double reach = cfg.maxHeightShift > 0 ? cfg.maxHeightShift : MAX_HEIGHT_REACH;
    const long half = long(std::ceil(reach / cfg.heightBin));
    std::vector<double> hist(size_t(2 * half + 1), 0.0);
    for (size_t i = 0; i < scanPoints.size(); ++i) {
        if (std::fabs(double(scanNormals[i].z)) < cfg.floorMinNz) continue;
        auto it = cells.find(key(scanPoints[i]));
        if (it == cells.end()) continue;
        for (double z : it->second) {
            const long b = std::lround((z - scanPoints[i].z) / cfg.heightBin);
            if (b >= -half && b <= half) hist[size_t(b + half)] += 1;
        }
    }
    const size_t best = size_t(std::max_element(hist.begin(), hist.end()) - hist.begin());
    if (hist[best] <= 0) return 0;
    double off = 0;
    if (best > 0 && best + 1 < hist.size()) off = parabolaPeak(hist[best - 1], hist[best], hist[best + 1]);
    return (double(best) - double(half) + off) * cfg.heightBin;
}

} // namespace

std::vector<CoarseCandidate> coarseAlign(const CoarseConfig& cfg, const std::vector<glm::dvec3>& mapPoints,
                                         const std::vector<glm::vec3>& mapNormals,
                                         const std::vector<glm::dvec3>& scanPoints,
                                         const std::vector<glm::vec3>& scanNormals, const glm::dvec3& pivot) {
    // 1. Yaw hypotheses from the circular correlation of the wall-direction histograms.
    const int bins = std::max(4, int(std::lround(180.0 / cfg.yawBinDeg)));
    const auto hm = directionHistogram(mapNormals, cfg.wallMaxNz, bins);
    const auto hs = directionHistogram(scanNormals, cfg.wallMaxNz, bins);
    std::vector<double> corr(size_t(bins), 0.0);
    for (int d = 0; d < bins; ++d) {
        double s = 0;
        for (int b = 0; b < bins; ++b) s += hm[size_t((b + d) % bins)] * hs[size_t(b)];
        corr[size_t(d)] = s;
    }
    const double top = *std::max_element(corr.begin(), corr.end());
    if (!(top > 0)) return {};
    std::vector<std::pair<double, double>> peaks; // (value, yaw radians in [0, π))
    for (int d = 0; d < bins; ++d) {
        const double l = corr[size_t((d + bins - 1) % bins)], c = corr[size_t(d)], r = corr[size_t((d + 1) % bins)];
        if (c < l || c <= r || c < cfg.yawPeakRatio * top) continue;
        peaks.push_back({c, (d + parabolaPeak(l, c, r)) * M_PI / bins});
    }
    std::sort(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    // Within the yaw window (the placement as given is trusted that far), the strongest peaks and their turns.
    std::vector<double> yaws;
    for (const auto& [value, yaw] : peaks)
        for (double turn : {0.0, M_PI}) {
            const double y = std::remainder(yaw + turn, 2 * M_PI);
            if (int(yaws.size()) < cfg.maxYawCandidates && std::fabs(y) <= cfg.maxYawDeg * DEG) yaws.push_back(y);
        }

    // 2. Per yaw (about the pivot), the plan shifts from the FFT cross-correlation of the wall images (map dilated by
    //    one cell): the best few distinct peaks.
    const Plan map = planCells(mapPoints, mapNormals, cfg.wallMaxNz, cfg.cellSize, glm::dmat3(1.0), glm::dvec3(0.0));
    if (map.cells.empty()) return {};
    std::vector<CoarseCandidate> out;
    for (double yaw : yaws) {
        const glm::dmat3 rot = yawRotation(yaw);
        const glm::dvec3 move = pivot - rot * pivot; // rotation about the pivot = rot, then this
        const Plan scan = planCells(scanPoints, scanNormals, cfg.wallMaxNz, cfg.cellSize, rot, move);
        if (scan.cells.empty()) return {};
        const glm::ivec2 wm = map.hi - map.lo + 3, ws = scan.hi - scan.lo + 1;
        const size_t nx = pow2AtLeast(size_t(wm.x + ws.x)), ny = pow2AtLeast(size_t(wm.y + ws.y));
        if (nx > MAX_FFT_SIDE || ny > MAX_FFT_SIDE) return {};
        std::vector<cfloat> m(nx * ny, 0.f), s(nx * ny, 0.f);
        // The map at index (cell − lo + 1), dilated; the scan at index (cell − lo).
        for (const auto& c : map.cells)
            for (int dx = 0; dx <= 2; ++dx)
                for (int dy = 0; dy <= 2; ++dy) m[size_t(c.y - map.lo.y + dy) * nx + size_t(c.x - map.lo.x + dx)] = 1.f;
        for (const auto& c : scan.cells) s[size_t(c.y - scan.lo.y) * nx + size_t(c.x - scan.lo.x)] = 1.f;
        fft2(m, nx, ny, false);
        fft2(s, nx, ny, false);
        for (size_t i = 0; i < m.size(); ++i) m[i] *= std::conj(s[i]);
        fft2(m, nx, ny, true);
        // corr[u] = Σ_j S[j] M[j + u]: scan cell c lands on map cell c + (u + map.lo − 1 − scan.lo).
        const float norm = 1.f / float(nx * ny);
        auto valueAt = [&](int x, int y) {
            return double(m[size_t((y + int(ny)) % int(ny)) * nx + size_t((x + int(nx)) % int(nx))].real() * norm);
        };
        auto unwrap = [&](glm::ivec2 u) { // the circular index as the signed shift in cells it stands for
            if (u.x > int(nx) - ws.x) u.x -= int(nx);
            if (u.y > int(ny) - ws.y) u.y -= int(ny);
            return u + map.lo - 1 - scan.lo;
        };
        std::vector<glm::ivec2> taken;
        for (int k = 0; k < SHIFTS_PER_YAW; ++k) {
            double value = 0.5;
            glm::ivec2 at(-1);
            for (size_t y = 0; y < ny; ++y)
                for (size_t x = 0; x < nx; ++x) {
                    const double v = double(m[y * nx + x].real() * norm);
                    if (v <= value) continue;
                    const glm::ivec2 u{int(x), int(y)};
                    if (cfg.maxShift > 0 && glm::length(glm::dvec2(unwrap(u)) * cfg.cellSize) > cfg.maxShift) continue;
                    bool near = false;
                    for (const auto& b : taken) {
                        glm::ivec2 d = glm::abs(u - b);
                        d = glm::min(d, glm::ivec2(int(nx), int(ny)) - d);
                        near = near || (d.x <= SHIFT_SEPARATION && d.y <= SHIFT_SEPARATION);
                    }
                    if (!near) value = v, at = u;
                }
            if (at.x < 0) break;
            taken.push_back(at);
            const double ox = parabolaPeak(valueAt(at.x - 1, at.y), value, valueAt(at.x + 1, at.y));
            const double oy = parabolaPeak(valueAt(at.x, at.y - 1), value, valueAt(at.x, at.y + 1));
            const glm::dvec2 cells = glm::dvec2(unwrap(at)) + glm::dvec2(ox, oy);
            CoarseCandidate c;
            c.yawRad = yaw;
            c.rotation = rot;
            c.shift = move + glm::dvec3(cells * cfg.cellSize, 0.0);
            c.score = value / double(scan.cells.size());
            out.push_back(c);
        }
    }
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.score > b.score; });

    // 3. z per hypothesis from the floor and ceiling samples that meet in plan.
    for (auto& c : out) {
        std::vector<glm::dvec3> moved(scanPoints.size());
        for (size_t i = 0; i < scanPoints.size(); ++i) moved[i] = c.rotation * scanPoints[i] + c.shift;
        c.shift.z += heightShift(cfg, mapPoints, mapNormals, moved, scanNormals);
    }
    return out;
}

} // namespace host
