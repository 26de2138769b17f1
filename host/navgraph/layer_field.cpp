// The layered height field: columns of walk spans with obstacle flags and neighbour links, and the clearance of every
// span by vector propagation of the nearest obstacle point. The passes buildLayerField runs are in
// layer_field_spans.cpp and layer_field_checks.cpp (layer_field_build.h).
#include "navgraph/layer_field_build.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace host::navgraph_detail {

Result<LayerField> buildLayerField(Context& ctx, const NavGraphConfig& cfg, double cell, const EnvironmentModel& m) {
    LayerField f;
    f.cell = cell;
    {
        ScopedTimer t(ctx, "graph: grid size");
        WS_TRY(sizeGrid(m, cell, f));
    }
    const size_t columns = size_t(f.nx) * size_t(f.ny);
    const glm::dvec2 lo = f.corner;
    const ColumnIndex columnOf{float(1.0 / cell), float(lo.x), float(lo.y), f.nx, f.ny};
    const float mergeTol = float(std::min(std::max(1.5 * m.voxelSize, 0.03), 0.5 * cfg.stepHeight));
    const float step = float(cfg.stepHeight), body = float(cfg.bodyHeight), highStep = float(cfg.highStepMax);

    // 2. The walk points by column.
    Result<ColumnPoints> points = [&] {
        ScopedTimer t(ctx, "graph: bin walk points");
        return binWalkPoints(ctx, m, columnOf, columns);
    }();
    if (!points) return points.error();
    if (ctx.isCancelled()) return Error::cancelled();

    // 3. Walk spans per column and the runs of like columns the hole search jumps over.
    RawSpans raw;
    {
        ScopedTimer t(ctx, "graph: walk spans");
        raw = clusterWalkSpans(m, *points, columns, mergeTol);
        measureSurfaceRuns(raw, size_t(f.nx), size_t(f.ny), mergeTol);
    }
    if (ctx.isCancelled()) return Error::cancelled();

    // 3b-3c. Fills: holes, blind spots, seams (hole_fills.cpp).
    std::vector<glm::vec3> stations;
    for (const auto& o : m.scannerOrigins) stations.emplace_back(o - m.origin);
    HoleFills fills = [&] {
        ScopedTimer t(ctx, "graph: hole fills");
        return fillHoles(ctx, cfg, raw, ColumnGrid{f.nx, f.ny, cell, f.corner}, mergeTol, stations, m.points, m.normals,
                         float(m.normalRadius));
    }();
    if (ctx.isCancelled()) return Error::cancelled();
    {
        ScopedTimer t(ctx, "graph: spans");
        WS_TRY(assembleSpans(raw, fills, f));
    }
    raw = RawSpans{};
    points = ColumnPoints{};
    if (ctx.isCancelled()) return Error::cancelled();

    {
        ScopedTimer t(ctx, "graph: obstacles");
        markObstacles(m, columnOf, step, highStep, body, f);
    }
    if (ctx.isCancelled()) return Error::cancelled();
    {
        ScopedTimer t(ctx, "graph: links");
        linkSpans(step, f);
        checkGradients(f);
    }
    {
        ScopedTimer t(ctx, "graph: floor gaps");
        markFloorGaps(m, columnOf, step, body, f);
    }
    {
        ScopedTimer t(ctx, "graph: ramp sides");
        cutRampSides(float(cfg.barrierMinHeight), f);
    }
    {
        ScopedTimer t(ctx, "graph: enclosed gaps");
        closeEnclosedGaps(cfg.maxHoleWidth, f);
    }
    return f;
}

namespace {

// One round of the two raster passes leaves rare errors of a fraction of a cell where the nearest obstacle point
// changes between neighbours; a second round removes most of them at twice the cost.
constexpr int CLEARANCE_ROUNDS = 1;

/// The clearance of every free span by vector propagation; with gapsAreObstacles false, the sides in gapSide seed
/// nothing (computeClearance).
void propagateClearance(const LayerField& f, bool gapsAreObstacles, std::vector<float>& clearance,
                        std::vector<glm::vec2>& site) {
    const size_t spans = f.spanCount();
    const float inf = std::numeric_limits<float>::infinity();
    std::vector<float> d2(spans, inf);
    site.assign(spans, glm::vec2(0.f));
    const float half = float(0.5 * f.cell);
    // The sweep works in coordinates relative to the field's corner, so that its float distances, and the ties
    // between obstacle points at equal distances, come out the same wherever the model's local origin lies; the sites
    // are moved back to local coordinates at the end.
    auto relative = [&](glm::vec2 p) { return glm::vec2(glm::dvec2(p) - f.corner); };
    auto columnCentre = [&](int x, int y) { return glm::vec2(float((x + 0.5) * f.cell), float((y + 0.5) * f.cell)); };

    // Seeds: blocked spans carry their obstacle points; a free span with no link on a side has the obstacle (a hole,
    // a drop, a wall too high to step on) at that side's edge.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, spans, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t s = r.begin(); s < r.end(); ++s) {
            if (f.blocked[s]) {
                // A filled span that proved to be inside a wall is no obstacle point of its own: its neighbours see
                // the wall at their cell edge, as if the column were empty (its obstacle point may be the far face).
                if (f.filled[s]) continue;
                site[s] = relative(f.obstacleXY[s]);
                d2[s] = 0;
                continue;
            }
            const glm::vec2 c = columnCentre(f.cx(uint32_t(s)), f.cy(uint32_t(s)));
            for (int d = 0; d < 8; d += 2) {
                const int64_t nb = f.neighbour(uint32_t(s), d);
                if (nb >= 0 && !(f.filled[size_t(nb)] && f.blocked[size_t(nb)])) continue;
                if (!gapsAreObstacles && nb < 0 && (f.gapSide[s] >> (d / 2) & 1)) continue;
                glm::vec2 e = c + half * glm::vec2(float(DX[size_t(d)]), float(DY[size_t(d)]));
                if (half * half < d2[s]) {
                    d2[s] = half * half;
                    site[s] = e;
                }
            }
        }
    });

    // Two raster passes in the manner of 8SSEDT, each with a forward and a backward sweep per row; the candidate for
    // a span is its linked neighbour's nearest obstacle point.
    auto relax = [&](uint32_t s, glm::vec2 c, int d) {
        int64_t nb = f.neighbour(s, d);
        if (nb < 0 || d2[size_t(nb)] == inf) return;
        glm::vec2 e = site[size_t(nb)] - c;
        float dd = e.x * e.x + e.y * e.y;
        if (dd < d2[s]) {
            d2[s] = dd;
            site[s] = site[size_t(nb)];
        }
    };
    auto visitColumn = [&](int x, int y, std::initializer_list<int> dirs) {
        const size_t c = size_t(y) * size_t(f.nx) + size_t(x);
        for (uint32_t s = f.cellStart[c]; s < f.cellStart[c + 1]; ++s) {
            if (f.blocked[s]) continue;
            const glm::vec2 ctr = columnCentre(x, y);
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
    clearance.resize(spans);
    for (size_t s = 0; s < spans; ++s) {
        clearance[s] = d2[s] == inf ? 1e6f : std::sqrt(d2[s]);
        if (d2[s] != inf) site[s] = glm::vec2(glm::dvec2(site[s]) + f.corner);
    }
}

} // namespace

void computeClearance(LayerField& f) {
    if (f.gapSide.size() != f.spanCount()) f.gapSide.assign(f.spanCount(), 0);
    tbb::parallel_invoke([&] { propagateClearance(f, true, f.clearance, f.site); },
                         [&] { propagateClearance(f, false, f.wallClearance, f.wallSite); });
    // A region no obstacle point bounds (a piece of floor with only unseen floor around it) is measured to its edges.
    for (size_t s = 0; s < f.spanCount(); ++s)
        if (f.wallClearance[s] > f.clearance[s] && f.wallClearance[s] >= 1e6f) {
            f.wallClearance[s] = f.clearance[s];
            f.wallSite[s] = f.site[s];
        }
}

std::vector<int32_t> labelLayers(const LayerField& f, double barrierMinHeight, uint32_t& count) {
    const float tol = float(barrierMinHeight);
    return labelComponents(
        f, [&](uint32_t s) { return !f.blocked[s]; },
        [&](uint32_t s, uint32_t n, int d) { return std::abs(f.jump(s, n, d)) < tol; }, count);
}

} // namespace host::navgraph_detail
