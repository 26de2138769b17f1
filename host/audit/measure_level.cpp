// Changes in level measured from the model's walk points: strips of floor raised above a level floor on both sides.
#include "audit/measure.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace host::audit_detail {

namespace {

double median(std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
    return v[v.size() / 2];
}

} // namespace

std::vector<LevelChange> findLevelChanges(const EnvironmentModel& model, const PlanGrid& grid, double minHeight) {
    // 1. The floor height per cell: the mean of the lowest layer's walk points (a cell holds one point per voxel,
    //    so this is that voxel's centroid, the scan noise averaged over the voxel).
    const size_t n = size_t(grid.nx) * size_t(grid.ny);
    std::vector<double> h(n, std::nan(""));
    for (size_t k = 0; k < n; ++k) {
        double sum = 0, lowest = 1e30;
        int count = 0;
        for (uint32_t j = grid.start[k]; j < grid.start[k + 1]; ++j) {
            const uint32_t i = grid.items[j];
            if (!model.isWalk[i]) continue;
            const double z = double(model.points[i].z);
            if (count == 0) lowest = z;
            if (z > lowest + 0.25) break; // the next storey or a table top: the cell's floor is done
            sum += z, ++count;
        }
        if (count) h[k] = sum / count;
    }
    // A cell with a solid standing on it (points that are not walk 0.1-0.5 m above its floor) is a wall's or a
    // box's foot, never a strip to step over: the voxels there hold some of the solid's face and sit above the
    // floor beside them (a wall's foot nearest a scanner: 1 cm). It may still be a side of a raised cell.
    std::vector<uint8_t> standsUnder(n, 0);
    for (size_t k = 0; k < n; ++k) {
        if (std::isnan(h[k])) continue;
        for (uint32_t j = grid.start[k]; j < grid.start[k + 1] && !standsUnder[k]; ++j) {
            const uint32_t i = grid.items[j];
            const double dz = double(model.points[i].z) - h[k];
            standsUnder[k] = !model.isWalk[i] && dz >= 0.1 && dz <= 0.5;
        }
    }
    // 2. A cell is raised where the floor at both sides, 0.12 or 0.2 m away along x or along y, is level (within
    //    3 mm: not a slope, not a step) and lower by minHeight or more. A side's height is the median of the cells
    //    within 6 cm of it (a sparse scan leaves most cells of a floor empty).
    const int w = std::max(1, int(std::lround(0.06 / grid.cell)));
    auto gatherSide = [&](std::vector<double>& v, int ix, int iy, int dx, int dy) {
        v.clear();
        for (int y = iy + dy - w; y <= iy + dy + w; ++y)
            for (int x = ix + dx - w; x <= ix + dx + w; ++x)
                if (grid.inside(x, y) && !std::isnan(h[grid.index(x, y)])) v.push_back(h[grid.index(x, y)]);
    };
    auto sideHeight = [&](std::vector<double>& v, int ix, int iy, int dx, int dy) {
        gatherSide(v, ix, iy, dx, dy);
        return v.size() >= 2 ? median(v) : std::nan("");
    };
    // Whether a side's height (the median above) lies minHeight or more below z, without ordering the cells (v is
    // left holding them): z - x falls as x rises, so the median passes exactly when more than half the cells (the
    // median's rank, v.size() / 2, counted from 0) pass.
    auto sideLowerBy = [&](std::vector<double>& v, int ix, int iy, int dx, int dy, double z) {
        gatherSide(v, ix, iy, dx, dy);
        if (v.size() < 2) return false;
        size_t lower = 0;
        for (double x : v) lower += !(z - x < minHeight);
        return lower >= v.size() / 2 + 1;
    };
    // Each cell's rise on its own (rows in parallel), and the axes along which it was found (bit 0: sides at ±x,
    // bit 1: at ±y).
    std::vector<double> rise(n, std::nan(""));
    std::vector<uint8_t> acrossAxes(n, 0);
    tbb::parallel_for(tbb::blocked_range<int>(0, grid.ny, 16), [&](const tbb::blocked_range<int>& rows) {
        std::vector<double> v;
        for (int iy = rows.begin(); iy < rows.end(); ++iy)
            for (int ix = 0; ix < grid.nx; ++ix) {
                const double z = h[grid.index(ix, iy)];
                if (std::isnan(z) || standsUnder[grid.index(ix, iy)]) continue;
                for (double dist : {0.12, 0.2}) {
                    const int d = std::max(2, int(std::lround(dist / grid.cell)));
                    for (int axis = 0; axis < 2; ++axis) {
                        // One side first: on most of a floor it is not lower, and the other side need not be read
                        // (nor this side's median taken).
                        if (!sideLowerBy(v, ix, iy, axis ? 0 : d, axis ? d : 0, z)) continue;
                        const double a = median(v); // the side's cells, as sideLowerBy gathered them
                        const double b = sideHeight(v, ix, iy, axis ? 0 : -d, axis ? -d : 0);
                        if (std::isnan(b) || std::abs(a - b) > 0.003) continue;
                        const double r = z - 0.5 * (a + b);
                        double& best = rise[grid.index(ix, iy)];
                        if (r < minHeight || r > 0.2) continue;
                        acrossAxes[grid.index(ix, iy)] |= uint8_t(1u << axis);
                        if (std::isnan(best) || r > best) best = r;
                    }
                }
            }
    });
    // 3. Strips: raised cells within three cells of each other; at least 0.2 m long.
    std::vector<LevelChange> out;
    auto raised = [&](size_t k) { return !std::isnan(rise[k]); };
    grid.cellGroups(
        3, raised, [](size_t, size_t) { return true; },
        [&](const std::vector<size_t>& member) {
            if (member.size() < 4) return;
            glm::dvec2 c(0), lo(1e30), hi(-1e30);
            std::vector<double> r, base;
            for (size_t k : member) {
                const glm::dvec2 p = grid.centre(int(k % size_t(grid.nx)), int(k / size_t(grid.nx)));
                c += p, lo = glm::min(lo, p), hi = glm::max(hi, p);
                r.push_back(rise[k]);
                base.push_back(h[k] - rise[k]);
            }
            c /= double(member.size());
            const double length = std::max(hi.x - lo.x, hi.y - lo.y) + grid.cell;
            if (length < 0.2) return;
            // A strip is raised across itself: most of its cells have the lower floor on both sides across it. Cells
            // raised only against floor further along the strip are a bump along a line, not a strip over a floor
            // (a wall's foot where the voxels nearest a scanner hold more of the wall: 1 cm for 0.45 m).
            const int across = hi.x - lo.x >= hi.y - lo.y ? 1 : 0;
            size_t crossing = 0;
            for (size_t k : member) crossing += (acrossAxes[k] >> across) & 1u;
            if (2 * crossing < member.size()) return;
            const double height = median(r);
            std::vector<double> dev;
            for (double x : r) dev.push_back(std::abs(x - height));
            out.push_back({{c.x, c.y, median(base)},
                           height,
                           1.4826 * median(dev),
                           int(member.size()),
                           length,
                           hi.x - lo.x >= hi.y - lo.y ? glm::dvec2(1, 0) : glm::dvec2(0, 1)});
        });
    return out;
}

Bevel measureBevel(const EnvironmentModel& model, const PlanGrid& grid, const LevelChange& b) {
    const glm::dvec2 c(b.centre), across(-b.along.y, b.along.x);
    const double h = b.height, z0 = b.centre.z;
    // The points over the strip's middle (its ends meet walls or the floor's edge), up to 0.15 m either side.
    std::vector<std::pair<double, double>> side[2]; // (across distance from the centre line, height above z0)
    const double half = std::max(0.0, 0.5 * b.length - 0.05);
    grid.forNear(c, half + 0.2, [&](uint32_t i) {
        const glm::dvec3 p(model.points[i]);
        const glm::dvec2 d = glm::dvec2(p.x, p.y) - c;
        const double t = glm::dot(d, across), u = glm::dot(d, b.along), z = p.z - z0;
        if (std::abs(u) > half || std::abs(t) > 0.15 || z < -0.5 * h || z > 1.5 * h) return;
        side[t >= 0 ? 0 : 1].emplace_back(std::abs(t), z);
    });
    Bevel out;
    out.ok = true;
    for (auto& pts : side) {
        if (pts.size() < 20) return Bevel{};
        std::sort(pts.begin(), pts.end());
        // Where the edge passes a level: the across position that best splits the points above it (nearer the
        // centre line) from those below it (farther out); the middle of the best splits. A vertical face with
        // few points at that height still has the floor on one side and the top on the other.
        auto crossing = [&](double level) {
            const double l = level * h;
            long err = 0, best = 0;
            for (const auto& pt : pts) err += pt.second > l ? 1 : 0;
            best = err;
            double first = pts.front().first, last = first;
            for (size_t k = 0; k < pts.size(); ++k) {
                err += pts[k].second > l ? -1 : 1;
                const double at = k + 1 < pts.size() ? 0.5 * (pts[k].first + pts[k + 1].first) : pts[k].first;
                if (err < best)
                    best = err, first = last = at;
                else if (err == best)
                    last = at;
            }
            return 0.5 * (first + last);
        };
        const double lowAt = crossing(0.25), highAt = crossing(0.75);
        // The edge falls outwards: a quarter of the height lies farther from the centre line than three quarters.
        const double run = std::max(0.0, (lowAt - highAt) / 0.5);
        const double slope = h / std::max(run, 1e-4);
        if (slope > out.slope) out.slope = slope, out.run = run;
    }
    return out;
}

} // namespace host::audit_detail
