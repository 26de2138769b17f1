// The layered height field: columns of walk spans with obstacle flags and neighbour links, and the clearance of every
// span by vector propagation of the nearest obstacle point.
#include "navgraph/layer_field.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <sstream>

namespace host::navgraph_detail {
namespace {

// One round of the two raster passes leaves rare errors of a fraction of a cell where the nearest obstacle point
// changes between neighbours; a second round removes most of them at twice the cost.
constexpr int CLEARANCE_ROUNDS = 1;
constexpr uint32_t OUTSIDE = std::numeric_limits<uint32_t>::max();
// Columns more than this would need over ~2 GB of per-column tables: the cell is too small for the building.
constexpr size_t MAX_COLUMNS = size_t(250) * 1000 * 1000;

struct Bounds {
    glm::vec2 lo{std::numeric_limits<float>::max()};
    glm::vec2 hi{std::numeric_limits<float>::lowest()};
    size_t walk = 0, notFinite = 0;
};

/// A walk cluster of one column: consecutive walk points (by height) closer than the merge tolerance.
struct Cluster {
    uint32_t begin, end; // into the column's sorted walk list
};

/// Per-thread scratch of the column pass.
struct ColumnScratch {
    std::vector<uint32_t> walk; // point ids, sorted by z
    std::vector<Cluster> clusters;
};

void clusterColumn(const EnvironmentModel& m, const uint32_t* ids, uint32_t count, float mergeTol, ColumnScratch& s) {
    s.walk.clear();
    s.clusters.clear();
    for (uint32_t i = 0; i < count; ++i)
        if (m.isWalk[ids[i]]) s.walk.push_back(ids[i]);
    if (s.walk.empty()) return;
    std::sort(s.walk.begin(), s.walk.end(), [&](uint32_t a, uint32_t b) { return m.points[a].z < m.points[b].z; });
    uint32_t start = 0;
    for (uint32_t i = 1; i <= s.walk.size(); ++i) {
        if (i == s.walk.size() || m.points[s.walk[i]].z - m.points[s.walk[i - 1]].z > mergeTol) {
            s.clusters.push_back({start, i});
            start = i;
        }
    }
}

/// Radius (m) of the unseen floor under a scanner station that is filled (a blind cone of about 50° at 1.6 m).
constexpr double BLIND_RADIUS = 2.0;
/// Half-width (columns) of the band in which a blind spot looks for its floor on each side.
constexpr int FLOOR_BAND = 2;
/// Widest seam (columns) between spans that step 3c closes.
constexpr int SEAM_WIDTH = 2;
/// Radius (m) around a station within which a blind spot's floor is looked for.
constexpr double FLOOR_RADIUS = BLIND_RADIUS + 0.5;

/// The walk clusters of every column before any fill (step 3a): one per piece of walk surface crossing the column.
struct RawSpans {
    std::vector<uint32_t> start; ///< columns + 1; clusters of column c are [start[c], start[c + 1])
    std::vector<float> z;        ///< mean height (m, local)
    std::vector<glm::vec2> grad; ///< dz/dx, dz/dy from the walk normals
    std::vector<int32_t> surface;
    /// Per direction (+x, -x, +y, -y, then the diagonals (1, 1), (-1, -1), (1, -1), (-1, 1)) and column, how many
    /// steps on the first column holding other surfaces is (at most 255): a hole search jumps over runs of columns
    /// like the last it looked at.
    std::array<std::vector<uint8_t>, 8> run;
};

/// A span filled into a column without walk points at that height, between walk surfaces on opposite sides.
struct Fill {
    float z;
    glm::vec2 grad;
    int32_t surface;
};

/// Around one station, within FLOOR_RADIUS: per column, bit 0 where its floor's height is seen, bit 1 where it is
/// seen within FLOOR_BAND columns along y (the band of a search along x), bit 2 the same along x.
struct StationDisk {
    int x0 = 0, y0 = 0, w = 0, h = 0; ///< the box of columns
    std::vector<uint8_t> bits;
    uint8_t at(int x, int y) const {
        return x < x0 || y < y0 || x >= x0 + w || y >= y0 + h ? 0 : bits[size_t(y - y0) * size_t(w) + size_t(x - x0)];
    }
};

/// What fillColumn needs to know about the grid.
struct FillGrid {
    const RawSpans* raw;
    int nx, ny;
    double cell, cornerX, cornerY;
    float mergeTol, step;
    float barrier;                          ///< smallest floor barrier (m)
    int holeReach;                          ///< holes up to this many cells are filled
    int diagonalReach;                      ///< the same in diagonal steps (√2 cells)
    int blindReach;                         ///< the same under a scanner station
    const std::vector<glm::vec3>* stations; ///< local positions
    const std::vector<float>* stationFloor; ///< height of the floor each station stands on (NaN: none found)
    const std::vector<uint8_t>* nearStation; ///< per column: 1 within BLIND_RADIUS of a station
    const std::vector<StationDisk>* disks;   ///< per station
};

/// The fills of one column along one axis for holes up to `reach` steps, merged into `out`; with levelOnly only
/// between sides on one surface; heights with a surface of the column less than seenDepth below are not looked for.
/// Axes 0 and 1 are x and y, 2 and 3 the diagonals (1, 1) and (1, −1), whose steps are √2 cells long: scan lines at 45° to the grid lie √2 times further apart along x
/// and y than across.
void axisFills(const FillGrid& g, size_t c, int axis, int reach, bool levelOnly, float seenDepth,
               std::vector<Fill>& out) {
    const RawSpans& raw = *g.raw;
    const int x = int(c % size_t(g.nx)), y = int(c / size_t(g.nx));
    const uint32_t ownBegin = raw.start[c], ownEnd = raw.start[c + 1];
    auto present = [&](float z) {
        for (uint32_t i = ownBegin; i < ownEnd; ++i)
            if (std::abs(raw.z[i] - z) <= g.mergeTol) return true;
        return false;
    };
    // A height this column holds, or one it shows a surface less than seenDepth below (which fillColumn would refuse:
    // the floor under a desk top), is no hole here: skipping it keeps the search's eight slots for real ones.
    auto skip = [&](float z) {
        for (uint32_t i = ownBegin; i < ownEnd; ++i) {
            const float dz = z - raw.z[i];
            if (std::abs(dz) <= g.mergeTol || (dz > g.mergeTol && dz < seenDepth)) return true;
        }
        return false;
    };
    struct Hit {
        float z;
        int k;
        int32_t surface;
        float slope; ///< dz per metre along the axis, from the walk normals
    };
    Hit hits[2][8];
    int count[2] = {0, 0};
    const int dx = axis == 1 ? 0 : 1, dy = axis == 0 ? 0 : (axis == 3 ? -1 : 1);
    const bool diagonal = axis >= 2;
    const float stepLength = float(g.cell) * (diagonal ? float(M_SQRT2) : 1.f);
    auto slopeAlong = [&](glm::vec2 grad) {
        return diagonal ? (grad.x * float(dx) + grad.y * float(dy)) * float(M_SQRT1_2) : (axis == 0 ? grad.x : grad.y);
    };
    // On each side, for each height this column lacks, the nearest column holding a surface there (a hole under a
    // landing: the landing's own gaps must not hide the floor further on).
    for (int side = 0; side < 2; ++side) {
        const int sgn = side == 0 ? -1 : 1;
        const std::vector<uint8_t>& run = raw.run[size_t(axis * 2 + (side == 0 ? 1 : 0))];
        for (int k = run[c]; k <= reach && count[side] < 8;) {
            const int xx = x + sgn * k * dx, yy = y + sgn * k * dy;
            if (xx < 0 || yy < 0 || xx >= g.nx || yy >= g.ny) break;
            const size_t cc = size_t(yy) * size_t(g.nx) + size_t(xx);
            const int at = k;
            k += run[cc];
            for (uint32_t i = raw.start[cc]; i < raw.start[cc + 1] && count[side] < 8; ++i) {
                const float z = raw.z[i];
                if (skip(z)) continue;
                bool known = false;
                for (int h = 0; h < count[side]; ++h) known = known || std::abs(hits[side][h].z - z) <= g.mergeTol;
                if (!known)
                    hits[side][count[side]++] = {z, at, raw.surface[i], slopeAlong(raw.grad[i])};
            }
        }
        if (count[side] == 0) return;
    }
    for (int i = 0; i < count[0]; ++i) {
        const Hit& a = hits[0][i];
        for (int j = 0; j < count[1]; ++j) {
            const Hit& b = hits[1][j];
            if (a.k + b.k - 1 > reach || std::abs(a.z - b.z) > g.step) continue;
            // Sides on one surface (the height difference their slope does not explain is under half a floor
            // barrier) are interpolated. Sides a barrier or a riser apart (the shadow behind a threshold; a tread
            // whose walk points stop short of the riser, where the PCA normals tilt) keep their own heights up to
            // the middle: the step stays a step, not a ramp. The rise the sides' slope explains needs both to agree
            // on it (a ramp, not a riser's tilted nosing).
            const float t = float(a.k) / float(a.k + b.k);
            const float slope =
                a.slope * b.slope > 0 ? (std::abs(a.slope) < std::abs(b.slope) ? a.slope : b.slope) : 0.f;
            const float residual = (b.z - a.z) - slope * float(a.k + b.k) * stepLength;
            const bool level = std::abs(residual) < 0.5f * g.barrier;
            if (levelOnly && !level) continue;
            const float z = level ? a.z + t * (b.z - a.z) : (t < 0.5f || (t == 0.5f && a.z < b.z) ? a.z : b.z);
            if (present(z)) continue;
            auto it =
                std::find_if(out.begin(), out.end(), [&](const Fill& f) { return std::abs(f.z - z) <= g.mergeTol; });
            if (it == out.end()) it = out.insert(out.end(), Fill{z, glm::vec2(0.f), a.surface});
            if (level && !diagonal)
                (axis == 0 ? it->grad.x : it->grad.y) = float(double(b.z - a.z) / (double(a.k + b.k) * g.cell));
        }
    }
}

/// Holes in a walk surface up to NavGraphConfig::maxHoleWidth across, along x or y, or (sides on one surface) along a
/// diagonal where x and y give none (gaps between scan lines at grazing angles, the shadow behind a threshold, a
/// cable cover's top the model did not flag walkable): where the nearest columns on both sides that hold a surface
/// this column lacks hold surfaces within a step of each other, the column gets a span between them. Under a scanner
/// station (within BLIND_RADIUS, below the scanner) a column that shows nothing below gets level fills up to
/// 2 BLIND_RADIUS across along x or y, and the floor the station stands on where that floor encloses it: the scanner
/// never sees the floor under itself. No fill goes where the column shows a surface less than a body height below
/// it: the scan saw through there (a stair well beside a landing), so it is an opening. Filled spans enclosed by
/// obstacles are made obstacles afterwards (a wall's hidden core is no hole).
void fillColumn(const FillGrid& g, size_t c, float body, std::vector<Fill>& out, std::vector<Fill>& scratch) {
    out.clear();
    const int x = int(c % size_t(g.nx)), y = int(c / size_t(g.nx));
    const glm::vec2 here(float(g.cornerX + (x + 0.5) * g.cell), float(g.cornerY + (y + 0.5) * g.cell));
    const RawSpans& raw = *g.raw;
    auto seenThrough = [&](float z, float depth) {
        for (uint32_t i = raw.start[c]; i < raw.start[c + 1]; ++i)
            if (raw.z[i] < z - g.mergeTol && raw.z[i] > z - depth) return true;
        return false;
    };
    scratch.clear();
    // (An axis whose first side holds only this column's surfaces within reach has no hole. The diagonals are
    // searched only where x and y found none: most gaps between scan lines are narrow along one of them.)
    for (int axis = 0; axis < 2; ++axis)
        if (raw.run[size_t(axis * 2 + 1)][c] <= g.holeReach) axisFills(g, c, axis, g.holeReach, false, body, scratch);
    if (scratch.empty())
        for (int axis = 2; axis < 4; ++axis)
            if (raw.run[size_t(axis * 2 + 1)][c] <= g.diagonalReach)
                axisFills(g, c, axis, g.diagonalReach, true, body, scratch);
    for (const Fill& fl : scratch)
        if (!seenThrough(fl.z, body)) out.push_back(fl);
    if (!(*g.nearStation)[c]) {
        std::sort(out.begin(), out.end(), [](const Fill& p, const Fill& q) { return p.z < q.z; });
        return;
    }
    // Under a scanner, holes between sides on one surface (level: no riser between them) are filled up to blindReach
    // along x or y (a stair tread beside the landing a scanner stands on lies in its blind cone, between the tread's
    // seen ends along the stair's width), below the scanner and where the column shows no walk surface below at all:
    // an opening the scanners saw through, even storeys down (an atrium beside a gallery), stays open.
    float blindTop = -std::numeric_limits<float>::infinity(); // the highest station within BLIND_RADIUS
    for (size_t k = 0; k < g.stations->size(); ++k) {
        const glm::vec2 d = here - glm::vec2((*g.stations)[k]);
        if (d.x * d.x + d.y * d.y < float(BLIND_RADIUS * BLIND_RADIUS)) blindTop = std::max(blindTop, (*g.stations)[k].z);
    }
    // Only where the column shows nothing below the scanner's reach at all (the rest of the disk is seen) and no
    // ordinary hole fill went (the gaps between scan lines near a scanner).
    const bool unseen = std::none_of(raw.z.begin() + raw.start[c], raw.z.begin() + raw.start[c + 1],
                                     [&](float z) { return z < blindTop - 0.3f; });
    if (std::isfinite(blindTop) && unseen && out.empty() && g.blindReach > g.holeReach) {
        scratch.clear();
        for (int axis = 0; axis < 2; ++axis)
            axisFills(g, c, axis, g.blindReach, true, std::numeric_limits<float>::infinity(), scratch);
        for (const Fill& fl : scratch) {
            if (fl.z > blindTop - 0.3f || seenThrough(fl.z, std::numeric_limits<float>::infinity())) continue;
            if (std::none_of(out.begin(), out.end(), [&](const Fill& f) { return std::abs(f.z - fl.z) <= g.mergeTol; }))
                out.push_back(fl);
        }
    }
    // Under a scanner: its floor's height, wherever a wide hole there is enclosed by that floor along x or y. One
    // height for the whole blind spot, so that the sides' noise (metres apart) makes no steps inside it.
    for (size_t k = 0; k < g.stations->size(); ++k) {
        const float zf = (*g.stationFloor)[k];
        const glm::vec2 d = here - glm::vec2((*g.stations)[k]);
        if (!std::isfinite(zf) || d.x * d.x + d.y * d.y >= float(BLIND_RADIUS * BLIND_RADIUS)) continue;
        if (std::any_of(out.begin(), out.end(), [&](const Fill& f) { return std::abs(f.z - zf) <= g.mergeTol; }))
            continue;
        const StationDisk& disk = (*g.disks)[k];
        if (disk.at(x, y) & 1) continue; // the floor is seen here: nothing to fill (most of the disk)
        // That floor itself on both sides, along x or y, looked for across a band 2 FLOOR_BAND + 1 columns wide (the
        // rings near a scanner's nadir are sparse): not a tread beside a landing the scanner stands on.
        bool enclosed = false;
        for (int axis = 0; axis < 2 && !enclosed; ++axis) {
            const int dx = axis == 0 ? 1 : 0, dy = 1 - dx;
            const uint8_t band = axis == 0 ? 2 : 4;
            int found[2] = {0, 0};
            for (int side = 0; side < 2; ++side) {
                const int sgn = side == 0 ? -1 : 1;
                for (int kk = 1; kk <= g.blindReach && !found[side]; ++kk) {
                    const int xx = x + sgn * kk * dx, yy = y + sgn * kk * dy;
                    if (xx < disk.x0 || yy < disk.y0 || xx >= disk.x0 + disk.w || yy >= disk.y0 + disk.h) break;
                    if (disk.at(xx, yy) & band) found[side] = kk;
                }
                if (!found[side]) break;
            }
            enclosed = found[0] && found[1] && found[0] + found[1] - 1 <= g.blindReach;
        }
        // Not over a surface seen or filled less than a body height below (a tread filled along its width).
        const bool filledBelow = std::any_of(out.begin(), out.end(), [&](const Fill& f) {
            return f.z < zf - g.mergeTol && f.z > zf - body;
        });
        if (enclosed && !filledBelow && !seenThrough(zf, body)) out.push_back({zf, glm::vec2(0.f), -1});
    }
    std::sort(out.begin(), out.end(), [](const Fill& p, const Fill& q) { return p.z < q.z; });
}

} // namespace

Result<LayerField> buildLayerField(Context& ctx, const NavGraphConfig& cfg, double cell, const EnvironmentModel& m) {
    LayerField f;
    f.cell = cell;
    const size_t n = m.size();

    // 1. Extent of the walk points; obstacles outside it cannot touch a walk span.
    Bounds b = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, n), Bounds{},
        [&](const tbb::blocked_range<size_t>& r, Bounds acc) {
            for (size_t i = r.begin(); i < r.end(); ++i) {
                const glm::vec3& p = m.points[i];
                if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
                    ++acc.notFinite;
                    continue;
                }
                if (!m.isWalk[i]) continue;
                ++acc.walk;
                acc.lo = glm::min(acc.lo, glm::vec2(p));
                acc.hi = glm::max(acc.hi, glm::vec2(p));
            }
            return acc;
        },
        [](Bounds a, const Bounds& c) {
            a.lo = glm::min(a.lo, c.lo);
            a.hi = glm::max(a.hi, c.hi);
            a.walk += c.walk;
            a.notFinite += c.notFinite;
            return a;
        });
    if (b.notFinite)
        return Error::badInput("navigation graph: the model has " + std::to_string(b.notFinite) +
                               " points that are not finite");
    if (b.walk == 0)
        return Error::badInput("navigation graph: the model has no walk surfaces (no point is flagged walkable): "
                               "nothing to walk on");
    // Columns are aligned with the voxel grid, with one empty column of margin so every span has a border.
    glm::dvec2 gridCorner = glm::dvec2(m.gridOrigin - m.origin);
    glm::dvec2 lo = gridCorner + glm::floor((glm::dvec2(b.lo) - gridCorner) / cell - 1.0) * cell;
    f.corner = lo;
    double nxD = std::floor((double(b.hi.x) - lo.x) / cell) + 2, nyD = std::floor((double(b.hi.y) - lo.y) / cell) + 2;
    if (nxD * nyD > double(MAX_COLUMNS)) {
        std::ostringstream os;
        os << "the walk surfaces span " << (b.hi.x - b.lo.x) << " m x " << (b.hi.y - b.lo.y)
           << " m, which at a cell of " << cell << " m is " << nxD * nyD << " columns (at most " << MAX_COLUMNS
           << "); use a larger cell size";
        return Error::badInput(os.str());
    }
    if (nxD > 65535 || nyD > 65535) {
        std::ostringstream os;
        os << "the walk surfaces span " << (b.hi.x - b.lo.x) << " m x " << (b.hi.y - b.lo.y)
           << " m, more than 65535 cells of " << cell << " m along an axis; use a larger cell size";
        return Error::badInput(os.str());
    }
    f.nx = int(nxD);
    f.ny = int(nyD);
    for (size_t d = 0; d < 8; ++d) f.offset[d] = int64_t(DX[d]) + int64_t(DY[d]) * f.nx;
    const size_t columns = size_t(f.nx) * size_t(f.ny);
    const float invCell = float(1.0 / cell);
    const float loX = float(lo.x), loY = float(lo.y);
    auto columnOf = [&](const glm::vec3& p) {
        float fx = (p.x - loX) * invCell, fy = (p.y - loY) * invCell;
        if (!(fx >= 0 && fy >= 0 && fx < float(f.nx) && fy < float(f.ny))) return OUTSIDE;
        return uint32_t(fy) * uint32_t(f.nx) + uint32_t(fx);
    };

    // 2. The walk points by column (a counting sort of their ids). Other points are only needed for obstacles (4.).
    std::vector<uint32_t> walkIds;
    walkIds.reserve(n / 4);
    for (size_t i = 0; i < n; ++i)
        if (m.isWalk[i]) walkIds.push_back(uint32_t(i));
    std::vector<uint32_t> colOf(walkIds.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, walkIds.size(), 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) colOf[i] = columnOf(m.points[walkIds[i]]);
    });
    if (ctx.isCancelled()) return Error::cancelled();
    std::vector<uint32_t> pointStart(columns + 1, 0);
    for (uint32_t c : colOf)
        if (c != OUTSIDE) ++pointStart[c + 1];
    for (size_t c = 0; c < columns; ++c) pointStart[c + 1] += pointStart[c];
    std::vector<uint32_t> sorted(pointStart[columns]);
    {
        std::vector<uint32_t> fill(pointStart.begin(), pointStart.end() - 1);
        for (size_t i = 0; i < walkIds.size(); ++i)
            if (colOf[i] != OUTSIDE) sorted[fill[colOf[i]]++] = walkIds[i];
    }
    colOf = {};
    walkIds = {};
    if (ctx.isCancelled()) return Error::cancelled();

    // 3. Walk spans per column: count, then fill. Walk points closer in height than mergeTol are one surface (a floor
    //    cut by a voxel boundary, the two sides of a threshold's edge); a stair riser makes two spans.
    const float mergeTol = float(std::min(std::max(1.5 * m.voxelSize, 0.03), 0.5 * cfg.stepHeight));
    const float step = float(cfg.stepHeight), body = float(cfg.bodyHeight), highStep = float(cfg.highStepMax);
    std::vector<glm::vec3> stations;
    for (const auto& o : m.scannerOrigins) stations.emplace_back(o - m.origin);
    // 3a. The walk clusters of every column: count, then fill.
    RawSpans raw;
    raw.start.assign(columns + 1, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, columns, 4096), [&](const tbb::blocked_range<size_t>& r) {
        ColumnScratch s;
        for (size_t c = r.begin(); c < r.end(); ++c) {
            clusterColumn(m, sorted.data() + pointStart[c], pointStart[c + 1] - pointStart[c], mergeTol, s);
            raw.start[c + 1] = uint32_t(s.clusters.size());
        }
    });
    for (size_t c = 0; c < columns; ++c) raw.start[c + 1] += raw.start[c];
    raw.z.resize(raw.start[columns]);
    raw.grad.resize(raw.start[columns]);
    raw.surface.resize(raw.start[columns]);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, columns, 4096), [&](const tbb::blocked_range<size_t>& r) {
        ColumnScratch s;
        for (size_t c = r.begin(); c < r.end(); ++c) {
            if (raw.start[c + 1] == raw.start[c]) continue;
            clusterColumn(m, sorted.data() + pointStart[c], pointStart[c + 1] - pointStart[c], mergeTol, s);
            for (size_t k = 0; k < s.clusters.size(); ++k) {
                const Cluster& cl = s.clusters[k];
                const uint32_t sp = raw.start[c] + uint32_t(k);
                double zs = 0;
                glm::vec3 nrm(0.f);
                int32_t surf = -1, surfVotes = 0;
                for (uint32_t i = cl.begin; i < cl.end; ++i) {
                    uint32_t p = s.walk[i];
                    zs += double(m.points[p].z);
                    nrm += m.normals[p];
                    // The majority surface: the clusters are a handful of points, so a quadratic vote is cheapest.
                    int32_t sid = m.surfaceId[p], votes = 0;
                    for (uint32_t j = cl.begin; j < cl.end; ++j) votes += m.surfaceId[s.walk[j]] == sid;
                    if (votes > surfVotes) surf = sid, surfVotes = votes;
                }
                raw.z[sp] = float(zs / double(cl.end - cl.begin));
                raw.surface[sp] = surf;
                raw.grad[sp] =
                    nrm.z > 0.2f * glm::length(nrm) ? glm::vec2(-nrm.x / nrm.z, -nrm.y / nrm.z) : glm::vec2(0.f);
            }
        }
    });
    {
        auto same = [&](size_t a, size_t b) {
            if (raw.start[a + 1] - raw.start[a] != raw.start[b + 1] - raw.start[b]) return false;
            for (uint32_t i = raw.start[a]; i < raw.start[a + 1]; ++i) {
                bool found = false;
                for (uint32_t j = raw.start[b]; j < raw.start[b + 1] && !found; ++j)
                    found = std::abs(raw.z[i] - raw.z[j]) <= mergeTol;
                if (!found) return false;
            }
            return true;
        };
        for (auto& v : raw.run) v.assign(columns, 1);
        const size_t nx = size_t(f.nx), ny = size_t(f.ny);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, ny), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t y = r.begin(); y < r.end(); ++y) {
                for (size_t x = nx - 1; x-- > 0;) { // +x
                    const size_t c = y * nx + x;
                    if (same(c, c + 1)) raw.run[0][c] = uint8_t(std::min(255, raw.run[0][c + 1] + 1));
                }
                for (size_t x = 1; x < nx; ++x) { // -x
                    const size_t c = y * nx + x;
                    if (same(c, c - 1)) raw.run[1][c] = uint8_t(std::min(255, raw.run[1][c - 1] + 1));
                }
            }
        });
        for (size_t y = ny - 1; y-- > 0;) // +y
            tbb::parallel_for(tbb::blocked_range<size_t>(0, nx, 4096), [&](const tbb::blocked_range<size_t>& r) {
                for (size_t x = r.begin(); x < r.end(); ++x) {
                    const size_t c = y * nx + x;
                    if (same(c, c + nx)) raw.run[2][c] = uint8_t(std::min(255, raw.run[2][c + nx] + 1));
                }
            });
        for (size_t y = 1; y < ny; ++y) // -y
            tbb::parallel_for(tbb::blocked_range<size_t>(0, nx, 4096), [&](const tbb::blocked_range<size_t>& r) {
                for (size_t x = r.begin(); x < r.end(); ++x) {
                    const size_t c = y * nx + x;
                    if (same(c, c - nx)) raw.run[3][c] = uint8_t(std::min(255, raw.run[3][c - nx] + 1));
                }
            });
        // The diagonals: (1, 1), (−1, −1), (1, −1), (−1, 1), row by row away from the row they look at.
        auto diagonalRuns = [&](int dir, int ddx, int ddy) {
            const int64_t step = int64_t(ddx) + int64_t(ddy) * int64_t(nx);
            auto row = [&](size_t y) {
                for (size_t x = ddx > 0 ? 0 : 1; x < (ddx > 0 ? nx - 1 : nx); ++x) {
                    const size_t c = y * nx + x, n = size_t(int64_t(c) + step);
                    if (same(c, n)) raw.run[size_t(dir)][c] = uint8_t(std::min(255, raw.run[size_t(dir)][n] + 1));
                }
            };
            if (ddy > 0)
                for (size_t y = ny - 1; y-- > 0;) row(y);
            else
                for (size_t y = 1; y < ny; ++y) row(y);
        };
        tbb::parallel_invoke([&] { diagonalRuns(4, 1, 1); }, [&] { diagonalRuns(5, -1, -1); },
                             [&] { diagonalRuns(6, 1, -1); }, [&] { diagonalRuns(7, -1, 1); });
    }
    if (ctx.isCancelled()) return Error::cancelled();

    // 3b. Fills (holes, blind spots), counted per column, then the spans: a column's clusters, then its fills.
    // The floor each station stands on: the commonest height of the walk surfaces within 2.5 m of it, 0.3 to 2.5 m
    // below it (the annulus around the blind spot dominates).
    std::vector<float> stationFloor(stations.size(), std::numeric_limits<float>::quiet_NaN());
    for (size_t k = 0; k < stations.size(); ++k) {
        const glm::vec3 st = stations[k];
        std::vector<float> zs;
        const int r = int(std::ceil(2.5 / cell));
        const int sx = int(std::floor((st.x - f.corner.x) / cell)), sy = int(std::floor((st.y - f.corner.y) / cell));
        for (int yy = std::max(0, sy - r); yy <= std::min(f.ny - 1, sy + r); ++yy)
            for (int xx = std::max(0, sx - r); xx <= std::min(f.nx - 1, sx + r); ++xx) {
                const size_t cc = size_t(yy) * size_t(f.nx) + size_t(xx);
                for (uint32_t i = raw.start[cc]; i < raw.start[cc + 1]; ++i)
                    if (raw.z[i] < st.z - 0.3f && raw.z[i] > st.z - 2.5f) zs.push_back(raw.z[i]);
            }
        if (zs.empty()) continue;
        // The lowest height at least 30 % as common as the commonest (2 cm windows; a few treads or a desk top do not
        // outweigh the floor), then the median of the heights within the merge tolerance of it.
        std::sort(zs.begin(), zs.end());
        std::vector<size_t> window(zs.size());
        size_t bestCount = 0;
        for (size_t i = 0, j = 0; i < zs.size(); ++i) {
            while (zs[i] - zs[j] > 0.02f) ++j;
            window[i] = i - j + 1;
            bestCount = std::max(bestCount, window[i]);
        }
        // The lowest height nearly as common as the commonest: the floor, not a large desk top above it.
        size_t best = 0;
        while (window[best] * 10 < bestCount * 3) ++best;
        const float mode = zs[best];
        std::vector<float> near;
        for (float z : zs)
            if (std::abs(z - mode) <= mergeTol) near.push_back(z);
        stationFloor[k] = near[near.size() / 2];
    }
    std::vector<StationDisk> disks(stations.size());
    for (size_t k = 0; k < stations.size(); ++k) {
        const float zf = stationFloor[k];
        if (!std::isfinite(zf)) continue;
        StationDisk& dk = disks[k];
        const int r = int(std::ceil(FLOOR_RADIUS / cell));
        const int sx = int(std::floor((stations[k].x - f.corner.x) / cell)),
                  sy = int(std::floor((stations[k].y - f.corner.y) / cell));
        dk.x0 = std::max(0, sx - r), dk.y0 = std::max(0, sy - r);
        dk.w = std::min(f.nx - 1, sx + r) - dk.x0 + 1, dk.h = std::min(f.ny - 1, sy + r) - dk.y0 + 1;
        if (dk.w <= 0 || dk.h <= 0) {
            dk.w = dk.h = 0;
            continue;
        }
        dk.bits.assign(size_t(dk.w) * size_t(dk.h), 0);
        for (int yy = 0; yy < dk.h; ++yy)
            for (int xx = 0; xx < dk.w; ++xx) {
                const size_t cc = size_t(dk.y0 + yy) * size_t(f.nx) + size_t(dk.x0 + xx);
                for (uint32_t i = raw.start[cc]; i < raw.start[cc + 1]; ++i)
                    if (std::abs(raw.z[i] - zf) <= mergeTol) dk.bits[size_t(yy) * size_t(dk.w) + size_t(xx)] = 1;
            }
        for (int yy = 0; yy < dk.h; ++yy)
            for (int xx = 0; xx < dk.w; ++xx) {
                uint8_t& b = dk.bits[size_t(yy) * size_t(dk.w) + size_t(xx)];
                for (int w = -FLOOR_BAND; w <= FLOOR_BAND; ++w) {
                    if (yy + w >= 0 && yy + w < dk.h && (dk.bits[size_t(yy + w) * size_t(dk.w) + size_t(xx)] & 1)) b |= 2;
                    if (xx + w >= 0 && xx + w < dk.w && (dk.bits[size_t(yy) * size_t(dk.w) + size_t(xx + w)] & 1)) b |= 4;
                }
            }
    }
    std::vector<uint8_t> nearStation(columns, 0);
    for (const glm::vec3& st : stations) {
        const int r = int(std::ceil(BLIND_RADIUS / cell)) + 1;
        const int sx = int(std::floor((st.x - f.corner.x) / cell)), sy = int(std::floor((st.y - f.corner.y) / cell));
        for (int yy = std::max(0, sy - r); yy <= std::min(f.ny - 1, sy + r); ++yy)
            for (int xx = std::max(0, sx - r); xx <= std::min(f.nx - 1, sx + r); ++xx) {
                const double ex = f.corner.x + (xx + 0.5) * cell - double(st.x),
                             ey = f.corner.y + (yy + 0.5) * cell - double(st.y);
                if (ex * ex + ey * ey < BLIND_RADIUS * BLIND_RADIUS) nearStation[size_t(yy) * size_t(f.nx) + size_t(xx)] = 1;
            }
    }
    FillGrid fg{
        &raw, f.nx, f.ny,      cell,         f.corner.x, f.corner.y, mergeTol, step, float(cfg.barrierMinHeight),
        0,    0,    0,    &stations, &stationFloor, &nearStation, &disks};
    fg.holeReach = int(std::floor(cfg.maxHoleWidth / cell + 1e-9));
    fg.diagonalReach = int(std::floor(cfg.maxHoleWidth / (cell * M_SQRT2) + 1e-9));
    fg.blindReach = std::max(fg.holeReach, int(std::lround(2 * BLIND_RADIUS / cell)));
    // The fills of each block of columns, kept for the assembly below (few columns have any).
    constexpr size_t FILL_BLOCK = 4096;
    std::vector<std::vector<std::pair<uint32_t, Fill>>> blockFills((columns + FILL_BLOCK - 1) / FILL_BLOCK);
    std::vector<uint32_t> spanCount(columns + 1, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, blockFills.size()), [&](const tbb::blocked_range<size_t>& r) {
        std::vector<Fill> fills, scratch;
        for (size_t blk = r.begin(); blk < r.end(); ++blk)
            for (size_t c = blk * FILL_BLOCK; c < std::min(columns, (blk + 1) * FILL_BLOCK); ++c) {
                fillColumn(fg, c, body, fills, scratch);
                for (const Fill& fl : fills) blockFills[blk].emplace_back(uint32_t(c), fl);
                spanCount[c + 1] = raw.start[c + 1] - raw.start[c] + uint32_t(fills.size());
            }
    });
    // 3c. Seams: an empty column (no walk point, no fill) with spans, raw or filled, at most SEAM_WIDTH columns away
    //     on both sides along x or y within a step of each other gets one, as fillColumn would: the strip at a
    //     riser's edge between a tread's seen end and the next tread filled in a scanner's blind cone.
    {
        std::vector<uint32_t> fillStart(columns + 1, 0);
        for (const auto& list : blockFills)
            for (const auto& [c, fl] : list) ++fillStart[c + 1];
        for (size_t c = 0; c < columns; ++c) fillStart[c + 1] += fillStart[c];
        std::vector<Fill> filled(fillStart[columns]);
        {
            std::vector<uint32_t> at(fillStart.begin(), fillStart.end() - 1);
            for (const auto& list : blockFills)
                for (const auto& [c, fl] : list) filled[at[c]++] = fl;
        }
        std::vector<std::vector<std::pair<uint32_t, Fill>>> seams(blockFills.size());
        tbb::parallel_for(tbb::blocked_range<size_t>(0, blockFills.size()), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t blk = r.begin(); blk < r.end(); ++blk)
                for (size_t c = blk * FILL_BLOCK; c < std::min(columns, (blk + 1) * FILL_BLOCK); ++c) {
                    if (raw.start[c] != raw.start[c + 1] || fillStart[c] != fillStart[c + 1]) continue;
                    const int x = int(c % size_t(f.nx)), y = int(c / size_t(f.nx));
                    std::vector<Fill> found; // the fills of this column, one per height
                    for (int axis = 0; axis < 2; ++axis) {
                        const int dx = axis == 0 ? 1 : 0, dy = 1 - dx;
                        // The nearest non-empty column on each side within SEAM_WIDTH, and its distance.
                        int kSide[2] = {0, 0};
                        size_t cSide[2] = {0, 0};
                        for (int side = 0; side < 2; ++side) {
                            const int sgn = side == 0 ? -1 : 1;
                            for (int k = 1; k <= SEAM_WIDTH && !kSide[side]; ++k) {
                                const int xx = x + sgn * k * dx, yy = y + sgn * k * dy;
                                if (xx < 0 || yy < 0 || xx >= f.nx || yy >= f.ny) break;
                                const size_t cc = size_t(yy) * size_t(f.nx) + size_t(xx);
                                if (raw.start[cc] != raw.start[cc + 1] || fillStart[cc] != fillStart[cc + 1])
                                    kSide[side] = k, cSide[side] = cc;
                            }
                        }
                        if (!kSide[0] || !kSide[1] || kSide[0] + kSide[1] - 1 > SEAM_WIDTH) continue;
                        auto spansOf = [&](size_t cc, std::vector<Fill>& out) {
                            out.clear();
                            for (uint32_t i = raw.start[cc]; i < raw.start[cc + 1]; ++i)
                                out.push_back({raw.z[i], raw.grad[i], raw.surface[i]});
                            for (uint32_t i = fillStart[cc]; i < fillStart[cc + 1]; ++i) out.push_back(filled[i]);
                        };
                        std::vector<Fill> side0Spans, side1Spans;
                        spansOf(cSide[0], side0Spans);
                        spansOf(cSide[1], side1Spans);
                        for (const Fill& sa : side0Spans)
                            for (const Fill& sb : side1Spans) {
                                if (std::abs(sa.z - sb.z) > step) continue;
                                // The nearer side's surface (the first side on a tie), as a step stays a step.
                                const Fill& near = kSide[0] <= kSide[1] ? sa : sb;
                                if (std::none_of(found.begin(), found.end(),
                                                 [&](const Fill& q) { return std::abs(q.z - near.z) <= mergeTol; }))
                                    found.push_back(near);
                            }
                    }
                    std::sort(found.begin(), found.end(), [](const Fill& p, const Fill& q) { return p.z < q.z; });
                    for (const Fill& fl : found) seams[blk].emplace_back(uint32_t(c), fl);
                }
        });
        for (size_t blk = 0; blk < blockFills.size(); ++blk) {
            if (seams[blk].empty()) continue;
            for (const auto& [c, fl] : seams[blk]) ++spanCount[c + 1];
            auto& list = blockFills[blk];
            std::vector<std::pair<uint32_t, Fill>> merged;
            merged.reserve(list.size() + seams[blk].size());
            std::merge(list.begin(), list.end(), seams[blk].begin(), seams[blk].end(), std::back_inserter(merged),
                       [](const auto& p, const auto& q) { return p.first < q.first; });
            list = std::move(merged);
        }
    }
    f.cellStart.assign(columns + 1, 0);
    for (size_t c = 0; c < columns; ++c) f.cellStart[c + 1] = f.cellStart[c] + spanCount[c + 1];
    spanCount = {};
    const size_t spans = f.cellStart[columns];
    if (spans == 0) return Error::badInput("no walk point lies on the navigation grid");
    f.column.resize(spans);
    f.colXY.resize(spans);
    f.z.resize(spans);
    f.grad.resize(spans);
    f.surfaceId.resize(spans);
    f.blocked.assign(spans, 0);
    f.obstacleXY.assign(spans, glm::vec2(0.f));
    f.link.resize(spans);
    f.filled.assign(spans, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, columns, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t c = r.begin(); c < r.end(); ++c) {
            const uint32_t first = f.cellStart[c], own = raw.start[c + 1] - raw.start[c];
            const glm::u16vec2 xy(uint16_t(c % size_t(f.nx)), uint16_t(c / size_t(f.nx)));
            for (uint32_t k = 0; k < own; ++k) {
                const uint32_t sp = first + k, rs = raw.start[c] + k;
                f.column[sp] = uint32_t(c);
                f.colXY[sp] = xy;
                f.z[sp] = raw.z[rs];
                f.grad[sp] = raw.grad[rs];
                f.surfaceId[sp] = raw.surface[rs];
            }
        }
    });
    for (const auto& list : blockFills) {
        for (size_t i = 0; i < list.size();) {
            const uint32_t c = list[i].first;
            uint32_t sp = f.cellStart[c] + (raw.start[c + 1] - raw.start[c]);
            for (; i < list.size() && list[i].first == c; ++i, ++sp) {
                const Fill& fl = list[i].second;
                f.column[sp] = c;
                f.colXY[sp] = glm::u16vec2(uint16_t(c % uint32_t(f.nx)), uint16_t(c / uint32_t(f.nx)));
                f.z[sp] = fl.z;
                f.grad[sp] = fl.grad;
                f.surfaceId[sp] = fl.surface;
                f.filled[sp] = 1;
            }
        }
    }
    blockFills = {};
    raw = RawSpans{};
    sorted = {};
    pointStart = {};
    if (ctx.isCancelled()) return Error::cancelled();

    // 4. Obstacles: any point (walk or not: a table top is an obstacle to the floor under it) standing between the
    //    step height and the body height above a span. The span's obstacle point is the one of lowest index: the
    //    model holds one centroid per voxel, so the obstacle points of a column are the voxels stacked in it, at one
    //    spot of the wall face; keeping one is as good as their mean and needs one atomic per span, not per point.
    {
        std::vector<uint32_t> first(spans, OUTSIDE);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 15), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i < r.end(); ++i) {
                const glm::vec3& p = m.points[i];
                const uint32_t c = columnOf(p);
                if (c == OUTSIDE) continue;
                for (uint32_t sp = f.cellStart[c]; sp < f.cellStart[size_t(c) + 1]; ++sp) {
                    const float dz = p.z - f.z[sp];
                    // A walk point a step or so above is the next tread across a riser in this column, not an
                    // obstacle; a walk surface higher than a step can be (a table top) stands in the way.
                    if (!(dz > (m.isWalk[i] ? highStep : step) && dz <= body)) continue;
                    std::atomic_ref<uint32_t> slot(first[sp]);
                    uint32_t cur = slot.load(std::memory_order_relaxed);
                    while (uint32_t(i) < cur &&
                           !slot.compare_exchange_weak(cur, uint32_t(i), std::memory_order_relaxed)) {
                    }
                }
            }
        });
        for (size_t sp = 0; sp < spans; ++sp) {
            if (first[sp] == OUTSIDE) continue;
            f.blocked[sp] = 1;
            f.obstacleXY[sp] = glm::vec2(m.points[first[sp]]);
        }
    }
    // 4b. A filled span is a surface the scan missed in part (a table top seen at a grazing angle): it is in the way
    //     of the spans of its column a step to a body height below it, like the points it stands for.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, columns, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t c = r.begin(); c < r.end(); ++c)
            for (uint32_t u = f.cellStart[c]; u < f.cellStart[c + 1]; ++u) {
                if (!f.filled[u]) continue;
                for (uint32_t l = f.cellStart[c]; l < f.cellStart[c + 1]; ++l) {
                    const float dz = f.z[u] - f.z[l];
                    if (dz > highStep && dz <= body && !f.blocked[l]) {
                        f.blocked[l] = 1;
                        f.obstacleXY[l] = f.centre(l);
                    }
                }
            }
    });
    if (ctx.isCancelled()) return Error::cancelled();

    // 5. Links: in each of the 8 neighbour columns, the span nearest in height if within the step height.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, size_t(f.ny), 16), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t y = r.begin(); y < r.end(); ++y) {
            for (int x = 0; x < f.nx; ++x) {
                const size_t c = y * size_t(f.nx) + size_t(x);
                for (uint32_t s = f.cellStart[c]; s < f.cellStart[c + 1]; ++s) {
                    for (int d = 0; d < 8; ++d) {
                        int xx = x + DX[size_t(d)], yy = int(y) + DY[size_t(d)];
                        uint8_t best = NO_LINK;
                        if (xx >= 0 && yy >= 0 && xx < f.nx && yy < f.ny) {
                            size_t cc = size_t(yy) * size_t(f.nx) + size_t(xx);
                            float bestDz = step;
                            for (uint32_t t = f.cellStart[cc]; t < f.cellStart[cc + 1] && t - f.cellStart[cc] < 255;
                                 ++t) {
                                float dz = std::abs(f.z[t] - f.z[s]);
                                if (dz <= bestDz) bestDz = dz, best = uint8_t(t - f.cellStart[cc]);
                            }
                        }
                        f.link[s][size_t(d)] = best;
                    }
                }
            }
        }
    });
    // 5b. The surface gradient, checked against the heights of the linked neighbours: along each axis the median of
    //     the height changes between the spans two cells either side. The walk normals alone cannot give it on a
    //     stair: their PCA neighbourhood spans tread and riser, so the whole flight looks like a 30° slope and its
    //     risers would be explained away. A tread next to a riser sees {0, 0, 0, riser}, median 0; a ramp sees its
    //     slope four times.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, spans, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t sp = r.begin(); sp < r.end(); ++sp) {
            glm::vec2 g(0.f);
            for (int axis = 0; axis < 2; ++axis) {
                float dz[4];
                int n = 0;
                for (const int d : {axis * 2, axis * 2 + 4}) {
                    const float sgn = d < 4 ? 1.f : -1.f;
                    uint32_t cur = uint32_t(sp);
                    for (int k = 0; k < 2; ++k) {
                        const int64_t nb = f.neighbour(cur, d);
                        if (nb < 0) break;
                        dz[n++] = sgn * (f.z[size_t(nb)] - f.z[cur]);
                        cur = uint32_t(nb);
                    }
                }
                std::sort(dz, dz + n);
                float v = 0.f;
                if (n >= 3)
                    v = n % 2 ? dz[n / 2] : 0.5f * (dz[n / 2 - 1] + dz[n / 2]);
                else if (n == 2)
                    v = std::abs(dz[0]) < std::abs(dz[1]) ? dz[0] : dz[1];
                (axis == 0 ? g.x : g.y) = v / float(cell);
            }
            // Both estimates must agree on a slope: the smaller of the two where they have one sign, else none. The
            // normals keep a threshold's smeared edge flat; the heights keep a stair's treads flat.
            auto minmod = [](float p, float q) { return p * q > 0 ? (std::abs(p) < std::abs(q) ? p : q) : 0.f; };
            f.grad[sp] = glm::vec2(minmod(g.x, f.grad[sp].x), minmod(g.y, f.grad[sp].y));
        }
    });
    // 6. Free spans enclosed along x or y by obstacles less than maxHoleWidth apart are closed: the hidden core of a
    //    wall or a pillar (the scan sees a wall's faces, never its inside, and the hole fill spans it), the floor under
    //    a table whose top the scan saw in lines with gaps between them, a gap no one fits through. A span open on one
    //    side of each axis stays floor: the shadow of a threshold beside a door jamb, the blind spot under a scanner
    //    by a wall.
    const int gapReach = std::max(1, int(std::floor(cfg.maxHoleWidth / cell + 1e-9)));
    // Moves to the nearest obstacle in each direction through the links (capped), by raster sweeps: a span's count
    // follows from its neighbour's, which the sweep has already visited.
    const uint8_t FAR = uint8_t(std::min(255, gapReach + 1));
    std::array<std::vector<uint8_t>, 4> toWall; // directions 0 (+x), 2 (+y), 4 (-x), 6 (-y)
    for (auto& v : toWall) v.assign(spans, FAR);
    auto sweep = [&](int d, int x0, int x1, int xs, int y0, int y1, int ys) {
        auto& v = toWall[size_t(d / 2)];
        for (int y = y0; y != y1; y += ys)
            for (int x = x0; x != x1; x += xs) {
                const size_t c = size_t(y) * size_t(f.nx) + size_t(x);
                for (uint32_t sp = f.cellStart[c]; sp < f.cellStart[c + 1]; ++sp) {
                    if (f.blocked[sp]) continue;
                    const int64_t nb = f.neighbour(sp, d);
                    if (nb < 0) continue; // open: a drop or a hole beyond
                    v[sp] =
                        f.blocked[size_t(nb)] ? 1 : uint8_t(std::min<int>(FAR, toWall[size_t(d / 2)][size_t(nb)] + 1));
                }
            }
    };
    sweep(4, 0, f.nx, 1, 0, f.ny, 1);       // -x: left to right
    sweep(0, f.nx - 1, -1, -1, 0, f.ny, 1); // +x: right to left
    sweep(6, 0, f.nx, 1, 0, f.ny, 1);       // -y: bottom to top
    sweep(2, 0, f.nx, 1, f.ny - 1, -1, -1); // +y: top to bottom
    std::vector<uint32_t> core;
    for (uint32_t sp = 0; sp < spans; ++sp) {
        if (f.blocked[sp]) continue;
        for (int axis = 0; axis < 2; ++axis) {
            const int k0 = toWall[size_t(axis)][sp], k1 = toWall[size_t(axis + 2)][sp];
            if (k0 <= gapReach && k1 <= gapReach && k0 + k1 - 1 <= gapReach) {
                core.push_back(sp);
                break;
            }
        }
    }
    for (const uint32_t sp : core) f.blocked[sp] = 1;
    for (const uint32_t sp : core) f.obstacleXY[sp] = f.centre(sp);
    return f;
}

void computeClearance(LayerField& f) {
    const size_t spans = f.spanCount();
    const float inf = std::numeric_limits<float>::infinity();
    std::vector<float> d2(spans, inf);
    f.site.assign(spans, glm::vec2(0.f));
    const float half = float(0.5 * f.cell);

    // Seeds: blocked spans carry their obstacle points; a free span with no link on a side has the obstacle (a hole,
    // a drop, a wall too high to step on) at that side's edge.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, spans, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t s = r.begin(); s < r.end(); ++s) {
            if (f.blocked[s]) {
                // A filled span that proved to be inside a wall is no obstacle point of its own: its neighbours see
                // the wall at their cell edge, as if the column were empty (its obstacle point may be the far face).
                if (f.filled[s]) continue;
                f.site[s] = f.obstacleXY[s];
                d2[s] = 0;
                continue;
            }
            glm::vec2 c = f.centre(uint32_t(s));
            for (int d = 0; d < 8; d += 2) {
                const int64_t nb = f.neighbour(uint32_t(s), d);
                if (nb >= 0 && !(f.filled[size_t(nb)] && f.blocked[size_t(nb)])) continue;
                glm::vec2 e = c + half * glm::vec2(float(DX[size_t(d)]), float(DY[size_t(d)]));
                if (half * half < d2[s]) {
                    d2[s] = half * half;
                    f.site[s] = e;
                }
            }
        }
    });

    // Two raster passes in the manner of 8SSEDT, each with a forward and a backward sweep per row; the candidate for
    // a span is its linked neighbour's nearest obstacle point.
    auto relax = [&](uint32_t s, glm::vec2 c, int d) {
        int64_t nb = f.neighbour(s, d);
        if (nb < 0 || d2[size_t(nb)] == inf) return;
        glm::vec2 e = f.site[size_t(nb)] - c;
        float dd = e.x * e.x + e.y * e.y;
        if (dd < d2[s]) {
            d2[s] = dd;
            f.site[s] = f.site[size_t(nb)];
        }
    };
    auto visitColumn = [&](int x, int y, std::initializer_list<int> dirs) {
        const size_t c = size_t(y) * size_t(f.nx) + size_t(x);
        for (uint32_t s = f.cellStart[c]; s < f.cellStart[c + 1]; ++s) {
            if (f.blocked[s]) continue;
            glm::vec2 ctr{float(f.corner.x + (x + 0.5) * f.cell), float(f.corner.y + (y + 0.5) * f.cell)};
            for (int d : dirs) relax(s, ctr, d);
        }
    };
    for (int round = 0; round < CLEARANCE_ROUNDS; ++round) {
        for (int y = 0; y < f.ny; ++y) {
            for (int x = 0; x < f.nx; ++x) visitColumn(x, y, {4, 5, 6, 7});
            for (int x = f.nx - 1; x >= 0; --x) visitColumn(x, y, {0});
        }
        for (int y = f.ny - 1; y >= 0; --y) {
            for (int x = f.nx - 1; x >= 0; --x) visitColumn(x, y, {0, 1, 2, 3});
            for (int x = 0; x < f.nx; ++x) visitColumn(x, y, {4});
        }
    }
    f.clearance.resize(spans);
    for (size_t s = 0; s < spans; ++s) f.clearance[s] = d2[s] == inf ? 1e6f : std::sqrt(d2[s]);
}

std::vector<int32_t> labelLayers(const LayerField& f, double barrierMinHeight, uint32_t& count) {
    const float tol = float(barrierMinHeight);
    return labelComponents(
        f, [&](uint32_t s) { return !f.blocked[s]; },
        [&](uint32_t s, uint32_t n, int d) { return std::abs(f.jump(s, n, d)) < tol; }, count);
}

} // namespace host::navgraph_detail
