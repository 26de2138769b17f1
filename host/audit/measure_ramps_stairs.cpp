// Ramps (planes fitted to regions of tilted walk points) and stairs (the walk heights and riser faces along the
// graph's stair edges), measured from the model's points.
#include "audit/measure.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace host::audit_detail {

namespace {

constexpr double DEG = 3.14159265358979323846 / 180.0;

double median(std::vector<double> v) {
    if (v.empty()) return std::nan("");
    std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
    return v[v.size() / 2];
}

/// Least-squares plane z = a x + b y + c through the points (relative to `c0` for conditioning).
glm::dvec3 fitPlane(const EnvironmentModel& model, const std::vector<uint32_t>& idx, glm::dvec2 c0) {
    double sxx = 0, sxy = 0, syy = 0, sx = 0, sy = 0, sz = 0, sxz = 0, syz = 0, n = 0;
    for (uint32_t i : idx) {
        const double x = double(model.points[i].x) - c0.x, y = double(model.points[i].y) - c0.y,
                     z = double(model.points[i].z);
        sxx += x * x, sxy += x * y, syy += y * y, sx += x, sy += y, sz += z, sxz += x * z, syz += y * z, n += 1;
    }
    // Normal equations [sxx sxy sx; sxy syy sy; sx sy n] (a b c) = (sxz syz sz), by Cramer's rule.
    auto det3 = [](double a, double b, double c, double d, double e, double f, double g, double h, double i) {
        return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
    };
    const double d = det3(sxx, sxy, sx, sxy, syy, sy, sx, sy, n);
    if (std::abs(d) < 1e-12) return {0, 0, n > 0 ? sz / n : 0};
    const double a = det3(sxz, sxy, sx, syz, syy, sy, sz, sy, n) / d;
    const double b = det3(sxx, sxz, sx, sxy, syz, sy, sx, sz, n) / d;
    const double c = det3(sxx, sxy, sxz, sxy, syy, syz, sx, sy, sz) / d;
    return {a, b, c};
}

/// Median height of the walk points within `r` of p (plan) and within `dz` of `zNear`; NaN when none.
double floorNear(const EnvironmentModel& model, const PlanGrid& grid, glm::dvec2 p, double r, double zNear, double dz) {
    std::vector<double> z;
    grid.forNear(p, r, [&](uint32_t i) {
        const glm::dvec3 q(model.points[i]);
        if (model.isWalk[i] && glm::length(glm::dvec2(q.x, q.y) - p) <= r && std::abs(q.z - zNear) <= dz)
            z.push_back(q.z);
    });
    return median(z);
}

/// How far level floor at height z goes on from p along dir (m, in 0.1 m steps, at most `cap`); a gap of up to
/// 0.3 m without points (a sparse scan) does not end it.
double levelRun(const EnvironmentModel& model, const PlanGrid& grid, glm::dvec2 p, glm::dvec2 dir, double z,
                double cap) {
    double d = 0, probe = 0;
    while (probe < cap && probe - d <= 0.3) {
        probe += 0.1;
        if (!std::isnan(floorNear(model, grid, p + dir * probe, 0.15, z, 0.03))) d = probe;
    }
    return std::min(d, cap);
}

} // namespace

std::vector<Ramp> findRamps(const AuditConfig& cfg, const EnvironmentModel& model, const PlanGrid& grid) {
    // 1. Tilted walk points by 0.2 m plan cell (coarser than the voxel: a sparse scan samples a ramp every 10-20 cm,
    //    and a ramp is metres long), with each cell's mean height.
    const double cosTilt = std::cos(cfg.rampMinTiltDeg * DEG), cosMax = std::cos(model.maxSlopeDeg * DEG);
    const double cc = 0.2;
    const int cx = int(double(grid.nx) * grid.cell / cc) + 1, cy = int(double(grid.ny) * grid.cell / cc) + 1;
    const size_t nCells = size_t(cx) * size_t(cy);
    std::vector<std::vector<uint32_t>> cellPoints(nCells);
    std::vector<double> zSum(nCells, 0);
    for (size_t i = 0; i < model.size(); ++i) {
        const double nz = double(model.normals[i].z);
        if (!model.isWalk[i] || nz > cosTilt || nz < cosMax) continue;
        const glm::dvec3 p(model.points[i]);
        const int x = int((p.x - grid.lo.x) / cc), y = int((p.y - grid.lo.y) / cc);
        if (x < 0 || y < 0 || x >= cx || y >= cy) continue;
        const size_t k = size_t(y) * size_t(cx) + size_t(x);
        cellPoints[k].push_back(uint32_t(i));
        zSum[k] += p.z;
    }
    auto meanZ = [&](size_t k) { return zSum[k] / double(cellPoints[k].size()); };
    auto centreOf = [&](size_t k) {
        return grid.lo + glm::dvec2(double(k % size_t(cx)) + 0.5, double(k / size_t(cx)) + 0.5) * cc;
    };
    // 2. Regions of such cells (neighbours within two cells and 0.15 m in height: a gap in a sparse scan's lines does
    //    not split a ramp).
    std::vector<int32_t> region(nCells, -1);
    std::vector<Ramp> out;
    for (size_t s = 0; s < nCells; ++s) {
        if (cellPoints[s].empty() || region[s] >= 0) continue;
        std::vector<size_t> stack{s}, member;
        region[s] = int32_t(s);
        while (!stack.empty()) {
            const size_t k = stack.back();
            stack.pop_back();
            member.push_back(k);
            const int x0 = int(k % size_t(cx)), y0 = int(k / size_t(cx));
            for (int dy = -2; dy <= 2; ++dy)
                for (int dx = -2; dx <= 2; ++dx) {
                    const int x = x0 + dx, y = y0 + dy;
                    if (x < 0 || y < 0 || x >= cx || y >= cy) continue;
                    const size_t q = size_t(y) * size_t(cx) + size_t(x);
                    if (cellPoints[q].empty() || region[q] >= 0 || std::abs(meanZ(q) - meanZ(k)) > 0.15) continue;
                    region[q] = int32_t(s);
                    stack.push_back(q);
                }
        }
        if (double(member.size()) * cc * cc < cfg.rampMinArea) continue;
        // 3. The plane through the region's tilted walk points (a second fit without 2 cm outliers), its axis.
        std::vector<uint32_t> idx;
        glm::dvec2 c(0);
        for (size_t k : member) {
            c += centreOf(k);
            idx.insert(idx.end(), cellPoints[k].begin(), cellPoints[k].end());
        }
        c /= double(member.size());
        glm::dvec3 pl = fitPlane(model, idx, c);
        std::vector<uint32_t> kept;
        for (uint32_t i : idx) {
            const glm::dvec3 p(model.points[i]);
            if (std::abs(p.z - (pl.x * (p.x - c.x) + pl.y * (p.y - c.y) + pl.z)) < 0.02) kept.push_back(i);
        }
        if (kept.size() < 20) continue;
        pl = fitPlane(model, kept, c);
        const glm::dvec2 g(pl.x, pl.y);
        if (glm::length(g) < std::tan(0.5 * cfg.rampMinTiltDeg * DEG)) continue;
        Ramp r;
        r.points = kept.size();
        // The running axis: the region's long axis where it is elongated, else the gradient; uphill.
        double sxx = 0, sxy = 0, syy = 0;
        for (size_t k : member) {
            const glm::dvec2 d = centreOf(k) - c;
            sxx += d.x * d.x, sxy += d.x * d.y, syy += d.y * d.y;
        }
        const double angle = 0.5 * std::atan2(2 * sxy, sxx - syy);
        glm::dvec2 axis(std::cos(angle), std::sin(angle));
        const double l1 = 0.5 * (sxx + syy) + std::sqrt(0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy);
        const double l2 = sxx + syy - l1;
        if (l1 < 1.7 * std::max(l2, 1e-12) || std::abs(glm::dot(glm::normalize(g), axis)) < 0.5)
            axis = glm::normalize(g);
        if (glm::dot(g, axis) < 0) axis = -axis;
        const glm::dvec2 perp(-axis.y, axis.x);
        r.axis = axis;
        r.slope = glm::dot(g, axis);
        r.crossSlope = std::abs(glm::dot(g, perp));
        double t0 = 1e30, t1 = -1e30, s0 = 1e30, s1 = -1e30;
        for (size_t k : member) {
            const glm::dvec2 d = centreOf(k) - c;
            t0 = std::min(t0, glm::dot(d, axis)), t1 = std::max(t1, glm::dot(d, axis));
            s0 = std::min(s0, glm::dot(d, perp)), s1 = std::max(s1, glm::dot(d, perp));
        }
        // The clear width from the kept points across the axis (2nd to 98th percentile), finer than the cells.
        std::vector<double> across;
        for (uint32_t i : kept) across.push_back(glm::dot(glm::dvec2(model.points[i].x, model.points[i].y) - c, perp));
        std::sort(across.begin(), across.end());
        r.width = across[across.size() * 98 / 100] - across[across.size() * 2 / 100] + grid.cell;
        // A ramp is a surface, not the bevelled edge of a cable cover or a threshold: both ways at least 0.6 m.
        if (r.width < 0.6 || t1 - t0 + cc < 0.6) continue;
        const glm::dvec2 mid = c + perp * (0.5 * (s0 + s1));
        r.centre = {mid.x, mid.y, pl.z + glm::dot(g, mid - c)};
        // 4. The rise between the level floors at the two ends, and the landings beyond them.
        const glm::dvec2 lowEnd = mid + axis * (t0 - 0.5 * cc), highEnd = mid + axis * (t1 + 0.5 * cc);
        const double zLowPlane = pl.z + glm::dot(g, lowEnd - c), zHighPlane = pl.z + glm::dot(g, highEnd - c);
        double zLow = floorNear(model, grid, lowEnd - axis * 0.3, 0.2, zLowPlane, 0.08);
        double zHigh = floorNear(model, grid, highEnd + axis * 0.3, 0.2, zHighPlane, 0.08);
        // A ramp leads from one floor to another: without level floor at both ends it is a warped or tilted
        // patch of floor (a real scan's floor has them), not a ramp.
        if (std::isnan(zLow) || std::isnan(zHigh)) continue;
        r.rise = zHigh - zLow;
        if (r.rise < 0.03) continue; // a warped floor, not a ramp
        r.length = r.slope > 0 ? r.rise / r.slope : t1 - t0 + cc;
        r.bottom = {lowEnd.x, lowEnd.y, zLow};
        r.top = {highEnd.x, highEnd.y, zHigh};
        r.landingBottom = levelRun(model, grid, lowEnd, -axis, zLow, 3.0);
        r.landingTop = levelRun(model, grid, highEnd, axis, zHigh, 3.0);
        out.push_back(r);
    }
    return out;
}

namespace {

/// Where each level of a flight begins along it (levelT: each level's positions along the flight, sorted): the 5th
/// percentile of its points beyond the middle of the level below and at most `stretch` (m) beyond that percentile
/// itself (found by iterating from all the points, which moves it only back); NaN for the bottom level and where
/// fewer than `minPoints` are there. The percentile of a stretch of the same length lies the same distance behind
/// every level's nosing (5/95 of it), whatever lies beyond.
std::vector<double> levelFronts(const std::vector<std::vector<double>>& levelT, double stretch, size_t minPoints) {
    std::vector<double> out(levelT.size(), std::nan(""));
    for (size_t k = 1; k < levelT.size(); ++k) {
        const double below = levelT[k - 1][levelT[k - 1].size() / 2];
        auto first = std::upper_bound(levelT[k].begin(), levelT[k].end(), below);
        size_t n = size_t(levelT[k].end() - first);
        if (n < std::max<size_t>(minPoints, 1)) continue;
        double f = *(first + long(n * 5 / 100));
        for (int it = 0; it < 20; ++it) {
            n = size_t(std::upper_bound(first, levelT[k].end(), f + stretch) - first);
            if (n < std::max<size_t>(minPoints, 1)) break;
            const double g = *(first + long(n * 5 / 100));
            if (g == f) break;
            f = g;
        }
        out[k] = f;
    }
    return out;
}

/// A flight's box: its centre c, the climbing axis and the direction across it, and the box's extent along (t) and
/// across (s) them from c.
struct FlightBox {
    glm::dvec2 c, axis, perp;
    double t0, t1, s0, s1;
    glm::dvec2 centre() const { return c + axis * (0.5 * (t0 + t1)) + perp * (0.5 * (s0 + s1)); }
    double reach() const { return std::max(t1 - t0, s1 - s0); }
};

/// The risers' direction from their faces where twenty points or more see them: the node heights' gradient (the
/// axis) leans a few degrees off (the nodes lie unevenly across the flight), and a riser's position read along a
/// leaning axis moves with where across the flight its points lie (office-small at 3 M points: 5 degrees spread each
/// riser's points over 13 cm and read treads 8 and 9 0.258 and 0.332 m of 0.28). A tread's nosing leans the same
/// way (the details scene's open stair: 5 degrees over its 1.2 m width move the nosing 10 cm along the axis), so the
/// risers and the levels are placed along this direction, at right angles to the nosings (ADA 504.2 measures a tread
/// so); the box stays on the axis. The axis itself where the faces say nothing (or lean more than 10 degrees off it:
/// a wall across the flight's box, not its risers).
glm::dvec2 riserFacing(const EnvironmentModel& model, const PlanGrid& grid, const FlightBox& box, double zLo,
                       double zHi) {
    if (model.normals.size() != model.size()) return box.axis;
    glm::dvec2 facing(0);
    size_t count = 0;
    grid.forNear(box.centre(), 0.5 * box.reach(), [&](uint32_t i) {
        const glm::dvec3 p(model.points[i]);
        const glm::vec3 n = model.normals[i];
        if (model.isWalk[i] || p.z < zLo - 0.3 || p.z > zHi + 0.3 || std::abs(double(n.z)) > 0.3) return;
        const glm::dvec2 q = glm::dvec2(p.x, p.y) - box.c, m(n.x, n.y);
        const double t = glm::dot(q, box.axis), s = glm::dot(q, box.perp), l = glm::length(m);
        if (t < box.t0 || t > box.t1 || s < box.s0 || s > box.s1 || l < 1e-6) return;
        if (glm::dot(m, box.axis) > -0.9 * l) return; // facing down the flight within 25 degrees
        facing -= m / l, ++count;
    });
    if (count >= 20 && glm::length(facing) > 1e-9 &&
        glm::dot(glm::normalize(facing), box.axis) > std::cos(10.0 * 3.14159265358979323846 / 180.0))
        return glm::normalize(facing);
    return box.axis;
}

/// Open risers: per riser, the vertical gaps between the points in its plane (a closed riser's face is sampled every
/// voxel or so), and the points seen through it below the upper tread. Needs st.levels and st.riserPos (positions
/// along `facing`, riserFacing's direction).
void measureOpenRisers(const EnvironmentModel& model, const PlanGrid& grid, const FlightBox& box, glm::dvec2 facing,
                       const std::vector<double>& frontEdge, Stair& st) {
    const size_t risers = st.levels.size() - 1;
    const double v = std::max(model.voxelSize, 0.02), sMid = 0.5 * (box.s0 + box.s1), sHalf = 0.25 * (box.s1 - box.s0);
    std::vector<std::vector<double>> inPlane(risers);
    st.riserSeeThrough.assign(risers, 0);
    std::vector<double> at(risers);
    for (size_t k = 0; k < risers; ++k) at[k] = !std::isnan(st.riserPos[k]) ? st.riserPos[k] : frontEdge[k + 1];
    grid.forNear(box.centre(), box.reach(), [&](uint32_t i) {
        const glm::dvec3 p(model.points[i]);
        const glm::dvec2 q = glm::dvec2(p.x, p.y) - box.c;
        const double t = glm::dot(q, facing), s = glm::dot(q, box.perp);
        if (std::abs(s - sMid) > sHalf) return;
        for (size_t k = 0; k < risers; ++k) {
            if (std::isnan(at[k])) continue;
            if (std::abs(t - at[k]) <= v && p.z > st.levels[k] + 0.01 && p.z < st.levels[k + 1] - 0.01)
                inPlane[k].push_back(p.z);
            if (t > at[k] + v && t < at[k] + 0.2 && p.z > st.levels.front() - 0.05 && p.z < st.levels[k + 1] - 0.05)
                ++st.riserSeeThrough[k];
        }
    });
    for (size_t k = 0; k < risers; ++k) {
        if (std::isnan(at[k])) {
            st.riserGap.push_back(std::nan(""));
            continue;
        }
        auto& z = inPlane[k];
        z.push_back(st.levels[k]);
        z.push_back(st.levels[k + 1]);
        std::sort(z.begin(), z.end());
        double gap = 0;
        for (size_t m = 1; m < z.size(); ++m) gap = std::max(gap, z[m] - z[m - 1]);
        st.riserGap.push_back(gap);
    }
}

} // namespace

std::vector<Stair> findStairs(const AuditConfig& cfg, const EnvironmentModel& model, const NavGraph& graph,
                              const PlanGrid& grid) {
    // A walk point leaning as a ramp's do (more than cfg.rampMinTiltDeg, less than the walk limit) is no tread: a ramp
    // in the flight's box, beside a stair to the same platform, has points at every height between the treads and
    // would chain them into one level. (A level-tread point, leaning more than the limit, stays.)
    const double cosTilt = std::cos(cfg.rampMinTiltDeg * DEG), cosMax = std::cos(model.maxSlopeDeg * DEG);
    // 1. Flights: nodes joined by stair edges (union-find).
    std::vector<uint32_t> parent(graph.nodes.size());
    std::iota(parent.begin(), parent.end(), 0u);
    auto root = [&](uint32_t i) {
        while (parent[i] != i) i = parent[i] = parent[parent[i]];
        return i;
    };
    std::vector<uint8_t> onStair(graph.nodes.size(), 0);
    for (const auto& e : graph.edges)
        if (e.isStair) {
            parent[root(e.a)] = root(e.b);
            onStair[e.a] = onStair[e.b] = 1;
        }
    std::vector<std::vector<uint32_t>> groups(graph.nodes.size());
    for (uint32_t i = 0; i < graph.nodes.size(); ++i)
        if (onStair[i]) groups[root(i)].push_back(i);
    std::vector<Stair> out;
    for (const auto& nodes : groups) {
        if (nodes.size() < 2) continue;
        // 2. The climbing axis: the gradient of a plane through the node centres.
        std::vector<glm::dvec3> pos;
        double zLo = 1e30, zHi = -1e30;
        glm::dvec2 c(0);
        for (uint32_t i : nodes) {
            pos.emplace_back(graph.nodes[i].position);
            c += glm::dvec2(pos.back());
            zLo = std::min(zLo, pos.back().z), zHi = std::max(zHi, pos.back().z);
        }
        c /= double(pos.size());
        double sxx = 0, sxy = 0, syy = 0, sxz = 0, syz = 0;
        for (const auto& p : pos) {
            const double x = p.x - c.x, y = p.y - c.y;
            sxx += x * x, sxy += x * y, syy += y * y, sxz += x * p.z, syz += y * p.z;
        }
        const double d = sxx * syy - sxy * sxy;
        if (std::abs(d) < 1e-12) continue;
        glm::dvec2 g((sxz * syy - syz * sxy) / d, (syz * sxx - sxz * sxy) / d);
        if (glm::length(g) < 1e-3) continue;
        Stair st;
        st.axis = glm::normalize(g);
        const glm::dvec2 perp(-st.axis.y, st.axis.x);
        double t0 = 1e30, t1 = -1e30, s0 = 1e30, s1 = -1e30;
        for (uint32_t i : nodes) {
            const glm::dvec2 q = glm::dvec2(graph.nodes[i].position) - c;
            const double r = graph.nodes[i].radius;
            // Across the flight only 0.5 m either side of the node centres: the cylinders reach over the stair's
            // side walls onto the floors beside it (a mezzanine at the top level's height).
            t0 = std::min(t0, glm::dot(q, st.axis) - r), t1 = std::max(t1, glm::dot(q, st.axis) + r);
            s0 = std::min(s0, glm::dot(q, perp) - 0.5), s1 = std::max(s1, glm::dot(q, perp) + 0.5);
        }
        const FlightBox box{c, st.axis, perp, t0, t1, s0, s1};
        // Positions along the flight (the levels' and the risers') are read along the risers' facing, from c.
        const glm::dvec2 riserAxis = riserFacing(model, grid, box, zLo, zHi);
        // 3. The walk points in the flight's box, by height: each tread, landing and floor is one level.
        std::vector<std::pair<double, uint32_t>> zs;
        grid.forNear(box.centre(), box.reach(), [&](uint32_t i) {
            const glm::dvec3 p(model.points[i]);
            const glm::dvec2 q = glm::dvec2(p.x, p.y) - c;
            const double t = glm::dot(q, st.axis), s = glm::dot(q, perp);
            if (t < t0 || t > t1 || s < s0 || s > s1 || p.z < zLo - 0.05 || p.z > zHi + 0.05) return;
            const double nz = std::abs(double(model.normals[i].z));
            if (model.isWalk[i] && !(nz < cosTilt && nz >= cosMax)) zs.emplace_back(p.z, i);
        });
        std::sort(zs.begin(), zs.end());
        std::vector<std::vector<uint32_t>> levels;
        std::vector<std::vector<double>> levelT; // per level, its points along the axis, sorted
        for (size_t k = 0; k < zs.size(); ++k) {
            if (k == 0 || zs[k].first - zs[k - 1].first > 0.03) levels.emplace_back();
            levels.back().push_back(zs[k].second);
        }
        for (const auto& lv : levels) {
            if (lv.size() < 4) continue;
            std::vector<double> z, t;
            glm::dvec3 at(0);
            for (uint32_t i : lv) {
                z.push_back(double(model.points[i].z));
                t.push_back(glm::dot(glm::dvec2(model.points[i].x, model.points[i].y) - c, riserAxis));
                at += glm::dvec3(model.points[i]);
            }
            const double zm = median(z);
            if (!st.levels.empty() && zm - st.levels.back() < 0.05) continue; // a noisy fringe of the level below
            std::sort(t.begin(), t.end());
            st.levels.push_back(zm);
            st.levelAt.push_back(at / double(lv.size()));
            st.levelDepth.push_back(t[t.size() * 95 / 100] - t[t.size() * 5 / 100] + grid.cell);
            levelT.push_back(std::move(t));
        }
        if (st.levels.size() < 3) continue;
        // Where each level begins: over all of it, for the riser faces (a floor at the top reaches back over the
        // flight beside it; that part is not where the top riser stands); over its first 0.15 m, for the nosings
        // that give tread depths where riser faces are missing, so that every level, a tread or a platform, is
        // judged over a stretch of the same length with the same bias. 0.15 m is the shortest tread the standards
        // allow (Japan's for houses; ADA's least is 0.28 m): a shorter stretch would hold fewer points of a sparse
        // scan. A stretch from the middle of the level below (0.6 m long, before) read the details scene's first
        // tread 0.300 m of 0.28: the bottom floor's middle lies where the node cylinders' box reaches back to, and
        // its stretch held only the tread's first 0.1 m.
        const std::vector<double> frontEdge = levelFronts(levelT, 1e30, 1);
        st.levelFront = levelFronts(levelT, 0.15, 4);
        // 4. Riser faces: solid points facing down the flight between two levels; their median position.
        std::vector<std::vector<double>> riser(st.levels.size() - 1);
        grid.forNear(box.centre(), box.reach(), [&](uint32_t i) {
            const glm::dvec3 p(model.points[i]);
            if (model.isWalk[i]) return;
            const double along = double(model.normals[i].x) * st.axis.x + double(model.normals[i].y) * st.axis.y;
            if (std::abs(along) < 0.7) return;
            const glm::dvec2 q = glm::dvec2(p.x, p.y) - c;
            const double t = glm::dot(q, st.axis), s = glm::dot(q, perp);
            if (t < t0 || t > t1 || s < s0 || s > s1) return;
            const auto it = std::upper_bound(st.levels.begin(), st.levels.end(), p.z);
            if (it == st.levels.begin() || it == st.levels.end()) return;
            const size_t k = size_t(it - st.levels.begin()) - 1;
            const double h = st.levels[k + 1] - st.levels[k];
            if (p.z < st.levels[k] + 0.2 * h || p.z > st.levels[k + 1] - 0.2 * h) return;
            // A riser faces down the flight and stands where the level above it begins (a wall across the flight
            // at that height, a bulkhead, is elsewhere).
            const double u = glm::dot(q, riserAxis);
            if (along > -0.7 || !(std::abs(u - frontEdge[k + 1]) <= 0.1)) return;
            riser[k].push_back(u);
        });
        // Each riser's plane: the median of its points' positions.
        for (auto& r : riser) st.riserPos.push_back(r.size() >= 2 ? median(r) : std::nan(""));
        // 5. Open risers.
        measureOpenRisers(model, grid, box, riserAxis, frontEdge, st);
        // Positions are along riserAxis from c; keep them so (the caller only differences them).
        out.push_back(std::move(st));
    }
    return out;
}

} // namespace host::audit_detail
