// buildNavGraph: validation, then the steps in order.
#include "navgraph/graph_build.h"
#include "navgraph/navgraph.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace host {
namespace {

std::string num(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
}

Status validate(const NavGraphConfig& c, const EnvironmentModel& m) {
    auto bad = [](const std::string& what) { return Error::badInput("navigation graph: " + what); };
    auto finite = [](double v) { return std::isfinite(v); };
    if (!finite(c.stepHeight) || c.stepHeight <= 0)
        return bad("step height " + num(c.stepHeight) + " m must be greater than 0");
    if (!finite(c.bodyHeight) || c.bodyHeight > 4.0)
        return bad("body height " + num(c.bodyHeight) + " m must be finite and at most 4 m");
    if (c.stepHeight >= c.bodyHeight)
        return bad("step height " + num(c.stepHeight) + " m is not below the body height " + num(c.bodyHeight) +
                   " m: a step that high would climb a storey");
    if (!finite(c.barrierMinHeight) || c.barrierMinHeight <= 0 || c.barrierMinHeight >= c.stepHeight)
        return bad("barrier height " + num(c.barrierMinHeight) + " m must be in (0, step height)");
    if (!finite(c.stairRiserMin) || c.stairRiserMin < c.barrierMinHeight || c.stairRiserMin > c.stepHeight)
        return bad("stair riser " + num(c.stairRiserMin) + " m must be in [barrier height, step height]");
    if (!finite(c.highStepMax) || c.highStepMax < c.stepHeight || c.highStepMax > c.bodyHeight)
        return bad("highest reported step " + num(c.highStepMax) + " m must be in [step height, body height]");
    if (!finite(c.slopeLimit) || c.slopeLimit <= 0 || c.slopeLimit >= 60.0 * 3.14159265358979 / 180.0)
        return bad("slope limit must be in (0, 60) degrees");
    if (!finite(c.slopeMinArea) || c.slopeMinArea < 0) return bad("smallest slope area must be >= 0");
    if (!finite(c.minPassageWidth) || c.minPassageWidth <= 0 || c.minPassageWidth > 10)
        return bad("passage width limit " + num(c.minPassageWidth) + " m must be in (0, 10]");
    if (!finite(c.minRegionArea) || c.minRegionArea < 0) return bad("smallest region area must be >= 0");
    if (!finite(c.maxHoleWidth) || c.maxHoleWidth < 0 || c.maxHoleWidth > 1)
        return bad("widest filled hole must be in [0, 1] m");
    if (!finite(c.minNodeRadius) || c.minNodeRadius < 0) return bad("smallest node radius must be >= 0");

    const size_t n = m.size();
    if (n == 0) return bad("the model has no points");
    if (m.normals.size() != n || m.isWalk.size() != n || m.surfaceId.size() != n)
        return bad("the model's arrays disagree: " + std::to_string(n) + " points, " +
                   std::to_string(m.normals.size()) + " normals, " + std::to_string(m.isWalk.size()) + " walk flags, " +
                   std::to_string(m.surfaceId.size()) + " surface ids");
    if (!finite(m.voxelSize) || m.voxelSize <= 0)
        return bad("the model's voxel size " + num(m.voxelSize) + " m is not > 0");
    if (c.cellSize != 0 && (!finite(c.cellSize) || c.cellSize < 0.5 * m.voxelSize || c.cellSize > 1.0))
        return bad("cell size " + num(c.cellSize) + " m must be 0 (the voxel size) or in [voxel/2, 1] m");
    // Walk points and finite coordinates are counted in the first pass over the points (buildLayerField).
    if (m.surfaces.empty()) return bad("the model has no walk surfaces: nothing to walk on");
    return Ok{};
}

} // namespace

const char* barrierKindName(BarrierKind kind) {
    switch (kind) {
    case BarrierKind::SmallBarrier:
        return "small_barrier";
    case BarrierKind::HighStep:
        return "high_step";
    case BarrierKind::SteepSlope:
        return "steep_slope";
    case BarrierKind::NarrowPassage:
        return "narrow_passage";
    }
    return "unknown";
}

void NavGraph::finalize() {
    const size_t n = nodes.size();
    adjStart.assign(n + 1, 0);
    for (const auto& e : edges) ++adjStart[e.a + 1], ++adjStart[e.b + 1];
    for (size_t i = 0; i < n; ++i) adjStart[i + 1] += adjStart[i];
    adjEdges.assign(adjStart.back(), 0);
    std::vector<uint32_t> fill(adjStart.begin(), adjStart.end() - 1);
    for (uint32_t k = 0; k < edges.size(); ++k) {
        adjEdges[fill[edges[k].a]++] = k;
        adjEdges[fill[edges[k].b]++] = k;
    }
    componentCount = 0;
    for (auto& node : nodes) node.component = -1;
    std::vector<uint32_t> stack;
    for (uint32_t s = 0; s < n; ++s) {
        if (nodes[s].component >= 0) continue;
        const int32_t c = int32_t(componentCount++);
        nodes[s].component = c;
        stack.assign(1, s);
        while (!stack.empty()) {
            uint32_t i = stack.back();
            stack.pop_back();
            for (uint32_t k = adjStart[i]; k < adjStart[i + 1]; ++k) {
                uint32_t j = other(adjEdges[k], i);
                if (nodes[j].component < 0) {
                    nodes[j].component = c;
                    stack.push_back(j);
                }
            }
        }
    }
}

Result<NavGraph> buildNavGraph(Context& ctx, const NavGraphConfig& cfg, const EnvironmentModel& model) {
    using namespace navgraph_detail;
    WS_TRY(validate(cfg, model));
    NavGraph g;
    g.config = cfg;
    g.origin = model.origin;
    g.cellSize = cfg.cellSize > 0 ? cfg.cellSize : model.voxelSize;
    g.modelId = model.contentId;
    const double minRadius = cfg.minNodeRadius > 0 ? cfg.minNodeRadius : 1.5 * g.cellSize;
    auto lap = [&, t = nowSeconds()](const char* stage) mutable {
        double now = nowSeconds();
        g.buildTimings.push_back({stage, now - t});
        t = now;
    };

    // 1. Free space: the layered height field and the clearance of every span.
    ctx.progress("graph", 0.0);
    auto field = buildLayerField(ctx, cfg, g.cellSize, model);
    if (!field) return field.error();
    lap("height field");
    computeClearance(*field);
    lap("clearance");
    uint32_t layerCount = 0;
    const auto layers = labelLayers(*field, cfg.barrierMinHeight, layerCount);
    const auto mask = regionMask(*field, cfg.minRegionArea);
    lap("regions");
    if (ctx.isCancelled()) return Error::cancelled();
    ctx.progress("graph", 0.3);

    // 2. Nodes: cylinders covering the free space.
    auto placed = placeNodes(ctx, cfg, *field, mask, layers, minRadius);
    if (ctx.isCancelled()) return Error::cancelled();
    if (placed.nodes.empty())
        return Error::badInput("navigation graph: no free space wide enough for a node (smallest radius " +
                               num(minRadius) + " m) on the walk surfaces");
    lap("nodes");

    // 3. Barriers, then 4. edges that know which barriers they cross.
    auto bars = detectBarriers(cfg, *field, mask, minRadius);
    lap("barriers");
    g.edges = buildEdges(ctx, cfg, *field, placed.nodes, placed.nodeSpan, bars);
    lap("edges");
    g.nodes = std::move(placed.nodes);
    g.freeArea = placed.freeArea;
    g.coveredArea = placed.coveredArea;
    g.barriers = std::move(bars.barriers);
    for (uint32_t k = 0; k < g.edges.size(); ++k)
        for (uint32_t b : g.edges[k].barriers) g.barriers[b].edges.push_back(k);
    g.finalize();
    {
        // Nodes whose cylinder touches a barrier (for a step too high, the nodes on either side of it).
        NodeLocator locator(g);
        for (auto& b : g.barriers) {
            float reach = 0.5f * b.extent + float(g.cellSize);
            glm::vec3 p = b.position;
            float top = b.kind == BarrierKind::HighStep || b.kind == BarrierKind::SmallBarrier ? b.value : 0.f;
            for (uint32_t i : locator.touching(p, reach, float(cfg.stepHeight) + top)) b.nodes.push_back(i);
            std::sort(b.nodes.begin(), b.nodes.end());
        }
    }
    lap("finish");
    ctx.progress("graph", 1.0);
    ctx.debug("navigation graph: " + std::to_string(g.nodes.size()) + " nodes, " + std::to_string(g.edges.size()) +
              " edges, " + std::to_string(g.barriers.size()) + " barriers, " + std::to_string(layerCount) + " layers");
    return g;
}

} // namespace host
