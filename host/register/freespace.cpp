// The free-space check of the registration (register.h checkFreeSpace): a scan posed where another station saw
// through it is wrong, however well its walls fit. Each station with a known scanner position is a range image (the
// nearest and farthest range per direction of all its returns: its samples and its voxels with no normal); another
// scan's sample that lies nearer to that scanner than every return around its direction, by more than the margin, lies
// in space the station saw empty. A room laid on the one 2 m beside it, a floor laid a storey off, a closed room laid
// across a corridor: their walls stand where the other stations looked through.
#include "register/register.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace host {

namespace {

/// One station's returns by direction from its scanner: per bin of azimuth and elevation, the nearest and farthest
/// range of its samples and of `more` (its voxels with no normal: a wall seen at a grazing angle is too sparse for one,
/// and without them the station "saw through" it), widened to the bin's eight neighbours (a point between two bins,
/// or a wall seen at a grazing angle, is judged by the nearest return around it).
class RangeImage {
  public:
    RangeImage(const std::vector<glm::dvec3>& pts, const std::vector<glm::dvec3>& more, const glm::dvec3& eye,
               double binDeg)
        : m_eye(eye), m_bin(binDeg * M_PI / 180), m_cols(int(std::ceil(2 * M_PI / m_bin))),
          m_rows(int(std::ceil(M_PI / m_bin))) {
        const size_t cells = size_t(m_cols) * size_t(m_rows);
        std::vector<float> lo(cells, std::numeric_limits<float>::infinity()), hi(cells, -1.0f);
        for (const auto* list : {&pts, &more})
            for (const auto& p : *list) {
                double d = 0;
                const size_t c = cell(p, d);
                lo[c] = std::min(lo[c], float(d)), hi[c] = std::max(hi[c], float(d));
            }
        m_near.assign(cells, std::numeric_limits<float>::infinity());
        m_far.assign(cells, -1.0f);
        for (int r = 0; r < m_rows; ++r)
            for (int c = 0; c < m_cols; ++c) {
                const size_t at = size_t(r) * size_t(m_cols) + size_t(c);
                if (hi[at] < 0) continue; // no return in this direction: unknown, never free
                for (int dr = -1; dr <= 1; ++dr)
                    for (int dc = -1; dc <= 1; ++dc) {
                        const int rr = std::clamp(r + dr, 0, m_rows - 1), cc = (c + dc + m_cols) % m_cols;
                        const size_t k = size_t(rr) * size_t(m_cols) + size_t(cc);
                        m_near[at] = std::min(m_near[at], lo[k]);
                        m_far[at] = std::max(m_far[at], hi[k]);
                    }
            }
    }
    /// -1: `p` lies in the free space before the station's returns (by more than `margin`); +1: on them (within the
    /// margin of their ranges); 0: behind them, or in a direction the station has no return.
    int judge(const glm::dvec3& p, double margin) const {
        double d = 0;
        const size_t c = cell(p, d);
        if (m_far[c] < 0) return 0;
        if (d < double(m_near[c]) - margin) return -1;
        return d <= double(m_far[c]) + margin ? 1 : 0;
    }

  private:
    size_t cell(const glm::dvec3& p, double& d) const {
        const glm::dvec3 v = p - m_eye;
        d = glm::length(v);
        const double az = std::atan2(v.y, v.x) + M_PI, el = std::acos(std::clamp(v.z / std::max(d, 1e-12), -1.0, 1.0));
        const int c = std::clamp(int(az / m_bin), 0, m_cols - 1), r = std::clamp(int(el / m_bin), 0, m_rows - 1);
        return size_t(r) * size_t(m_cols) + size_t(c);
    }
    glm::dvec3 m_eye;
    double m_bin;
    int m_cols, m_rows;
    std::vector<float> m_near, m_far;
};

} // namespace

std::vector<FreeSpaceVerdict> checkFreeSpace(const FreeSpaceConfig& cfg, const std::vector<FreeSpaceScan>& scans) {
    const size_t n = scans.size();
    std::vector<FreeSpaceVerdict> out(n);
    std::vector<std::unique_ptr<RangeImage>> view(n);
    tbb::parallel_for(size_t(0), n, [&](size_t j) {
        if (scans[j].active && scans[j].hasScanner)
            view[j] = std::make_unique<RangeImage>(scans[j].points, scans[j].returns, scans[j].scanner, cfg.binDeg);
    });
    // seen[i][j]: scan i's samples that station j saw through, and those on j's returns.
    std::vector<std::vector<size_t>> through(n, std::vector<size_t>(n, 0)), on(n, std::vector<size_t>(n, 0));
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
        if (!scans[i].active) return;
        for (size_t j = 0; j < n; ++j) {
            if (j == i || !view[j]) continue;
            for (const auto& p : scans[i].points) {
                const int v = view[j]->judge(p, cfg.margin);
                through[i][j] += v<0, on[i][j] += v> 0;
            }
        }
    });
    // Each scan's conflict with the others still trusted: its samples they saw through and theirs it saw through,
    // over those and the samples that agree. A wrong scan also puts its right neighbours in conflict (with it), so the
    // worst is refused first and the others judged again without it.
    std::vector<bool> trusted(n);
    for (size_t i = 0; i < n; ++i) trusted[i] = scans[i].active;
    auto judge = [&](size_t i) {
        FreeSpaceVerdict v;
        size_t most = 0;
        for (size_t j = 0; j < n; ++j) {
            if (j == i || !trusted[j]) continue;
            const size_t bad = through[i][j] + through[j][i];
            v.conflicts += bad, v.agreeing += on[i][j] + on[j][i];
            if (bad > most) most = bad, v.worstOther = int(j);
        }
        const size_t judged = v.conflicts + v.agreeing;
        v.conflict = judged ? double(v.conflicts) / double(judged) : 0.0;
        v.refused = v.conflicts >= cfg.minConflicts && v.conflict > cfg.maxConflict;
        return v;
    };
    std::vector<size_t> refused;
    for (;;) {
        size_t worst = n;
        for (size_t i = 0; i < n; ++i) {
            if (!trusted[i]) continue;
            out[i] = judge(i);
            if (out[i].refused && (worst == n || out[i].conflict > out[worst].conflict)) worst = i;
        }
        if (worst == n) break;
        trusted[worst] = false;
        refused.push_back(worst);
    }
    // A scan refused early may have conflicted only with one refused after it (a right room under a wrong one): each
    // judged again against the scans trusted at the end, the last refused first, and trusted again when it agrees.
    for (bool again = true; again;) {
        again = false;
        for (auto it = refused.rbegin(); it != refused.rend(); ++it) {
            if (trusted[*it]) continue;
            const FreeSpaceVerdict v = judge(*it);
            if (v.refused) continue;
            out[*it] = v;
            trusted[*it] = again = true;
        }
    }
    for (size_t i = 0; i < n; ++i)
        if (scans[i].active && !trusted[i]) out[i] = judge(i), out[i].refused = true;
    return out;
}

} // namespace host
