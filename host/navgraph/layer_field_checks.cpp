// The passes that flag and cut the spans of the layered height field (steps 4-6 of buildLayerField): obstacles, links,
// gradients, floor gaps, ramp sides and enclosed gaps.
#include "navgraph/layer_field_build.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>

namespace host::navgraph_detail {
namespace {

// Rad: a level surface and one that slopes along the jump between them by more than this meet at a ramp's side
// (cutRampSides); also what "level" means there. The walker takes a step steeper than 2° for a ramp step; a 1:20 ramp
// is 2.9°.
constexpr double SIDE_SLOPE = 2.0 * 3.14159265358979323846 / 180.0;
// Spans on its own side of a jump along the link, and either way along the jump, to which cutRampSides fits a surface.
constexpr int SIDE_REACH = 3;
constexpr int SIDE_SPAN = 5;
// M: the lowest ramp side cutRampSides cuts. The walker crosses smaller steps within a level step (its risers start
// at 5 cm), as it does a threshold; and a ramp seen in voxels is itself uneven by a few centimetres.
constexpr float SIDE_MIN_JUMP = 0.05f;
// M: how far the jump must clear SIDE_MIN_JUMP. A floor snapped to a 5 cm lattice (an occupancy map's cells) lies at
// two levels a lattice step apart where it sits between them, and lines fitted to the two levels meet 5.00-5.05 cm
// apart, a side of exactly SIDE_MIN_JUMP in the middle of a room.
constexpr float SIDE_JUMP_MARGIN = 0.002f;

// markFloorGaps: a point whose normal points down by more than this cosine (about 60° from the vertical) is an
// underside; one less than SLAB_DEPTH (m) below a floor is that floor's slab (concrete 0.15-0.35 m, with a suspended
// ceiling or a raised floor up to about half a metre), not the edge of a drop.
constexpr float UNDERSIDE_COS = 0.5f;
constexpr float SLAB_DEPTH = 0.6f;

/// A point's height in its column, and whether it is an underside (markFloorGaps).
struct ColumnZ {
    float z;
    bool underside;
    bool operator<(const ColumnZ& o) const { return z < o.z; }
};

} // namespace

// 4. Obstacles: any point (walk or not: a table top is an obstacle to the floor under it) standing between the
//    step height and the body height above a span. The span's obstacle point is the one of lowest index: the
//    model holds one centroid per voxel, so the obstacle points of a column are the voxels stacked in it, at one
//    spot of the wall face; keeping one is as good as their mean and needs one atomic per span, not per point.
void markObstacles(const EnvironmentModel& m, const ColumnIndex& columnOf, float step, float highStep, float body,
                   LayerField& f) {
    const size_t n = m.size(), spans = f.spanCount(), columns = size_t(f.nx) * size_t(f.ny);
    // On a lattice scan a point stands for its whole cell: what it saw lies anywhere in it. A riser's top cell holds
    // the riser up to its nosing, half a pitch under the centre, so its centre reads up to a pitch more above the tread
    // below than the riser is (a 16 cm riser at 5 cm reads 0.20 m); it is in the way only where the bottom of its cell
    // is. (Walk points on a lattice carry their surface's height already: levelLatticeWalkSurfaces.)
    const float cellLow = float(0.5 * m.latticePitch);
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
                    if (!(dz > (m.isWalk[i] ? highStep : step + cellLow) && dz <= body)) continue;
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
}

// 5c. Gaps in the floor points: a span without a link along an axis whose next column shows no point below its height
//     + body other than within a step of it (see LayerField::gapSide). All points binned by column (a counting sort),
//     each column's heights sorted. A point below is a drop only when it is not the underside of the slab the floor
//     lies on: a storey above another holds the lower storey's floor and ceiling in every column, and its unseen floor
//     (a mezzanine scanned at grazing angles) is a gap, not an edge. Beyond a real edge (a stair well, a balcony) no
//     underside lies just below the floor's level: the points below are a floor, treads or walls.
void markFloorGaps(const EnvironmentModel& m, const ColumnIndex& columnOf, float step, float body, LayerField& f) {
    const size_t n = m.size(), spans = f.spanCount(), columns = size_t(f.nx) * size_t(f.ny);
    std::vector<uint32_t> colOf(n);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 15), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) colOf[i] = columnOf(m.points[i]);
    });
    std::vector<uint32_t> start(columns + 1, 0);
    for (const uint32_t c : colOf)
        if (c != OUTSIDE) ++start[c + 1];
    for (size_t c = 0; c < columns; ++c) start[c + 1] += start[c];
    std::vector<ColumnZ> zs(start[columns]);
    {
        std::vector<uint32_t> at(start.begin(), start.end() - 1);
        for (size_t i = 0; i < n; ++i)
            if (colOf[i] != OUTSIDE) zs[at[colOf[i]]++] = {m.points[i].z, m.normals[i].z < -UNDERSIDE_COS};
    }
    colOf = {};
    tbb::parallel_for(tbb::blocked_range<size_t>(0, columns, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t c = r.begin(); c < r.end(); ++c) std::sort(zs.begin() + start[c], zs.begin() + start[c + 1]);
    });
    f.gapSide.assign(spans, 0);
    // An underside less than SLAB_DEPTH below z in column (x, y) or in the columns one further along (dx, dy) and
    // beside it across that direction.
    auto slabBeyond = [&](int x, int y, int dx, int dy, float z) {
        const int at[4][2] = {{x, y}, {x + dx, y + dy}, {x + dy, y + dx}, {x - dy, y - dx}};
        for (const auto& q : at) {
            if (q[0] < 0 || q[1] < 0 || q[0] >= f.nx || q[1] >= f.ny) continue;
            const size_t cc = size_t(q[1]) * size_t(f.nx) + size_t(q[0]);
            const auto b = zs.begin() + start[cc], e = zs.begin() + start[cc + 1];
            for (auto it = std::lower_bound(b, e, ColumnZ{z - SLAB_DEPTH, false}); it != e && it->z < z; ++it)
                if (it->underside) return true;
        }
        return false;
    };
    tbb::parallel_for(tbb::blocked_range<size_t>(0, spans, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t sp = r.begin(); sp < r.end(); ++sp) {
            for (int d = 0; d < 8; d += 2) {
                if (f.link[sp][size_t(d)] != NO_LINK) continue;
                const int xx = f.cx(uint32_t(sp)) + DX[size_t(d)], yy = f.cy(uint32_t(sp)) + DY[size_t(d)];
                if (xx < 0 || yy < 0 || xx >= f.nx || yy >= f.ny) continue;
                const size_t cc = size_t(yy) * size_t(f.nx) + size_t(xx);
                const auto b = zs.begin() + start[cc], e = zs.begin() + start[cc + 1];
                const float z = f.z[sp];
                // Nothing up to a step below (a drop, a surface seen through) but under the floor's own slab, nothing
                // from a step to a body above. The slab's underside is looked for in the next column and the three
                // beyond it (ahead and to either side, never back under the span): a coarse scan of the ceiling
                // below leaves columns without a point of it.
                const bool below = std::upper_bound(b, e, ColumnZ{z - step, false}) != b &&
                                   !slabBeyond(xx, yy, DX[size_t(d)], DY[size_t(d)], z);
                const auto up = std::upper_bound(b, e, ColumnZ{z + step, false});
                const bool wall = up != e && up->z <= z + body;
                if (!below && !wall) f.gapSide[sp] |= uint8_t(1u << (d / 2));
            }
        }
    });
}

// 5. Links: in each of the 8 neighbour columns, the span nearest in height if within the step height.
void linkSpans(float step, LayerField& f) {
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
}

// 5b. The surface gradient, checked against the heights of the linked neighbours: along each axis the median of
//     the height changes between the spans two cells either side. The walk normals alone cannot give it on a
//     stair: their PCA neighbourhood spans tread and riser, so the whole flight looks like a 30° slope and its
//     risers would be explained away. A tread next to a riser sees {0, 0, 0, riser}, median 0; a ramp sees its
//     slope four times.
void checkGradients(LayerField& f) {
    const double cell = f.cell;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, f.spanCount(), 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t sp = r.begin(); sp < r.end(); ++sp) {
            glm::vec2 g(0.f);
            for (int axis = 0; axis < 2; ++axis) {
                float dz[4];
                int count = 0;
                for (const int d : {axis * 2, axis * 2 + 4}) {
                    const float sgn = d < 4 ? 1.f : -1.f;
                    uint32_t cur = uint32_t(sp);
                    for (int k = 0; k < 2; ++k) {
                        const int64_t nb = f.neighbour(cur, d);
                        if (nb < 0) break;
                        // Inserted in order (at most four values).
                        const float x = sgn * (f.z[size_t(nb)] - f.z[cur]);
                        int at = count++;
                        for (; at > 0 && dz[at - 1] > x; --at) dz[at] = dz[at - 1];
                        dz[at] = x;
                        cur = uint32_t(nb);
                    }
                }
                float v = 0.f;
                if (count >= 3)
                    v = count % 2 ? dz[count / 2] : 0.5f * (dz[count / 2 - 1] + dz[count / 2]);
                else if (count == 2)
                    v = std::abs(dz[0]) < std::abs(dz[1]) ? dz[0] : dz[1];
                (axis == 0 ? g.x : g.y) = v / float(cell);
            }
            // Both estimates must agree on a slope: the smaller of the two where they have one sign, else none. The
            // normals keep a threshold's smeared edge flat; the heights keep a stair's treads flat.
            auto minmod = [](float p, float q) { return p * q > 0 ? (std::abs(p) < std::abs(q) ? p : q) : 0.f; };
            f.grad[sp] = glm::vec2(minmod(g.x, f.grad[sp].x), minmod(g.y, f.grad[sp].y));
        }
    });
}

// 5d. Ramp sides. A link across a height jump between a level surface and one that slopes along the jump is cut:
//     such a jump changes its height along its own length, as the open side of a ramp does (nothing at its foot, the
//     whole rise at its head). It is no step anyone takes in passing: its height depends on where it is crossed and
//     the foot beyond lands on a cross-slope; a person goes round to the ramp's foot, and where the side is lower than
//     a step it is still an edge to keep clear of. A step up onto a ramp's low end, a threshold across a ramp or a
//     kerb along a stair keep their links (the surfaces either side slope alike along the jump). Surfaces are
//     Theil-Sen lines fitted to the heights of linked spans: along the link, SIDE_REACH spans on each one's own side
//     of the jump; along the jump, SIDE_SPAN either way. The span gradients will not do on a ramp seen in voxels: its
//     heights come in plateaus where columns without walk points of their own were filled, so neighbouring spans
//     read its slope or none. The jump is the gap between the two lines along the link, at least SIDE_MIN_JUMP (and
//     barrierMin). Where a column holds both sides of the edge (its span averages floor and ramp) the jump is also
//     measured over two cells, and the link of the two with the larger height change is cut; a link beside a cut one
//     that climbs the same rise is cut with it, so that the side has no gap a walk slips through. Only the four axis
//     links are cut: the graph's walks, layers and clearance seeds go through those.
void cutRampSides(float barrierMin, LayerField& f) {
    const float rate = float(std::tan(SIDE_SLOPE)), cell = float(f.cell), minJump = std::max(barrierMin, SIDE_MIN_JUMP);
    const size_t spans = f.spanCount();
    // A line fitted to the heights of `back` linked spans behind span t (along e + 4), t and `ahead` in front, along
    // axis direction e: Theil-Sen (the median of the pairwise slopes, then the median intercept), robust to the
    // plateaus. Its rise per metre and its height at t; false where the links end sooner or the heights are no line.
    struct Line {
        float slope = 0, z = 0;
    };
    auto fit = [&](uint32_t t, int e, int back, int ahead, Line& out) {
        std::array<float, 2 * SIDE_SPAN + 1> zs{};
        std::array<float, SIDE_SPAN*(2 * SIDE_SPAN + 1)> pairs{};
        int behind = 0;
        uint32_t cur = t;
        std::array<uint32_t, SIDE_SPAN> path;
        for (int k = 0; k < back; ++k) {
            const int64_t nb = f.neighbour(cur, (e + 4) % 8);
            if (nb < 0) break;
            cur = uint32_t(nb);
            path[size_t(behind++)] = cur;
        }
        int n = 0;
        for (int k = behind - 1; k >= 0; --k) zs[size_t(n++)] = f.z[path[size_t(k)]]; // farthest behind first
        zs[size_t(n++)] = f.z[t];
        cur = t;
        for (int k = 0; k < ahead; ++k) {
            const int64_t nb = f.neighbour(cur, e);
            if (nb < 0) break;
            cur = uint32_t(nb);
            zs[size_t(n++)] = f.z[cur];
        }
        // Only a whole run: near a wall, or in a corner where a riser meets a stair's side wall, spans mix surfaces.
        if (n != back + ahead + 1) return false;
        size_t m = 0;
        for (int i = 0; i < n; ++i)
            for (int j = i + 1; j < n; ++j) pairs[m++] = (zs[size_t(j)] - zs[size_t(i)]) / float(j - i);
        std::nth_element(pairs.begin(), pairs.begin() + long(m / 2), pairs.begin() + long(m));
        const float perCell = pairs[m / 2];
        for (int i = 0; i < n; ++i) zs[size_t(i)] -= perCell * float(i - behind);
        std::array<float, 2 * SIDE_SPAN + 1> res = zs;
        std::nth_element(zs.begin(), zs.begin() + n / 2, zs.begin() + n);
        out = {perCell / cell, zs[size_t(n / 2)]};
        // One surface: all heights but a fifth within minJump of the line (a ramp's plateaus are a few centimetres,
        // and a side's own row mixes in a span of the floor here and there; a run that crosses a riser or a side into
        // another surface is no line).
        int off = 0;
        for (int i = 0; i < n; ++i) off += std::abs(res[size_t(i)] - out.z) >= minJump;
        return off <= n / 5;
    };
    // Whether the jump from span s to span t, `cells` columns on in axis direction d, is a ramp side: the two
    // surfaces, each fitted on its own side of the gap along d, meet at its middle at heights minJump apart or more,
    // their slopes along the jump (fitted across d) differ by `rate` or more, and one of them is level.
    auto isSide = [&](uint32_t s, uint32_t t, int d, int cells) {
        Line ls, lt;
        if (!fit(s, d, SIDE_REACH, 0, ls) || !fit(t, d, 0, SIDE_REACH, lt)) return false;
        const float half = 0.5f * float(cells) * cell;
        if (!(std::abs((lt.z - lt.slope * half) - (ls.z + ls.slope * half)) >= minJump + SIDE_JUMP_MARGIN))
            return false;
        const int e = (d + 2) % 8;
        Line es, et;
        if (!fit(s, e, SIDE_SPAN, SIDE_SPAN, es) || !fit(t, e, SIDE_SPAN, SIDE_SPAN, et)) return false;
        // One side is level (its slopes along and across the jump under `rate`): the floor beside the ramp. Inside a
        // ramp seen in voxels the heights down its fall line come in plateaus a few centimetres apart and its cross
        // slope is noise; neither side is level there.
        const bool sLevel = std::abs(es.slope) < rate && std::abs(ls.slope) < rate;
        const bool tLevel = std::abs(et.slope) < rate && std::abs(lt.slope) < rate;
        if (!(std::abs(et.slope - es.slope) >= rate && (sLevel || tLevel))) return false;
        // The sloping side is a surface, not a strip one column wide whose heights happen to rise along it (a door
        // threshold seen in part by its columns): the next span away from the jump slopes alike.
        const uint32_t slopeSide = tLevel ? s : t;
        const int64_t beyond = f.neighbour(slopeSide, tLevel ? (d + 4) % 8 : d);
        Line eb;
        if (beyond < 0 || !fit(uint32_t(beyond), e, SIDE_SPAN, SIDE_SPAN, eb)) return false;
        const Line& near = tLevel ? es : et;
        const Line& level = tLevel ? et : es;
        return std::abs(eb.slope - level.slope) >= rate && (eb.slope > level.slope) == (near.slope > level.slope);
    };
    std::vector<uint8_t> cut(spans, 0); // bit d: cut the link of span s in direction d
    tbb::parallel_for(tbb::blocked_range<size_t>(0, spans, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t s = r.begin(); s < r.end(); ++s) {
            for (int d = 0; d < 8; d += 2) {
                const int64_t nb = f.neighbour(uint32_t(s), d);
                if (nb < 0) continue;
                const float j1 = f.z[size_t(nb)] - f.z[s];
                // Cheap screen: a jump of minJump shows as half of it at least over one cell, or over two.
                if (std::abs(j1) >= 0.5f * minJump && isSide(uint32_t(s), uint32_t(nb), d, 1)) {
                    cut[s] |= uint8_t(1u << d);
                    continue;
                }
                const int64_t n2 = f.neighbour(uint32_t(nb), d);
                if (n2 < 0) continue;
                const float j2 = f.z[size_t(n2)] - f.z[size_t(nb)];
                if (std::abs(j1) >= std::abs(j2) && std::abs(j1 + j2) >= 0.5f * minJump &&
                    isSide(uint32_t(s), uint32_t(n2), d, 2))
                    cut[s] |= uint8_t(1u << d);
            }
        }
    });
    // A side smeared over two columns (two spans between floor and ramp that average both) can escape the test in a
    // column here and there; the link beside a cut one that crosses the same rise (minJump within two cells, the same
    // way up) is cut with it, so that the side has no gap a walk slips through.
    const std::vector<uint8_t> found = cut;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, spans, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t s = r.begin(); s < r.end(); ++s) {
            for (int d = 0; d < 8; d += 2) {
                if (cut[s] >> d & 1) continue;
                bool besideCut = false;
                for (const int e : {(d + 2) % 8, (d + 6) % 8}) {
                    const int64_t side = f.neighbour(uint32_t(s), e);
                    besideCut = besideCut || (side >= 0 && (found[size_t(side)] >> d & 1));
                }
                if (!besideCut) continue;
                const int64_t nb = f.neighbour(uint32_t(s), d);
                if (nb < 0) continue;
                const int64_t n2 = f.neighbour(uint32_t(nb), d);
                const float j1 = f.z[size_t(nb)] - f.z[s];
                const float j2 = n2 < 0 ? 0.f : f.z[size_t(n2)] - f.z[size_t(nb)];
                const float rise = std::abs(j1 + j2) > std::abs(j1) ? j1 + j2 : j1;
                if (std::abs(rise) < minJump || std::abs(j1) < std::abs(j2)) continue;
                for (const int e : {(d + 2) % 8, (d + 6) % 8}) {
                    const int64_t side = f.neighbour(uint32_t(s), e);
                    if (side < 0 || !(found[size_t(side)] >> d & 1)) continue;
                    const int64_t sn = f.neighbour(uint32_t(side), d);
                    if (sn < 0 || (f.z[size_t(sn)] - f.z[size_t(side)] > 0) != (rise > 0)) continue;
                    cut[s] |= uint8_t(1u << d);
                }
            }
        }
    });
    for (size_t s = 0; s < spans; ++s) {
        if (!cut[s]) continue;
        for (int d = 0; d < 8; d += 2) {
            if (!(cut[s] >> d & 1)) continue;
            const int64_t nb = f.neighbour(uint32_t(s), d);
            if (nb < 0) continue; // already cut from the other side
            f.link[s][size_t(d)] = NO_LINK;
            f.link[size_t(nb)][size_t((d + 4) % 8)] = NO_LINK;
        }
    }
}

// 6. Free spans enclosed along x or y by obstacles less than maxHoleWidth apart are closed: the hidden core of a
//    wall or a pillar (the scan sees a wall's faces, never its inside, and the hole fill spans it), the floor under
//    a table whose top the scan saw in lines with gaps between them, a gap no one fits through. A span open on one
//    side of each axis stays floor: the shadow of a threshold beside a door jamb, the blind spot under a scanner
//    by a wall.
void closeEnclosedGaps(double maxHoleWidth, LayerField& f) {
    const size_t spans = f.spanCount();
    const int gapReach = std::max(1, int(std::floor(maxHoleWidth / f.cell + 1e-9)));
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
}

} // namespace host::navgraph_detail
