// The layered height field: columns of walk spans with obstacle flags and neighbour links, and the clearance of every
// span by vector propagation of the nearest obstacle point.
#include "navgraph/layer_field.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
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

/// Widest hole in a walk surface that is filled (m): a cable cover or threshold whose top the model did not flag as
/// walkable, a gap of grazing-angle sampling. Wider ones are holes or drops.
constexpr double MAX_HOLE = 0.15;
/// Radius (m) of the unseen floor under a scanner station that is filled (a blind cone of about 50° at 1.6 m).
constexpr double BLIND_RADIUS = 2.0;

/// A span filled into a column without walk points between two opposite neighbours at the same height.
struct Fill {
    float z;
    glm::vec2 grad;
    int32_t surface;
};

/// Holes up to MAX_HOLE wide in a walk surface (a grazing-angle scan leaves some; a cable cover's top may not be
/// flagged walkable): where the nearest columns on both sides across the hole along x, or along y, hold walk surfaces
/// at the same height (one-column hole) or within a step of each other (wider), and the column has none at that
/// height, it gets a span between them (also under or over another storey's span in the same column). Spans filled next
/// to an obstacle are made obstacles themselves afterwards (a wall's hidden core is no hole). `own` holds the column's
/// clusters.
void fillColumn(const EnvironmentModel& m, const std::vector<uint32_t>& pointStart, const std::vector<uint32_t>& sorted,
                int nx, int ny, double cornerX, double cornerY, const std::vector<glm::vec2>& stations, size_t c,
                float mergeTol, float step, double cell, const ColumnScratch& own, ColumnScratch& a, ColumnScratch& b,
                std::vector<Fill>& out) {
    out.clear();
    const int x = int(c % size_t(nx)), y = int(c / size_t(nx));
    const uint32_t cnt = pointStart[c + 1] - pointStart[c];
    auto mean = [&](const ColumnScratch& s, const Cluster& cl) {
        double z = 0;
        for (uint32_t i = cl.begin; i < cl.end; ++i) z += double(m.points[s.walk[i]].z);
        return float(z / double(cl.end - cl.begin));
    };
    // Under a scanner station the floor is never seen (the scanner's blind cone): holes up to BLIND_RADIUS wide
    // there are filled too.
    int reach = std::max(1, int(std::lround(MAX_HOLE / cell)));
    const glm::vec2 here(float(cornerX + (x + 0.5) * cell), float(cornerY + (y + 0.5) * cell));
    for (const glm::vec2& st : stations)
        if (glm::length(here - st) < float(BLIND_RADIUS))
            reach = std::max(reach, int(std::lround(2 * BLIND_RADIUS / cell)));
    for (int axis = 0; axis < 2; ++axis) {
        const int dx = axis == 0 ? 1 : 0, dy = 1 - dx;
        // The nearest column on each side with walk points, up to `reach` columns of hole in all. A column with as
        // many walk points as both its neighbours has no hole (the common case): no clustering.
        auto count = [&](int xx, int yy) -> uint32_t {
            if (xx < 0 || yy < 0 || xx >= nx || yy >= ny) return 0;
            const size_t cc = size_t(yy) * size_t(nx) + size_t(xx);
            return pointStart[cc + 1] - pointStart[cc];
        };
        if (cnt > 0 && count(x - dx, y - dy) == cnt && count(x + dx, y + dy) == cnt) continue;
        auto side = [&](int sgn, int& k) -> size_t {
            for (k = 1; k <= reach; ++k) {
                const int xx = x + sgn * k * dx, yy = y + sgn * k * dy;
                if (xx < 0 || yy < 0 || xx >= nx || yy >= ny) return SIZE_MAX;
                if (count(xx, yy) > 0) return size_t(yy) * size_t(nx) + size_t(xx);
            }
            return SIZE_MAX;
        };
        int k0 = 0, k1 = 0;
        const size_t c0 = side(-1, k0);
        if (c0 == SIZE_MAX) continue;
        const size_t c1 = side(1, k1);
        if (c1 == SIZE_MAX || k0 + k1 - 1 > reach) continue;
        clusterColumn(m, sorted.data() + pointStart[c0], pointStart[c0 + 1] - pointStart[c0], mergeTol, a);
        clusterColumn(m, sorted.data() + pointStart[c1], pointStart[c1 + 1] - pointStart[c1], mergeTol, b);
        for (const auto& ca : a.clusters) {
            const float za = mean(a, ca);
            for (const auto& cb : b.clusters) {
                const float zb = mean(b, cb);
                // Across a one-column hole the two sides are one surface; across a wider one (an unclassified
                // cable cover or threshold) they may differ by a small barrier.
                if (std::abs(za - zb) > (k0 + k1 == 2 ? mergeTol : step)) continue;
                const float t = float(k0) / float(k0 + k1);
                const float z = za + t * (zb - za), g = float(double(zb - za) / (double(k0 + k1) * cell));
                bool present = false;
                for (const auto& co : own.clusters) present = present || std::abs(mean(own, co) - z) <= mergeTol;
                if (present) continue;
                auto it =
                    std::find_if(out.begin(), out.end(), [&](const Fill& f) { return std::abs(f.z - z) <= mergeTol; });
                if (it == out.end()) it = out.insert(out.end(), Fill{z, glm::vec2(0.f), m.surfaceId[a.walk[ca.begin]]});
                (axis == 0 ? it->grad.x : it->grad.y) = g;
            }
        }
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
    std::vector<glm::vec2> stations;
    for (const auto& o : m.scannerOrigins) stations.emplace_back(glm::dvec2(o - m.origin));
    std::vector<uint32_t> spanCount(columns + 1, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, columns, 4096), [&](const tbb::blocked_range<size_t>& r) {
        ColumnScratch s, left, right;
        std::vector<Fill> fills;
        for (size_t c = r.begin(); c < r.end(); ++c) {
            uint32_t cnt = pointStart[c + 1] - pointStart[c];
            clusterColumn(m, sorted.data() + pointStart[c], cnt, mergeTol, s);
            fillColumn(m, pointStart, sorted, f.nx, f.ny, f.corner.x, f.corner.y, stations, c, mergeTol, step, cell, s,
                       left, right, fills);
            spanCount[c + 1] = uint32_t(s.clusters.size() + fills.size());
        }
    });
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
        ColumnScratch s, left, right;
        std::vector<Fill> fills;
        for (size_t c = r.begin(); c < r.end(); ++c) {
            const uint32_t first = f.cellStart[c], cnt = pointStart[c + 1] - pointStart[c];
            if (f.cellStart[c + 1] == first) continue;
            clusterColumn(m, sorted.data() + pointStart[c], cnt, mergeTol, s);
            fillColumn(m, pointStart, sorted, f.nx, f.ny, f.corner.x, f.corner.y, stations, c, mergeTol, step, cell, s,
                       left, right, fills);
            {
                for (size_t k = 0; k < fills.size(); ++k) {
                    const uint32_t sp = first + uint32_t(s.clusters.size() + k);
                    f.column[sp] = uint32_t(c);
                    f.colXY[sp] = glm::u16vec2(uint16_t(c % size_t(f.nx)), uint16_t(c / size_t(f.nx)));
                    f.z[sp] = fills[k].z;
                    f.grad[sp] = fills[k].grad;
                    f.surfaceId[sp] = fills[k].surface;
                    f.filled[sp] = 1;
                }
            }
            for (size_t k = 0; k < s.clusters.size(); ++k) {
                const Cluster& cl = s.clusters[k];
                const uint32_t sp = first + uint32_t(k);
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
                f.column[sp] = uint32_t(c);
                f.colXY[sp] = glm::u16vec2(uint16_t(c % size_t(f.nx)), uint16_t(c / size_t(f.nx)));
                f.z[sp] = float(zs / double(cl.end - cl.begin));
                f.surfaceId[sp] = surf;
                f.grad[sp] =
                    nrm.z > 0.2f * glm::length(nrm) ? glm::vec2(-nrm.x / nrm.z, -nrm.y / nrm.z) : glm::vec2(0.f);
            }
        }
    });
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
    // 6. Filled spans joined to an obstacle through filled spans are the hidden core of a wall or a pillar, not a
    //    hole in the floor.
    std::vector<uint32_t> core;
    for (uint32_t sp = 0; sp < spans; ++sp) {
        if (!f.filled[sp] || f.blocked[sp]) continue;
        for (int d = 0; d < 8; d += 2) {
            int64_t nb = f.neighbour(sp, d);
            if (nb >= 0 && f.blocked[size_t(nb)] && !f.filled[size_t(nb)]) {
                core.push_back(sp);
                f.blocked[sp] = 1;
                break;
            }
        }
    }
    // A core is at most MAX_HOLE thick: the flood stops there (a filled blind spot beside a wall stays floor).
    const int coreDepth = std::max(1, int(std::lround(MAX_HOLE / cell)));
    std::vector<uint32_t> next;
    for (int depth = 0; depth < coreDepth && !core.empty(); ++depth) {
        next.clear();
        for (const uint32_t sp : core) {
            f.obstacleXY[sp] = f.centre(sp);
            for (int d = 0; d < 8; d += 2) {
                int64_t nb = f.neighbour(sp, d);
                if (nb < 0 || !f.filled[size_t(nb)] || f.blocked[size_t(nb)]) continue;
                f.blocked[size_t(nb)] = 1;
                next.push_back(uint32_t(nb));
            }
        }
        std::swap(core, next);
    }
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
