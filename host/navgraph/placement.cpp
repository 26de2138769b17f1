// Node placement (greedy cylinder cover, medial axis first) and edges between overlapping cylinders.
#include "navgraph/graph_build.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace host::navgraph_detail {

/// A node claims the spans within its radius less this margin (cells; see placeNodes).
constexpr double CLAIM_MARGIN = 0.75;

std::vector<uint8_t> regionMask(const LayerField& f, double minArea) {
    uint32_t count = 0;
    const auto label = labelComponents(
        f, [&](uint32_t s) { return !f.blocked[s]; }, [](uint32_t, uint32_t, int) { return true; }, count);
    std::vector<uint32_t> size(count, 0);
    for (int32_t l : label)
        if (l >= 0) ++size[size_t(l)];
    const double cellArea = f.cell * f.cell;
    std::vector<uint8_t> mask(f.spanCount(), 0);
    for (size_t s = 0; s < mask.size(); ++s)
        mask[s] = label[s] >= 0 && double(size[size_t(label[s])]) * cellArea >= minArea;
    return mask;
}

Placement placeNodes(Context& ctx, const NavGraphConfig& cfg, const LayerField& f, const std::vector<uint8_t>& mask,
                     const std::vector<int32_t>& layers, double minRadius) {
    Placement out;
    const size_t spans = f.spanCount();
    const double cellArea = f.cell * f.cell;

    // 1. Candidates by clearance, largest first (counting sort on millimetres; ties by span index keep it stable).
    uint32_t maxKey = 0;
    size_t freeCount = 0;
    for (size_t s = 0; s < spans; ++s) {
        if (!mask[s]) continue;
        ++freeCount;
        if (double(f.clearance[s]) >= minRadius)
            maxKey = std::max(maxKey, uint32_t(std::min(f.clearance[s], 1e5f) * 1000.f));
    }
    out.freeArea = double(freeCount) * cellArea;
    std::vector<uint32_t> bucket(size_t(maxKey) + 2, 0);
    auto key = [&](size_t s) { return maxKey - uint32_t(std::min(f.clearance[s], 1e5f) * 1000.f); };
    for (size_t s = 0; s < spans; ++s)
        if (mask[s] && double(f.clearance[s]) >= minRadius) ++bucket[key(s) + 1];
    for (size_t k = 1; k < bucket.size(); ++k) bucket[k] += bucket[k - 1];
    std::vector<uint32_t> order(bucket.back());
    for (size_t s = 0; s < spans; ++s)
        if (mask[s] && double(f.clearance[s]) >= minRadius) order[bucket[key(s)]++] = uint32_t(s);
    bucket = {};

    // 2. Greedy cover. A node claims the free spans within its radius less CLAIM_MARGIN cells whose height is within
    //    half a step of its base (on stairs each tread gets its own node, so consecutive nodes differ by one riser);
    //    the next node goes on the unclaimed span of largest clearance. Claiming less than the whole cylinder makes
    //    neighbouring cylinders overlap: for neighbouring spans s, t (at most 1.42 cells apart) claimed by nodes A, B,
    //    |AB| <= (rA - 0.75) + (rB - 0.75) + 1.42 cells < rA + rB. Claiming the whole cylinder would let two large
    //    cylinders merely touch across a door, with no node in the door and no edge through it.
    //    The disk is free of obstacles by construction (its radius is the distance to the nearest one), so its spans
    //    are found row by row rather than by a flood through the links.
    std::vector<int32_t> owner(spans, -1);
    std::vector<uint8_t> inside(spans, 0);
    const float claimDz = float(0.5 * cfg.stepHeight);
    const double cell = f.cell;
    size_t covered = 0;
    for (size_t i = 0; i < order.size(); ++i) {
        const uint32_t s0 = order[i];
        if (owner[s0] >= 0) continue;
        if ((out.nodes.size() & 255) == 0) {
            if (ctx.isCancelled()) return out;
            ctx.progress("graph", 0.3 + 0.3 * double(i) / double(order.size()));
        }
        const uint32_t id = uint32_t(out.nodes.size());
        NavNode node;
        const glm::vec2 c = f.centre(s0);
        node.position = glm::vec3(c, f.z[s0]);
        node.radius = f.clearance[s0];
        node.height = float(cfg.stepHeight);
        node.surfaceId = f.surfaceId[s0];
        node.layer = layers[s0];
        out.nodes.push_back(node);
        out.nodeSpan.push_back(s0);
        const double rc = double(node.radius) / cell, rk = std::max(0.0, rc - CLAIM_MARGIN); // in cells
        const int x0 = f.cx(s0), y0 = f.cy(s0), R = int(rc);
        const float z0 = f.z[s0];
        for (int dy = -R; dy <= R; ++dy) {
            const int y = y0 + dy;
            if (y < 0 || y >= f.ny) continue;
            const double dy2 = double(dy) * double(dy);
            const int X = int(std::sqrt(std::max(0.0, rc * rc - dy2)));
            const int K = dy2 <= rk * rk ? int(std::sqrt(rk * rk - dy2)) : -1;
            const int xa = std::max(0, x0 - X), xb = std::min(f.nx - 1, x0 + X);
            const size_t row = size_t(y) * size_t(f.nx);
            for (int x = xa; x <= xb; ++x) {
                const bool claim = std::abs(x - x0) <= K;
                for (uint32_t t = f.cellStart[row + size_t(x)]; t < f.cellStart[row + size_t(x) + 1]; ++t) {
                    if (!mask[t] || std::abs(f.z[t] - z0) > claimDz) continue;
                    if (!inside[t]) inside[t] = 1, ++covered;
                    if (claim && owner[t] < 0) owner[t] = int32_t(id);
                }
            }
        }
    }
    out.coveredArea = double(covered) * cellArea;
    return out;
}

namespace {

struct Walk {
    bool ok = false;
    float minClearance = std::numeric_limits<float>::max();
    float up = 0, down = 0, stepSum = 0;
    bool stair = false;
    std::vector<uint32_t> barriers;
};

/// Walks the straight segment between two spans over the height field, column by column (4-connected, Amanatides
/// and Woo), through links only. Fails where the segment leaves the free space.
Walk walkSegment(const LayerField& f, const BarrierSet& bars, const std::vector<uint8_t>& isJumpTag, uint32_t from,
                 uint32_t to, float stairMin, float stepNoise, float stepHeight) {
    const auto& tag = bars.tag;
    std::vector<std::pair<uint32_t, uint8_t>> sides; // jump barriers met and the sides seen (bit 0 low, bit 1 high)
    Walk w;
    int x = f.cx(from), y = f.cy(from);
    const int xb = f.cx(to), yb = f.cy(to);
    const double ax = x + 0.5, ay = y + 0.5, dx = xb - x, dy = yb - y;
    const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
    const double inf = std::numeric_limits<double>::infinity();
    const double tdx = dx != 0 ? 1.0 / std::abs(dx) : inf, tdy = dy != 0 ? 1.0 / std::abs(dy) : inf;
    double tx = dx != 0 ? tdx * 0.5 : inf, ty = dy != 0 ? tdy * 0.5 : inf;
    (void)ax, (void)ay;
    uint32_t cur = from;
    // The heights met and the slope-corrected jump of each move; steps are found once the walk is done.
    thread_local std::vector<float> zs, js;
    zs.assign(1, f.z[from]);
    js.clear();
    auto add = [&](uint32_t b) {
        if (std::find(w.barriers.begin(), w.barriers.end(), b) == w.barriers.end()) w.barriers.push_back(b);
    };
    auto visit = [&](uint32_t s) {
        // Passage width from obstacle points only: unseen floor beside the segment makes it no narrower.
        w.minClearance = std::min(w.minClearance, f.wallClearance[s]);
        if (tag[s] < 0) return;
        const uint32_t b = uint32_t(tag[s]);
        // A passage or slope is met by entering it; a floor barrier or step by reaching both of its sides.
        if (!isJumpTag[b]) return add(b);
        auto it = std::find_if(sides.begin(), sides.end(), [&](const auto& p) { return p.first == b; });
        if (it == sides.end()) it = sides.insert(sides.end(), {b, uint8_t(0)});
        it->second |= uint8_t(1u << bars.side[s]);
        if (it->second == 3) add(b);
    };
    visit(cur);
    const int steps = std::abs(xb - x) + std::abs(yb - y);
    for (int i = 0; i < steps; ++i) {
        int d;
        if (tx < ty || (tx == ty && x != xb)) {
            d = sx > 0 ? 0 : 4;
            x += sx;
            tx += tdx;
        } else {
            d = sy > 0 ? 2 : 6;
            y += sy;
            ty += tdy;
        }
        int64_t nb = f.neighbour(cur, d);
        if (nb < 0 || f.blocked[size_t(nb)]) return w;
        js.push_back(f.jump(cur, uint32_t(nb), d));
        cur = uint32_t(nb);
        zs.push_back(f.z[cur]);
        visit(cur);
    }
    // A column at a riser holds both treads; the link may have led to the other one. Stepping between the two
    // spans of the target column is one more step.
    if (cur != to && f.column[cur] == f.column[to] && !f.blocked[to] && std::abs(f.z[to] - f.z[cur]) <= stepHeight) {
        js.push_back(f.z[to] - f.z[cur]);
        cur = to;
        zs.push_back(f.z[cur]);
        visit(cur);
    }
    w.ok = cur == to;
    if (!w.ok) return w;

    // Steps. A riser is smeared over a couple of columns (a column holding tread and nosing averages them): a raw
    // height change of at least `coarseStep` within `window` moves, all of one sign, is one step whatever the slope
    // estimates say (no walkable ramp rises that fast). Elsewhere consecutive slope-corrected jumps of one sign above
    // the noise are one step (thresholds, cables: a centimetre or two on a possibly sloping floor).
    const size_t moves = js.size();
    const size_t window = size_t(std::max(2, int(std::lround(0.15 / f.cell))));
    const float coarseStep = 0.06f;
    float run = 0;
    auto flush = [&] {
        if (run > 0) w.up = std::max(w.up, run);
        if (run < 0) w.down = std::max(w.down, -run);
        if (std::abs(run) >= stairMin) w.stair = true;
        w.stepSum += run;
        run = 0;
    };
    for (size_t i = 0; i < moves;) {
        // The longest one-signed raw stretch from i (moves below the noise may sit inside it), up to `window`.
        size_t end = i;
        float raw = 0;
        for (size_t k = i; k < moves && k < i + window; ++k) {
            const float dz = zs[k + 1] - zs[k];
            if (raw != 0 && std::abs(dz) >= stepNoise && (dz > 0) != (raw > 0)) break;
            if (std::abs(dz) >= stepNoise || raw != 0) {
                raw += dz;
                if (std::abs(raw) >= coarseStep) end = k + 1;
            }
        }
        if (end > i) {
            flush();
            // Extend while the change goes on in the same sense (a riser cut by two boundary columns).
            while (end < moves && std::abs(zs[end + 1] - zs[end]) >= stepNoise &&
                   ((zs[end + 1] - zs[end]) > 0) == (zs[end] - zs[i] > 0))
                ++end;
            run = zs[end] - zs[i];
            flush();
            i = end;
            continue;
        }
        const float j = js[i];
        if (std::abs(j) >= stepNoise) {
            if (run != 0 && (run > 0) != (j > 0)) flush();
            run += j;
        } else if (run != 0) {
            flush();
        }
        ++i;
    }
    flush();
    return w;
}

} // namespace

std::vector<NavEdge> buildEdges(Context& ctx, const NavGraphConfig& cfg, const LayerField& f,
                                const std::vector<NavNode>& nodes, const std::vector<uint32_t>& nodeSpan,
                                const BarrierSet& bars) {
    // 1. Candidate pairs: cylinders that overlap horizontally and vertically (bases within 1.5 step heights). A bucket
    //    grid finds them; each pair is tested once, in the bucket holding the lower corner of their boxes' overlap.
    const float B = 1.0f;
    glm::vec2 lo(std::numeric_limits<float>::max()), hi(std::numeric_limits<float>::lowest());
    for (const auto& n : nodes) {
        lo = glm::min(lo, glm::vec2(n.position) - n.radius);
        hi = glm::max(hi, glm::vec2(n.position) + n.radius);
    }
    std::vector<std::pair<uint32_t, uint32_t>> pairs;
    if (!nodes.empty()) {
        const int bx = int((hi.x - lo.x) / B) + 1, by = int((hi.y - lo.y) / B) + 1;
        std::vector<uint32_t> start(size_t(bx) * size_t(by) + 1, 0);
        auto range = [&](const NavNode& n, int& x0, int& y0, int& x1, int& y1) {
            x0 = int((n.position.x - n.radius - lo.x) / B), y0 = int((n.position.y - n.radius - lo.y) / B);
            x1 = std::min(bx - 1, int((n.position.x + n.radius - lo.x) / B));
            y1 = std::min(by - 1, int((n.position.y + n.radius - lo.y) / B));
        };
        for (const auto& n : nodes) {
            int x0, y0, x1, y1;
            range(n, x0, y0, x1, y1);
            for (int y = y0; y <= y1; ++y)
                for (int x = x0; x <= x1; ++x) ++start[size_t(y) * size_t(bx) + size_t(x) + 1];
        }
        for (size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
        std::vector<uint32_t> items(start.back());
        {
            std::vector<uint32_t> fill(start.begin(), start.end() - 1);
            for (uint32_t i = 0; i < nodes.size(); ++i) {
                int x0, y0, x1, y1;
                range(nodes[i], x0, y0, x1, y1);
                for (int y = y0; y <= y1; ++y)
                    for (int x = x0; x <= x1; ++x) items[fill[size_t(y) * size_t(bx) + size_t(x)]++] = i;
            }
        }
        // Bases within a step, widened by the half-step band each node claims (placeNodes): a node may stand on a
        // column that straddles a riser, whose span lies between the two treads, and own the tread beside it; the
        // walk below still takes every link within a step.
        const float h = float(1.5 * cfg.stepHeight);
        for (int y = 0; y < by; ++y) {
            for (int x = 0; x < bx; ++x) {
                const size_t bk = size_t(y) * size_t(bx) + size_t(x);
                for (uint32_t p = start[bk]; p < start[bk + 1]; ++p) {
                    for (uint32_t q = p + 1; q < start[bk + 1]; ++q) {
                        uint32_t i = std::min(items[p], items[q]), j = std::max(items[p], items[q]);
                        const NavNode &a = nodes[i], &b = nodes[j];
                        if (std::abs(a.position.z - b.position.z) > h) continue;
                        // The centres' offset from their columns, not from their float positions: cylinders that
                        // just touch are common, and the same pair must be decided the same way wherever the
                        // model's local origin lies.
                        const uint32_t si = nodeSpan[i], sj = nodeSpan[j];
                        const glm::vec2 e{float(double(f.cx(si) - f.cx(sj)) * f.cell),
                                          float(double(f.cy(si) - f.cy(sj)) * f.cell)};
                        float rr = a.radius + b.radius;
                        if (e.x * e.x + e.y * e.y >= rr * rr) continue;
                        float ox = std::max(a.position.x - a.radius, b.position.x - b.radius);
                        float oy = std::max(a.position.y - a.radius, b.position.y - b.radius);
                        if (std::max(0, int((ox - lo.x) / B)) != x || std::max(0, int((oy - lo.y) / B)) != y) continue;
                        pairs.emplace_back(i, j);
                    }
                }
            }
        }
    }
    ctx.progress("graph", 0.75);

    // 2. The straight walk between the centres decides the edge and gives its attributes.
    std::vector<Walk> walks(pairs.size());
    // Height changes between cells below stepNoise are surface noise, not steps.
    const float stairMin = float(cfg.stairRiserMin), stepNoise = std::max(0.004f, 3.f * bars.noise);
    std::vector<uint8_t> isJumpTag(bars.barriers.size());
    for (size_t b = 0; b < bars.barriers.size(); ++b)
        isJumpTag[b] =
            bars.barriers[b].kind == BarrierKind::SmallBarrier || bars.barriers[b].kind == BarrierKind::HighStep;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, pairs.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t k = r.begin(); k < r.end(); ++k)
            walks[k] = walkSegment(f, bars, isJumpTag, nodeSpan[pairs[k].first], nodeSpan[pairs[k].second], stairMin,
                                   stepNoise, float(cfg.stepHeight));
    });
    std::vector<NavEdge> edges;
    edges.reserve(pairs.size());
    for (size_t k = 0; k < pairs.size(); ++k) {
        if (!walks[k].ok) continue;
        const NavNode &a = nodes[pairs[k].first], &b = nodes[pairs[k].second];
        NavEdge e;
        e.a = pairs[k].first;
        e.b = pairs[k].second;
        e.length = glm::length(b.position - a.position);
        e.minClearance = walks[k].minClearance;
        e.stepUp = walks[k].up;
        e.stepDown = walks[k].down;
        const float run = glm::length(glm::vec2(b.position) - glm::vec2(a.position));
        const float rise = std::abs((b.position.z - a.position.z) - walks[k].stepSum);
        e.slope = run > 0 ? std::atan2(rise, run) : 0.f;
        e.isStair = walks[k].stair;
        e.barriers = std::move(walks[k].barriers);
        std::sort(e.barriers.begin(), e.barriers.end());
        edges.push_back(std::move(e));
    }
    std::sort(edges.begin(), edges.end(),
              [](const NavEdge& p, const NavEdge& q) { return p.a != q.a ? p.a < q.a : p.b < q.b; });
    return edges;
}

} // namespace host::navgraph_detail
