// The plan grid, the uncertainty model, judging a value against a standard, and door openings found from the model.
#include "audit/measure.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

namespace host::audit_detail {

PlanGrid::PlanGrid(const EnvironmentModel& model, double cellSize) : cell(cellSize) {
    glm::dvec2 hi(-1e30);
    lo = glm::dvec2(1e30);
    for (const auto& p : model.points) {
        lo = glm::min(lo, glm::dvec2(p.x, p.y));
        hi = glm::max(hi, glm::dvec2(p.x, p.y));
    }
    if (model.points.empty()) lo = hi = glm::dvec2(0);
    nx = int(std::floor((hi.x - lo.x) / cell)) + 1;
    ny = int(std::floor((hi.y - lo.y) / cell)) + 1;
    start.assign(size_t(nx) * size_t(ny) + 1, 0);
    // Each point's cell (in parallel), then the cells' counts.
    std::vector<uint32_t> cellOfPoint(model.points.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, model.points.size(), 1 << 14),
                      [&](const tbb::blocked_range<size_t>& r) {
                          for (size_t i = r.begin(); i < r.end(); ++i) {
                              const glm::ivec2 c = cellOf({model.points[i].x, model.points[i].y});
                              cellOfPoint[i] = uint32_t(index(std::clamp(c.x, 0, nx - 1), std::clamp(c.y, 0, ny - 1)));
                          }
                      });
    for (size_t i = 0; i < model.points.size(); ++i) ++start[cellOfPoint[i] + 1];
    std::partial_sum(start.begin(), start.end(), start.begin());
    items.resize(model.points.size());
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < model.points.size(); ++i) items[fill[cellOfPoint[i]]++] = uint32_t(i);
    // Each cell's points by height, the cells in parallel (the same sort of the same items per cell).
    tbb::parallel_for(tbb::blocked_range<size_t>(0, start.size() - 1, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t k = r.begin(); k < r.end(); ++k)
            std::sort(items.begin() + start[k], items.begin() + start[k + 1],
                      [&](uint32_t a, uint32_t b) { return model.points[a].z < model.points[b].z; });
    });
}

double positionSigma(double voxel, double noise) {
    // A voxel centroid on a face lies on the face; along the face's normal it carries the scanner's noise averaged
    // over the voxel's points, across the face the quantisation of a uniform distribution over one voxel (v/sqrt 12)
    // bounds where an edge is read.
    return std::sqrt(voxel * voxel / 12.0 + noise * noise);
}

std::optional<Finding> judge(const Standard& s, FindingKind kind, const std::string& key, bool isMinimum,
                             double measured, double uncertainty, glm::dvec3 localPosition, std::string element,
                             std::string unit) {
    const StandardValue* v = s.find(key);
    if (!v) return std::nullopt;
    Finding f;
    f.kind = kind;
    f.element = std::move(element);
    f.location = localPosition;
    f.measured = measured;
    f.uncertainty = uncertainty;
    f.unit = std::move(unit);
    f.limitKey = key;
    f.limit = v->value;
    f.isMinimum = isMinimum;
    f.clause = v->clause;
    // 1e-9 absorbs the rounding of a value read back from JSON; the uncertainty is reported, not granted.
    f.pass = isMinimum ? measured >= v->value - 1e-9 : measured <= v->value + 1e-9;
    return f;
}

namespace {

/// A plan cell under a lintel: solid points lie lintelMin–lintelMax above the floor at floorZ and none between the
/// knees and lintelMin (a wall has points at every height, a table top or a window sill below lintelMin).
struct FloorCell {
    int ix = 0, iy = 0;
    double floorZ = 0;
};

/// The lintel cells. The floor under a cell is taken from the walk points within 0.5 m (a doorway's own floor may
/// be unseen in a sparse scan), one candidate per storey or level there.
std::vector<FloorCell> lintelCells(const AuditConfig& cfg, const EnvironmentModel& model, const PlanGrid& grid) {
    // 1. Walk heights per 0.25 m cell, distinct by 0.1 m.
    const double coarse = 0.25;
    const int cx = int(double(grid.nx) * grid.cell / coarse) + 1, cy = int(double(grid.ny) * grid.cell / coarse) + 1;
    std::vector<std::vector<double>> floors(size_t(cx) * size_t(cy));
    auto coarseOf = [&](double x, double y) {
        return glm::ivec2(int((x - grid.lo.x) / coarse), int((y - grid.lo.y) / coarse));
    };
    // Floors are walk surfaces of a room's size: walk-flagged specks on a wall's edge or a stair tread are not.
    std::vector<uint8_t> isFloor(model.surfaces.size(), 0);
    for (size_t s = 0; s < model.surfaces.size(); ++s) isFloor[s] = model.surfaces[s].area >= 1.0;
    for (size_t i = 0; i < model.size(); ++i) {
        const int32_t sid = model.surfaceId.empty() ? -1 : model.surfaceId[i];
        if (!model.isWalk[i] || sid < 0 || size_t(sid) >= isFloor.size() || !isFloor[size_t(sid)]) continue;
        const glm::dvec3 p(model.points[i]);
        const glm::ivec2 c = coarseOf(p.x, p.y);
        if (c.x < 0 || c.y < 0 || c.x >= cx || c.y >= cy) continue;
        auto& f = floors[size_t(c.y) * size_t(cx) + size_t(c.x)];
        if (std::none_of(f.begin(), f.end(), [&](double z) { return std::abs(z - p.z) < 0.1; }) && f.size() < 8)
            f.push_back(p.z);
    }
    // 2. Each plan cell against each floor near it.
    std::vector<FloorCell> out;
    std::vector<double> candidates;
    for (int iy = 0; iy < grid.ny; ++iy)
        for (int ix = 0; ix < grid.nx; ++ix) {
            const size_t k = grid.index(ix, iy);
            if (grid.start[k] == grid.start[k + 1]) continue;
            const glm::dvec2 centre = grid.centre(ix, iy);
            const glm::ivec2 c = coarseOf(centre.x, centre.y);
            candidates.clear();
            for (int dy = -2; dy <= 2; ++dy)
                for (int dx = -2; dx <= 2; ++dx) {
                    if (c.x + dx < 0 || c.y + dy < 0 || c.x + dx >= cx || c.y + dy >= cy) continue;
                    for (double z : floors[size_t(c.y + dy) * size_t(cx) + size_t(c.x + dx)])
                        if (std::none_of(candidates.begin(), candidates.end(),
                                         [&](double v) { return std::abs(v - z) < 0.1; }))
                            candidates.push_back(z);
                }
            for (double fz : candidates) {
                bool band = false, mid = false;
                for (uint32_t j = grid.start[k]; j < grid.start[k + 1]; ++j) {
                    const double z = double(model.points[grid.items[j]].z) - fz;
                    band = band || (z >= cfg.lintelMin && z <= cfg.lintelMax);
                    mid = mid || (z >= 0.3 && z < cfg.lintelMin);
                }
                if (band && !mid) out.push_back({ix, iy, fz});
            }
        }
    return out;
}

/// The k-th largest (or smallest) value: robust to k-1 stray points inside an opening.
double kth(std::vector<double> v, size_t k, bool largest) {
    if (v.empty()) return std::nan("");
    k = std::min(k, v.size() - 1);
    if (largest)
        std::nth_element(v.begin(), v.begin() + long(k), v.end(), std::greater<>());
    else
        std::nth_element(v.begin(), v.begin() + long(k), v.end());
    return v[k];
}

/// Where one jamb's face lies along the opening's axis `u` (t from `c`), from the solid points `idx` on that side
/// (`left`: the opening lies toward +t). A voxel centroid on the jamb's face lies on the face: with three such points
/// (normal within 37 degrees of the axis) a voxel of the innermost, the face is the third innermost point, as
/// before. A jamb the scan did not see (its face turned away from every station) has none; the innermost points are
/// then the centroids of the wall faces' last voxels, which lie half the face's run within that voxel short of its
/// end: a jamb read up to half a voxel into the wall, so a width up to a voxel too wide. Where the voxel grid is
/// aligned with the opening (within 3 degrees), the end is read back from each such centroid: the face covers its
/// voxel from the side away from the opening to the end, so the end lies at twice the centroid less that side (at
/// most the voxel's other side); the median over the innermost voxel column holding three of them.
double jambFace(const EnvironmentModel& model, glm::dvec2 c, glm::dvec2 u, const std::vector<uint32_t>& idx,
                bool left) {
    std::vector<double> t;
    t.reserve(idx.size());
    for (uint32_t i : idx) t.push_back(glm::dot(glm::dvec2(model.points[i].x, model.points[i].y) - c, u));
    const double raw = kth(t, 2, left);
    const int axis = std::abs(u.x) >= std::abs(u.y) ? 0 : 1;
    const double h = model.voxelSize;
    if (model.normals.size() != model.size() || !(h > 0) ||
        std::abs(u[axis]) < std::cos(3.0 * 3.14159265358979323846 / 180.0))
        return raw;
    size_t onFace = 0;
    for (size_t k = 0; k < idx.size(); ++k) {
        const glm::vec3 n = model.normals[idx[k]];
        if (std::abs(t[k] - raw) <= h && std::abs(glm::dot(glm::dvec2(n.x, n.y), u)) > 0.8) ++onFace;
    }
    if (onFace >= 3) return raw;
    const double sign = u[axis] > 0 ? 1.0 : -1.0;
    const double g = model.gridOrigin[axis] - model.origin[axis];
    std::map<int, std::vector<double>> byColumn; // voxel index along the axis -> the face's end read from each point
    for (size_t k = 0; k < idx.size(); ++k) {
        const uint32_t i = idx[k];
        const glm::vec3 n = model.normals[i];
        if (std::abs(double(n.z)) > 0.3 || std::abs(glm::dot(glm::dvec2(n.x, n.y), u)) > 0.3)
            continue; // not a wall face
        // The point's voxel along the axis: a voxel's centroid lies within it (grid.vdb is not needed for it).
        const double pa = double(model.points[i][axis]);
        const int vi = int(std::floor((pa - g) / h));
        const double lo = g + double(vi) * h;
        const double tLo = t[k] + sign * (lo - pa), tHi = t[k] + sign * (lo + h - pa);
        const double nearSide = left ? std::max(tLo, tHi) : std::min(tLo, tHi);
        const double farSide = left ? std::min(tLo, tHi) : std::max(tLo, tHi);
        const double end = 2.0 * t[k] - farSide;
        byColumn[vi].push_back(left ? std::clamp(end, t[k], nearSide) : std::clamp(end, nearSide, t[k]));
    }
    // The innermost column: toward +t on the left side, so the largest index where the axis points along +t.
    const bool largestIndex = (sign > 0) == left;
    const std::vector<double>* column = nullptr;
    if (largestIndex) {
        for (auto it = byColumn.rbegin(); it != byColumn.rend() && !column; ++it)
            if (it->second.size() >= 3) column = &it->second;
    } else {
        for (auto it = byColumn.begin(); it != byColumn.end() && !column; ++it)
            if (it->second.size() >= 3) column = &it->second;
    }
    if (!column) return raw;
    std::vector<double> ends = *column;
    std::nth_element(ends.begin(), ends.begin() + long(ends.size() / 2), ends.end());
    const double end = ends[ends.size() / 2];
    return left ? std::max(raw, end) : std::min(raw, end);
}

/// The opening of one strip of lintel cells, or a width of 0 when it has no jambs at both ends.
Opening measureOpening(const AuditConfig& cfg, const EnvironmentModel& model, const PlanGrid& grid,
                       const std::vector<glm::dvec2>& cells, double floorZ) {
    Opening o;
    glm::dvec2 c(0);
    for (const auto& p : cells) c += p;
    c /= double(cells.size());
    double sxx = 0, sxy = 0, syy = 0;
    for (const auto& p : cells) {
        const glm::dvec2 d = p - c;
        sxx += d.x * d.x, sxy += d.x * d.y, syy += d.y * d.y;
    }
    const double angle = 0.5 * std::atan2(2 * sxy, sxx - syy);
    const glm::dvec2 u(std::cos(angle), std::sin(angle)), v(-u.y, u.x);
    double tMin = 1e30, tMax = -1e30, sMin = 1e30, sMax = -1e30;
    for (const auto& p : cells) {
        tMin = std::min(tMin, glm::dot(p - c, u)), tMax = std::max(tMax, glm::dot(p - c, u));
        sMin = std::min(sMin, glm::dot(p - c, v)), sMax = std::max(sMax, glm::dot(p - c, v));
    }
    o.depth = sMax - sMin + grid.cell;
    const double half = 0.5 * (tMax - tMin + grid.cell);
    if (o.depth > 0.6 || half < 0.2 || half > 1.5) return o;
    // Jamb faces: the solid points beside the strip, between knee and lintel height, in the wall's depth.
    std::vector<double> left, right;
    std::vector<uint32_t> leftIdx, rightIdx;
    const double reach = half + 0.4;
    grid.forNear(c, reach + 0.1, [&](uint32_t i) {
        const glm::dvec3 p(model.points[i]);
        if (p.z < floorZ + 0.3 || p.z > floorZ + cfg.lintelMin - 0.1) return;
        const glm::dvec2 d = glm::dvec2(p.x, p.y) - c;
        if (std::abs(glm::dot(d, v) - 0.5 * (sMin + sMax)) > 0.5 * o.depth + grid.cell) return;
        const double t = glm::dot(d, u);
        if (std::abs(t) > reach) return;
        (t < 0 ? left : right).push_back(t);
        (t < 0 ? leftIdx : rightIdx).push_back(i);
    });
    if (left.size() < 3 || right.size() < 3) return o;
    // A lintel has open space on both sides of the wall: a ceiling in the lintel band (a low room, a platform under
    // a roof) continues beside the strip, a lintel does not.
    size_t inStrip = 0, beside = 0;
    std::vector<glm::dvec2> underside; // (along the opening, height above the floor)
    grid.forNear(c, reach + 0.6, [&](uint32_t i) {
        const glm::dvec3 p(model.points[i]);
        if (p.z < floorZ + cfg.lintelMin || p.z > floorZ + cfg.lintelMax) return;
        const glm::dvec2 d = glm::dvec2(p.x, p.y) - c;
        if (std::abs(glm::dot(d, u)) > half) return;
        const double s = glm::dot(d, v) - 0.5 * (sMin + sMax);
        if (std::abs(s) <= 0.5 * o.depth) {
            ++inStrip;
            underside.push_back({glm::dot(d, u), p.z - floorZ});
        } else if (std::abs(s) >= 0.5 * o.depth + 0.1 && std::abs(s) <= 0.5 * o.depth + 0.5)
            ++beside;
    });
    if (inStrip == 0 || double(beside) > 0.25 * double(inStrip)) return o;
    // And walkable floor on both sides: a gap between a cabinet and a wall has none.
    const glm::dvec2 mid0 = c + u * (0.5 * (kth(left, 2, true) + kth(right, 2, false))) + v * (0.5 * (sMin + sMax));
    for (double side : {-1.0, 1.0}) {
        const glm::dvec2 q = mid0 + v * (side * (0.5 * o.depth + 0.3));
        bool floor = false;
        grid.forNear(q, 0.2, [&](uint32_t i) {
            floor = floor || (model.isWalk[i] && std::abs(double(model.points[i].z) - floorZ) < 0.05 &&
                              glm::length(glm::dvec2(model.points[i].x, model.points[i].y) - q) <= 0.2);
        });
        if (!floor) return o;
    }
    const double a = jambFace(model, c, u, leftIdx, true), b = jambFace(model, c, u, rightIdx, false);
    o.width = b - a;
    // The lintel's underside: the second lowest point between the jambs, half a plan cell clear of each (a stray
    // point below it is left out). The jambs' faces rise into the lintel band up to the underside and lie lower, so
    // they are left out by place, not by share: the faces of the wall above the opening rise to the ceiling and can
    // outnumber the underside many times (a narrow passage in a deep wall), so a lowest share of all the points
    // would land on those faces, above the underside.
    std::vector<double> between, all;
    for (const auto& q : underside) {
        all.push_back(q.y);
        if (q.x > a + 0.5 * grid.cell && q.x < b - 0.5 * grid.cell) between.push_back(q.y);
    }
    o.headroom = between.size() >= 2 ? kth(between, 1, false) : kth(all, all.size() / 10, false);
    o.axis = u;
    const glm::dvec2 mid = c + u * (0.5 * (a + b)) + v * (0.5 * (sMin + sMax));
    o.centre = {mid.x, mid.y, floorZ};
    o.floorZ = floorZ;
    return o;
}

} // namespace

std::vector<Opening> findOpenings(const AuditConfig& cfg, const EnvironmentModel& model, const PlanGrid& grid) {
    std::vector<FloorCell> cells = lintelCells(cfg, model, grid);
    // Lintel cells by plan cell, for the flood fill (a cell may hold several layers: keep them apart by height).
    std::vector<int32_t> first(size_t(grid.nx) * size_t(grid.ny), -1);
    std::vector<int32_t> next(cells.size(), -1);
    for (size_t i = 0; i < cells.size(); ++i) {
        const size_t k = grid.index(cells[i].ix, cells[i].iy);
        next[i] = first[k];
        first[k] = int32_t(i);
    }
    std::vector<uint8_t> seen(cells.size(), 0);
    std::vector<Opening> out;
    for (size_t s = 0; s < cells.size(); ++s) {
        if (seen[s]) continue;
        std::vector<size_t> stack{s}, member;
        seen[s] = 1;
        while (!stack.empty()) {
            const size_t i = stack.back();
            stack.pop_back();
            member.push_back(i);
            // Two cells' reach: a sparse scan leaves gaps in a lintel's underside.
            for (int dy = -2; dy <= 2; ++dy)
                for (int dx = -2; dx <= 2; ++dx) {
                    const int x = cells[i].ix + dx, y = cells[i].iy + dy;
                    if (!grid.inside(x, y)) continue;
                    for (int32_t j = first[grid.index(x, y)]; j >= 0; j = next[size_t(j)])
                        if (!seen[size_t(j)] && std::abs(cells[size_t(j)].floorZ - cells[i].floorZ) < 0.1) {
                            seen[size_t(j)] = 1;
                            stack.push_back(size_t(j));
                        }
                }
        }
        if (member.size() < 3) continue;
        std::vector<glm::dvec2> centres;
        std::vector<double> zs;
        for (size_t i : member) {
            centres.push_back(grid.centre(cells[i].ix, cells[i].iy));
            zs.push_back(cells[i].floorZ);
        }
        std::nth_element(zs.begin(), zs.begin() + long(zs.size() / 2), zs.end());
        Opening o = measureOpening(cfg, model, grid, centres, zs[zs.size() / 2]);
        if (o.width > 0.3) out.push_back(o);
    }
    return out;
}

} // namespace host::audit_detail
