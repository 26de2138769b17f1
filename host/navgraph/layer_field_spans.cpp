// The walk spans of the layered height field (steps 1-3 of buildLayerField): the grid's size, the walk points by
// column, their clusters and the runs of like columns, and the spans assembled from the clusters and the hole fills.
#include "navgraph/layer_field_build.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace host::navgraph_detail {
namespace {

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

} // namespace

// 1. Extent of the walk points; obstacles outside it cannot touch a walk span. Sets the field's corner, size and
//    direction offsets.
Status sizeGrid(const EnvironmentModel& m, double cell, LayerField& f) {
    const size_t n = m.size();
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
    return Ok{};
}

// 2. The walk points by column (a counting sort of their ids). Other points are only needed for obstacles.
Result<ColumnPoints> binWalkPoints(Context& ctx, const EnvironmentModel& m, const ColumnIndex& columnOf,
                                   size_t columns) {
    const size_t n = m.size();
    std::vector<uint32_t> walkIds;
    walkIds.reserve(n / 4);
    for (size_t i = 0; i < n; ++i)
        if (m.isWalk[i]) walkIds.push_back(uint32_t(i));
    std::vector<uint32_t> colOf(walkIds.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, walkIds.size(), 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) colOf[i] = columnOf(m.points[walkIds[i]]);
    });
    if (ctx.isCancelled()) return Error::cancelled();
    ColumnPoints cp;
    std::vector<uint32_t>& pointStart = cp.start;
    pointStart.assign(columns + 1, 0);
    for (uint32_t c : colOf)
        if (c != OUTSIDE) ++pointStart[c + 1];
    for (size_t c = 0; c < columns; ++c) pointStart[c + 1] += pointStart[c];
    cp.ids.resize(pointStart[columns]);
    {
        std::vector<uint32_t> fill(pointStart.begin(), pointStart.end() - 1);
        for (size_t i = 0; i < walkIds.size(); ++i)
            if (colOf[i] != OUTSIDE) cp.ids[fill[colOf[i]]++] = walkIds[i];
    }
    return cp;
}

// 3a. The walk clusters of every column: count, then fill. Walk points closer in height than mergeTol are one
//     surface (a floor cut by a voxel boundary, the two sides of a threshold's edge); a stair riser makes two spans.
RawSpans clusterWalkSpans(const EnvironmentModel& m, const ColumnPoints& cp, size_t columns, float mergeTol) {
    const std::vector<uint32_t>& pointStart = cp.start;
    const std::vector<uint32_t>& sorted = cp.ids;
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
    return raw;
}

// The runs of columns like their neighbour in each direction (RawSpans::run), for the hole search to jump over.
void measureSurfaceRuns(RawSpans& raw, size_t nx, size_t ny, float mergeTol) {
    const size_t columns = nx * ny;
    auto same = [&](size_t a, size_t other) {
        if (raw.start[a + 1] - raw.start[a] != raw.start[other + 1] - raw.start[other]) return false;
        for (uint32_t i = raw.start[a]; i < raw.start[a + 1]; ++i) {
            bool found = false;
            for (uint32_t j = raw.start[other]; j < raw.start[other + 1] && !found; ++j)
                found = std::abs(raw.z[i] - raw.z[j]) <= mergeTol;
            if (!found) return false;
        }
        return true;
    };
    for (auto& v : raw.run) v.assign(columns, 1);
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
    // ±y: each column of the grid on its own, blocks of columns in parallel, rows in order within a block.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nx, 64), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t y = ny - 1; y-- > 0;) // +y
            for (size_t x = r.begin(); x < r.end(); ++x) {
                const size_t c = y * nx + x;
                if (same(c, c + nx)) raw.run[2][c] = uint8_t(std::min(255, raw.run[2][c + nx] + 1));
            }
        for (size_t y = 1; y < ny; ++y) // -y
            for (size_t x = r.begin(); x < r.end(); ++x) {
                const size_t c = y * nx + x;
                if (same(c, c - nx)) raw.run[3][c] = uint8_t(std::min(255, raw.run[3][c - nx] + 1));
            }
    });
    // The diagonals: (1, 1), (−1, −1), (1, −1), (−1, 1), row by row away from the row they look at.
    auto diagonalRuns = [&](int dir, int ddx, int ddy) {
        const int64_t toNext = int64_t(ddx) + int64_t(ddy) * int64_t(nx);
        auto row = [&](size_t y) {
            for (size_t x = ddx > 0 ? 0 : 1; x < (ddx > 0 ? nx - 1 : nx); ++x) {
                const size_t c = y * nx + x, next = size_t(int64_t(c) + toNext);
                if (same(c, next)) raw.run[size_t(dir)][c] = uint8_t(std::min(255, raw.run[size_t(dir)][next] + 1));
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

// The spans of a column: its clusters, then its fills.
Status assembleSpans(const RawSpans& raw, HoleFills& fills, LayerField& f) {
    const size_t columns = size_t(f.nx) * size_t(f.ny);
    auto& blockFills = fills.blocks;
    f.cellStart.assign(columns + 1, 0);
    for (size_t c = 0; c < columns; ++c)
        f.cellStart[c + 1] = f.cellStart[c] + (raw.start[c + 1] - raw.start[c]) + fills.count[c];
    fills.count = {};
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
    return Ok{};
}

} // namespace host::navgraph_detail
