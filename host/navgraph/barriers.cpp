// Barriers on the height field: floor barriers and steps (height jumps), steep slopes, and narrow passages.
#include "navgraph/graph_build.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace host::navgraph_detail {
namespace {

struct Jump {
    uint32_t low, high; // spans on either side
    int64_t mid;        // the span between them for a two-cell jump (a column averaging both sides), else -1
    int dir;            // direction from low to high
    bool isHigh;        // beyond the step height (no link)
};

struct UnionFind {
    std::vector<uint32_t> parent;
    explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
    uint32_t find(uint32_t a) {
        while (parent[a] != a) a = parent[a] = parent[parent[a]];
        return a;
    }
    void unite(uint32_t a, uint32_t b) { parent[find(a)] = find(b); }
};

float median(std::vector<float> v) {
    if (v.empty()) return 0;
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    return v[v.size() / 2];
}

/// Height of a jump from the surfaces up to three cells away on either side, so that a column averaging both sides
/// of the edge does not halve it and noise is damped: on each side, the median of the cells on that side of the
/// mid-level (a strip one cell wide still counts its one cell).
float jumpHeight(const LayerField& f, const Jump& j) {
    const float midLevel = 0.5f * (f.z[j.low] + f.z[j.high]);
    auto side = [&](uint32_t s0, int d, bool high) {
        std::vector<float> zs{f.z[s0]};
        int64_t s = s0;
        for (int k = 0; k < 2; ++k) {
            s = f.neighbour(uint32_t(s), d);
            if (s < 0 || f.blocked[size_t(s)]) break;
            if ((f.z[size_t(s)] > midLevel) == high) zs.push_back(f.z[size_t(s)]);
        }
        return median(zs);
    };
    return side(j.high, j.dir, true) - side(j.low, (j.dir + 4) % 8, false);
}

} // namespace

float jumpNoise(const LayerField& f, const std::vector<uint8_t>& mask) {
    // The spread of height changes between neighbours on walk surfaces (robust: 1.4826 × median absolute jump), over
    // one cell and over two (where the slope predicted from noisy normals weighs twice); the larger. On a clean model
    // it is near 0, on a noisy scan it sets how small a step can be told from noise.
    std::vector<float> one, two;
    const size_t stride = std::max<size_t>(1, f.spanCount() / 200000);
    for (size_t s = 0; s < f.spanCount(); s += stride) {
        if (!mask[s]) continue;
        int64_t nb = f.neighbour(uint32_t(s), 0);
        if (nb < 0 || !mask[size_t(nb)]) continue;
        one.push_back(std::abs(f.jump(uint32_t(s), uint32_t(nb), 0)));
        int64_t n2 = f.neighbour(uint32_t(nb), 0);
        if (n2 < 0 || !mask[size_t(n2)]) continue;
        const float g = 0.5f * (f.grad[s].x + f.grad[size_t(n2)].x);
        two.push_back(std::abs(f.z[size_t(n2)] - f.z[s] - 2.f * float(f.cell) * g));
    }
    return 1.4826f * std::max(median(std::move(one)), median(std::move(two)));
}

namespace {

void addJumpBarriers(const NavGraphConfig& cfg, const LayerField& f, const std::vector<uint8_t>& mask, float noise,
                     BarrierSet& out) {
    const float detect = std::max(float(0.6 * cfg.barrierMinHeight), 4.f * noise);
    const float step = float(cfg.stepHeight), highMax = float(cfg.highStepMax);
    // Per block of spans in parallel, then joined in block order: the same list as one pass in span order.
    constexpr uint32_t BLOCK = 16384;
    const uint32_t spans = uint32_t(f.spanCount());
    std::vector<std::vector<Jump>> blockJumps((spans + BLOCK - 1) / BLOCK);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, blockJumps.size()), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t blk = r.begin(); blk < r.end(); ++blk) {
            std::vector<Jump>& jumps = blockJumps[blk];
            for (uint32_t s = uint32_t(blk) * BLOCK; s < std::min(spans, uint32_t(blk + 1) * BLOCK); ++s) {
                if (!mask[s]) continue;
                for (int d = 0; d < 4; d += 2) {
                    int64_t nb = f.neighbour(s, d);
                    if (nb >= 0) {
                        if (!mask[size_t(nb)]) continue;
                        // Over one cell, and over two (where the middle column holds both sides of the edge).
                        const float j1 = f.jump(s, uint32_t(nb), d);
                        if (std::abs(j1) >= detect) {
                            if (j1 > 0)
                                jumps.push_back({s, uint32_t(nb), -1, d, false});
                            else
                                jumps.push_back({uint32_t(nb), s, -1, d + 4, false});
                        }
                        int64_t n2 = f.neighbour(uint32_t(nb), d);
                        if (n2 < 0 || !mask[size_t(n2)]) continue;
                        const glm::vec2 g = 0.5f * (f.grad[s] + f.grad[size_t(n2)]);
                        const float j2 =
                            f.z[size_t(n2)] - f.z[s] -
                            2.f * float(f.cell) * (g.x * float(DX[size_t(d)]) + g.y * float(DY[size_t(d)]));
                        if (std::abs(j2) >= detect && std::abs(j2) <= step) {
                            if (j2 > 0)
                                jumps.push_back({s, uint32_t(n2), nb, d, false});
                            else
                                jumps.push_back({uint32_t(n2), s, nb, d + 4, false});
                        }
                        continue;
                    }
                    // No link: is there a free surface beyond the step height but low enough to be a step?
                    int x = f.cx(s) + DX[size_t(d)], y = f.cy(s) + DY[size_t(d)];
                    if (x >= f.nx || y >= f.ny) continue;
                    size_t c = size_t(y) * size_t(f.nx) + size_t(x);
                    for (uint32_t t = f.cellStart[c]; t < f.cellStart[c + 1]; ++t) {
                        float dz = f.z[t] - f.z[s];
                        if (!mask[t] || std::abs(dz) <= step || std::abs(dz) > highMax) continue;
                        if (dz > 0)
                            jumps.push_back({s, t, -1, d, true});
                        else
                            jumps.push_back({t, s, -1, d + 4, true});
                        break;
                    }
                }
            }
        }
    });
    std::vector<Jump> jumps;
    for (auto& b : blockJumps) jumps.insert(jumps.end(), b.begin(), b.end());
    if (jumps.empty()) return;

    // Jumps closer than mergeDist whose low sides are within half a step height are one barrier (both edges of a
    // threshold strip, a cable).
    const double mergeDist = 0.3; // m: both edges of a threshold up to 0.3 m deep; stair risers differ in height
    const int R = std::max(1, int(std::ceil(mergeDist / f.cell)));
    // The jumps by the column of their low side (in jump order within a column): the columns of one row within R
    // of a jump are one run of that order, found by binary search.
    std::vector<uint32_t> byColumn(jumps.size());
    std::iota(byColumn.begin(), byColumn.end(), 0u);
    std::stable_sort(byColumn.begin(), byColumn.end(),
                     [&](uint32_t a, uint32_t b) { return f.column[jumps[a].low] < f.column[jumps[b].low]; });
    std::vector<uint32_t> columnOf(jumps.size());
    for (size_t p = 0; p < byColumn.size(); ++p) columnOf[p] = f.column[jumps[byColumn[p]].low];
    UnionFind uf(jumps.size());
    for (uint32_t i = 0; i < jumps.size(); ++i) {
        const int x = f.cx(jumps[i].low), y = f.cy(jumps[i].low);
        for (int yy = std::max(0, y - R); yy <= std::min(f.ny - 1, y + R); ++yy) {
            const uint32_t row = uint32_t(yy) * uint32_t(f.nx);
            const auto first = std::lower_bound(columnOf.begin(), columnOf.end(), row + uint32_t(std::max(0, x - R)));
            const auto last = std::upper_bound(first, columnOf.end(), row + uint32_t(std::min(f.nx - 1, x + R)));
            for (auto p = first; p != last; ++p) {
                const uint32_t k = byColumn[size_t(p - columnOf.begin())];
                if (k <= i || jumps[k].isHigh != jumps[i].isHigh) continue;
                if (std::abs(f.z[jumps[k].low] - f.z[jumps[i].low]) > 0.5f * step) continue;
                uf.unite(i, k);
            }
        }
    }
    std::unordered_map<uint32_t, std::vector<uint32_t>> clusters;
    for (uint32_t i = 0; i < jumps.size(); ++i) clusters[uf.find(i)].push_back(i);
    std::vector<std::vector<uint32_t>> ordered;
    for (auto& [root, members] : clusters) ordered.push_back(std::move(members));
    std::sort(ordered.begin(), ordered.end(), [](const auto& a, const auto& b) { return a.front() < b.front(); });

    // A barrier spans at least a few cells; a lone jump is noise or a scan artefact.
    const size_t minJumps = 3;
    for (const auto& members : ordered) {
        if (members.size() < minJumps) continue;
        std::vector<float> heights, lows;
        glm::vec2 sum(0.f), lo(1e30f), hi(-1e30f);
        for (uint32_t i : members) {
            heights.push_back(jumps[i].isHigh ? f.z[jumps[i].high] - f.z[jumps[i].low] : jumpHeight(f, jumps[i]));
            lows.push_back(f.z[jumps[i].low]);
            glm::vec2 mid = 0.5f * (f.centre(jumps[i].low) + f.centre(jumps[i].high));
            sum += mid;
            lo = glm::min(lo, mid);
            hi = glm::max(hi, mid);
        }
        const float h = median(heights);
        Barrier b;
        if (h < float(cfg.barrierMinHeight)) continue;
        b.kind = h > step ? BarrierKind::HighStep : BarrierKind::SmallBarrier;
        b.value = h;
        b.position = glm::vec3(sum / float(members.size()), median(lows));
        b.extent = glm::length(hi - lo) + float(f.cell);
        const int32_t id = int32_t(out.barriers.size());
        out.barriers.push_back(b);
        // Sides: an edge crosses the barrier when its walk visits both.
        auto mark = [&](uint32_t s, uint8_t side) {
            if (out.tag[s] >= 0) return;
            out.tag[s] = id;
            out.side[s] = side;
        };
        for (uint32_t i : members) {
            const Jump& j = jumps[i];
            mark(j.low, 0);
            mark(j.high, 1);
            if (j.mid >= 0) mark(uint32_t(j.mid), f.z[size_t(j.mid)] > 0.5f * (f.z[j.low] + f.z[j.high]) ? 1 : 0);
        }
    }
}

void addSlopeBarriers(const NavGraphConfig& cfg, const LayerField& f, const std::vector<uint8_t>& mask,
                      BarrierSet& out) {
    const float limit = float(std::tan(cfg.slopeLimit));
    auto steep = [&](uint32_t s) { return mask[s] && glm::length(f.grad[s]) > limit; };
    std::vector<uint8_t> seen(f.spanCount(), 0);
    std::vector<uint32_t> members, stack;
    for (uint32_t s0 = 0; s0 < f.spanCount(); ++s0) {
        if (seen[s0] || !steep(s0)) continue;
        members.clear();
        stack.assign(1, s0);
        seen[s0] = 1;
        while (!stack.empty()) {
            uint32_t s = stack.back();
            stack.pop_back();
            members.push_back(s);
            for (int d = 0; d < 8; ++d) {
                int64_t nb = f.neighbour(s, d);
                if (nb < 0 || seen[size_t(nb)] || !steep(uint32_t(nb))) continue;
                seen[size_t(nb)] = 1;
                stack.push_back(uint32_t(nb));
            }
        }
        if (double(members.size()) * f.cell * f.cell < cfg.slopeMinArea) continue;
        std::vector<float> angles;
        glm::vec3 sum(0.f);
        glm::vec2 lo(1e30f), hi(-1e30f);
        for (uint32_t s : members) {
            angles.push_back(std::atan(glm::length(f.grad[s])));
            sum += glm::vec3(f.centre(s), f.z[s]);
            lo = glm::min(lo, f.centre(s));
            hi = glm::max(hi, f.centre(s));
        }
        Barrier b;
        b.kind = BarrierKind::SteepSlope;
        b.value = median(angles);
        b.position = sum / float(members.size());
        b.extent = glm::length(hi - lo) + float(f.cell);
        const int32_t id = int32_t(out.barriers.size());
        out.barriers.push_back(b);
        for (uint32_t s : members)
            if (out.tag[s] < 0) out.tag[s] = id;
    }
}

/// Narrow passages: stretches of the medial ridge of the clearance where a body of the width limit does not fit,
/// that join the space where it does fit at two ends (a corner's ridge touches it at one end only). The clearance to
/// obstacle points (LayerField::wallClearance): a gap in the floor points narrows no passage.
void addPassageBarriers(const NavGraphConfig& cfg, const LayerField& f, const std::vector<uint8_t>& mask,
                        double minRadius, BarrierSet& out) {
    const size_t spans = f.spanCount();
    const float half = float(0.5 * cfg.minPassageWidth);
    const float cell = float(f.cell);
    auto wide = [&](size_t s) { return mask[s] && f.wallClearance[s] >= half; };
    // Ridge spans: clearance not below either neighbour of some opposite pair and clearly above one of them.
    std::vector<float> width(spans, 0.f);
    std::vector<uint8_t> ridge(spans, 0);
    for (uint32_t s = 0; s < spans; ++s) {
        if (!mask[s] || f.wallClearance[s] >= half || f.wallClearance[s] < float(minRadius)) continue;
        const float r = f.wallClearance[s];
        for (int d = 0; d < 4; ++d) {
            int64_t n1 = f.neighbour(s, d), n2 = f.neighbour(s, d + 4);
            float r1 = n1 >= 0 ? f.wallClearance[size_t(n1)] : 0.f, r2 = n2 >= 0 ? f.wallClearance[size_t(n2)] : 0.f;
            const float len = (d & 1) ? cell * 1.41421356f : cell;
            if (r < r1 - 0.1f * cell || r < r2 - 0.1f * cell || r < std::min(r1, r2) + 0.5f * len) continue;
            // Width across: the widest pair among the nearest obstacle points of the span and its two neighbours.
            glm::vec2 p0 = f.wallSite[s], p1 = n1 >= 0 ? f.wallSite[size_t(n1)] : p0,
                      p2 = n2 >= 0 ? f.wallSite[size_t(n2)] : p0;
            float wdt = std::max({glm::length(p0 - p1), glm::length(p0 - p2), glm::length(p1 - p2)});
            wdt = std::clamp(wdt, 2.f * r, 2.f * r + 2.f * cell);
            ridge[s] = 1;
            width[s] = std::max(width[s], wdt);
        }
    }
    // Labels of the wide space.
    uint32_t wideCount = 0;
    const auto wideLabel = labelComponents(
        f, [&](uint32_t s) { return wide(s); }, [](uint32_t, uint32_t, int) { return true; }, wideCount);
    std::vector<uint32_t> stack;
    // Ridge components and where they touch the wide space (within a few cells through narrow free space).
    const int depth = 3;
    std::vector<uint8_t> seen(spans, 0);
    std::vector<uint32_t> comp, frontier, next;
    std::vector<uint32_t> touched(spans, 0);
    uint32_t stampId = 0;
    for (uint32_t s0 = 0; s0 < spans; ++s0) {
        if (!ridge[s0] || seen[s0]) continue;
        comp.clear();
        stack.assign(1, s0);
        seen[s0] = 1;
        while (!stack.empty()) {
            uint32_t s = stack.back();
            stack.pop_back();
            comp.push_back(s);
            for (int d = 0; d < 8; ++d) {
                int64_t nb = f.neighbour(s, d);
                if (nb < 0 || !ridge[size_t(nb)] || seen[size_t(nb)]) continue;
                seen[size_t(nb)] = 1;
                stack.push_back(uint32_t(nb));
            }
        }
        ++stampId;
        frontier = comp;
        for (uint32_t s : comp) touched[s] = stampId;
        glm::vec2 clo(1e30f), chi(-1e30f);
        bool contact = false;
        for (int k = 0; k < depth && !frontier.empty(); ++k) {
            next.clear();
            for (uint32_t s : frontier) {
                for (int d = 0; d < 8; ++d) {
                    int64_t nb = f.neighbour(s, d);
                    if (nb < 0 || !mask[size_t(nb)] || touched[size_t(nb)] == stampId) continue;
                    touched[size_t(nb)] = stampId;
                    if (wideLabel[size_t(nb)] >= 0) {
                        contact = true;
                        clo = glm::min(clo, f.centre(uint32_t(nb)));
                        chi = glm::max(chi, f.centre(uint32_t(nb)));
                    } else {
                        next.push_back(uint32_t(nb));
                    }
                }
            }
            std::swap(frontier, next);
        }
        const float spread = contact ? glm::length(chi - clo) : 0.f;
        if (spread <= std::max(2.f * float(depth + 1) * cell, 0.25f)) continue;
        uint32_t narrowest = comp.front();
        glm::vec2 lo(1e30f), hi(-1e30f);
        for (uint32_t s : comp) {
            if (width[s] < width[narrowest]) narrowest = s;
            lo = glm::min(lo, f.centre(s));
            hi = glm::max(hi, f.centre(s));
        }
        Barrier b;
        b.kind = BarrierKind::NarrowPassage;
        b.value = width[narrowest];
        b.position = glm::vec3(f.centre(narrowest), f.z[narrowest]);
        b.extent = glm::length(hi - lo) + cell;
        const int32_t id = int32_t(out.barriers.size());
        out.barriers.push_back(b);
        // Tag the ridge and its narrow neighbours so that every edge through the passage meets the tag.
        for (uint32_t s : comp) {
            if (out.tag[s] < 0) out.tag[s] = id;
            for (int d = 0; d < 8; ++d) {
                int64_t nb = f.neighbour(s, d);
                if (nb >= 0 && mask[size_t(nb)] && !wide(size_t(nb)) && out.tag[size_t(nb)] < 0)
                    out.tag[size_t(nb)] = id;
            }
        }
    }
}

} // namespace

BarrierSet detectBarriers(const NavGraphConfig& cfg, const LayerField& f, const std::vector<uint8_t>& mask,
                          double minRadius) {
    BarrierSet out;
    out.tag.assign(f.spanCount(), -1);
    out.side.assign(f.spanCount(), 0);
    out.noise = jumpNoise(f, mask);
    addJumpBarriers(cfg, f, mask, out.noise, out);
    addPassageBarriers(cfg, f, mask, minRadius, out);
    addSlopeBarriers(cfg, f, mask, out);
    return out;
}

} // namespace host::navgraph_detail
