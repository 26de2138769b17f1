#include "report/views.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace host {

namespace {

constexpr Rgba LEFT_FOOT{31, 119, 180, 255};
constexpr Rgba RIGHT_FOOT{255, 127, 14, 255};
constexpr Rgba BARRIER{214, 39, 40, 255};
constexpr Rgba PATH{20, 20, 20, 255};

Rgba shade(Rgba c, double f) {
    return {static_cast<uint8_t>(std::clamp(c.r * f, 0.0, 255.0)),
            static_cast<uint8_t>(std::clamp(c.g * f, 0.0, 255.0)),
            static_cast<uint8_t>(std::clamp(c.b * f, 0.0, 255.0)), c.a};
}

Rgba withAlpha(Rgba c, uint8_t a) {
    return {c.r, c.g, c.b, a};
}

} // namespace

std::vector<uint8_t> belowCeilingMask(const EnvironmentModel& model, double headroom) {
    std::vector<uint8_t> keep(model.points.size(), 1);
    if (headroom <= 0 || model.isWalk.size() != model.points.size()) return keep;
    // Walk-surface heights per 0.5 m plan cell (distinct by 0.1 m, a few per cell: storeys, landings, tables). Only
    // points of a walk surface count where the model has them: a stray walk-flagged point on a ceiling is no floor.
    constexpr double CELL = 0.5;
    const bool bySurface = model.surfaceId.size() == model.points.size();
    auto isFloorPoint = [&](size_t i) { return model.isWalk[i] && (!bySurface || model.surfaceId[i] >= 0); };
    glm::dvec2 lo(1e30), hi(-1e30);
    float lowestWalk = 1e30f;
    for (size_t i = 0; i < model.points.size(); ++i) {
        lo = glm::min(lo, glm::dvec2(model.points[i].x, model.points[i].y));
        hi = glm::max(hi, glm::dvec2(model.points[i].x, model.points[i].y));
        if (isFloorPoint(i)) lowestWalk = std::min(lowestWalk, model.points[i].z);
    }
    if (lowestWalk > 1e29f) return keep;
    const int nx = static_cast<int>((hi.x - lo.x) / CELL) + 1, ny = static_cast<int>((hi.y - lo.y) / CELL) + 1;
    std::vector<std::vector<float>> heights(static_cast<size_t>(nx) * static_cast<size_t>(ny));
    auto cellOf = [&](const glm::vec3& p, int dx, int dy) -> std::vector<float>* {
        const int x = static_cast<int>((static_cast<double>(p.x) - lo.x) / CELL) + dx,
                  y = static_cast<int>((static_cast<double>(p.y) - lo.y) / CELL) + dy;
        if (x < 0 || y < 0 || x >= nx || y >= ny) return nullptr;
        return &heights[static_cast<size_t>(y) * static_cast<size_t>(nx) + static_cast<size_t>(x)];
    };
    for (size_t i = 0; i < model.points.size(); ++i) {
        if (!isFloorPoint(i)) continue;
        auto& h = *cellOf(model.points[i], 0, 0);
        const float z = model.points[i].z;
        auto near = std::find_if(h.begin(), h.end(), [&](float v) { return std::abs(v - z) < 0.1f; });
        if (near == h.end() && h.size() < 16) h.push_back(z);
    }
    // A point's storey floor: the highest walk surface at most 5 cm above it within 0.5 m, then the lowest walk
    // surface at most 1.5 m below that one within 1.25 m (a table top or a landing stands on the storey's floor;
    // a mezzanine 3 m up is a storey of its own). Each point on its own: points in parallel.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, model.points.size(), 4096), [&](const auto& range) {
        for (size_t i = range.begin(); i < range.end(); ++i) {
            const glm::vec3& p = model.points[i];
            float top = -1e30f;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                    if (const auto* h = cellOf(p, dx, dy))
                        for (float v : *h)
                            if (v <= p.z + 0.05f) top = std::max(top, v);
            if (top < -1e29f) top = lowestWalk;
            float floorZ = top;
            for (int dy = -2; dy <= 2; ++dy)
                for (int dx = -2; dx <= 2; ++dx)
                    if (const auto* h = cellOf(p, dx, dy))
                        for (float v : *h)
                            if (v >= top - 1.5f && v < floorZ) floorZ = v;
            keep[i] = static_cast<double>(p.z) <= static_cast<double>(floorZ) + headroom;
        }
    });
    return keep;
}

glm::vec2 pointHeightRange(const EnvironmentModel& model) {
    float zMin = 1e30f, zMax = -1e30f;
    for (const auto& p : model.points) zMin = std::min(zMin, p.z), zMax = std::max(zMax, p.z);
    return {zMin, zMax};
}

std::vector<glm::vec4> planChunkBounds(const EnvironmentModel& model) {
    const size_t n = model.points.size(), chunks = (n + PLAN_CHUNK_POINTS - 1) / PLAN_CHUNK_POINTS;
    std::vector<glm::vec4> out(chunks);
    tbb::parallel_for(size_t(0), chunks, [&](size_t k) {
        glm::vec2 lo(1e30f), hi(-1e30f);
        for (size_t i = k * PLAN_CHUNK_POINTS; i < std::min(n, (k + 1) * PLAN_CHUNK_POINTS); ++i) {
            lo = glm::min(lo, glm::vec2(model.points[i]));
            hi = glm::max(hi, glm::vec2(model.points[i]));
        }
        out[k] = {lo.x, lo.y, hi.x, hi.y};
    });
    return out;
}

namespace {

/// The model's points seen from above (a height buffer, so that upper storeys cover lower ones), each storey cut at
/// its ceiling.
void drawPlanPoints(Canvas& cv, const TopViewConfig& cfg, const EnvironmentModel& model) {
    const int width = cv.width(), height = cv.height();
    const glm::vec2 range = cfg.heightRange.x <= cfg.heightRange.y ? cfg.heightRange : pointHeightRange(model);
    const float zMin = range.x, zMax = range.y;
    std::vector<uint8_t> own;
    if (!cfg.belowCeiling || cfg.belowCeiling->size() != model.points.size())
        own = belowCeilingMask(model, cfg.ceilingHeadroom);
    const std::vector<uint8_t>& keep = own.empty() ? *cfg.belowCeiling : own;
    std::vector<float> top(static_cast<size_t>(width) * static_cast<size_t>(height), -1e30f);
    std::vector<Rgba> colour(top.size(), Rgba{250, 250, 250, 255});
    const size_t stride = std::max<size_t>(1, model.points.size() / std::max<size_t>(1, cfg.maxPoints));
    const double splat = std::max(1.0, model.voxelSize * cv.pixelsPerMetre());
    const int r = std::max(0, static_cast<int>(std::ceil(splat / 2.0)));
    // The plan rectangle the picture shows, a pixel wider than its splats reach on every side: points outside it
    // are passed over before their pixel is computed (a cropped view of a large model draws few of its points).
    const double ppm = cv.pixelsPerMetre(), slack = (r + 1) / ppm;
    const glm::dvec2 origin = cv.toPixel({0, 0});
    const double wx0 = -origin.x / ppm - slack, wx1 = (width - origin.x) / ppm + slack;
    const double wy0 = (origin.y - height) / ppm - slack, wy1 = origin.y / ppm + slack;
    // Runs of points whose plan bounds lie outside that rectangle hold no point to draw (planChunkBounds).
    const size_t n = model.points.size();
    const std::vector<glm::vec4>* chunks =
        cfg.chunkBounds && cfg.chunkBounds->size() == (n + PLAN_CHUNK_POINTS - 1) / PLAN_CHUNK_POINTS ? cfg.chunkBounds
                                                                                                      : nullptr;
    for (size_t i = 0; i < n; i += stride) {
        if (chunks && i % PLAN_CHUNK_POINTS < stride) {
            const glm::vec4& b = (*chunks)[i / PLAN_CHUNK_POINTS];
            if (double(b.z) < wx0 || double(b.x) > wx1 || double(b.w) < wy0 || double(b.y) > wy1) {
                // The first point of the stride's sequence in a later run.
                const size_t next = (i / PLAN_CHUNK_POINTS + 1) * PLAN_CHUNK_POINTS;
                i = (next + stride - 1) / stride * stride - stride;
                continue;
            }
        }
        if (!keep[i]) continue;
        const auto& p = model.points[i];
        if (double(p.x) < wx0 || double(p.x) > wx1 || double(p.y) < wy0 || double(p.y) > wy1) continue;
        const glm::dvec2 px = cv.toPixel({p.x, p.y});
        if (px.x < -r || px.y < -r || px.x > width + r || px.y > height + r) continue;
        const double t = zMax > zMin ? static_cast<double>((p.z - zMin) / (zMax - zMin)) : 0.0;
        Rgba c;
        if (!model.isWalk.empty() && model.isWalk[i]) {
            const int sid = model.surfaceId.empty() ? -1 : model.surfaceId[i];
            c = shade(paletteColour(sid), 0.75 + 0.35 * t);
        } else {
            const uint8_t g = static_cast<uint8_t>(200 - 150 * t);
            c = {g, g, g, 255};
        }
        for (int dy = -r; dy <= r; ++dy)
            for (int dx = -r; dx <= r; ++dx) {
                const int x = static_cast<int>(px.x) + dx, y = static_cast<int>(px.y) + dy;
                if (x < 0 || y < 0 || x >= width || y >= height) continue;
                const size_t k = static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x);
                if (p.z >= top[k]) {
                    top[k] = p.z;
                    colour[k] = c;
                }
            }
    }
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            cv.blend(x, y, colour[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)]);
}

} // namespace

Image renderTopView(const TopViewConfig& cfg, const EnvironmentModel& model, const NavGraph* graph,
                    const RouteResult* route, const WalkResult* walk) {
    const bool windowed = cfg.windowLo.x < cfg.windowHi.x && cfg.windowLo.y < cfg.windowHi.y;
    glm::dvec2 lo(1e30), hi(-1e30);
    for (size_t i = 0; i < model.points.size() && !windowed; ++i) {
        lo = glm::min(lo, glm::dvec2(model.points[i].x, model.points[i].y));
        hi = glm::max(hi, glm::dvec2(model.points[i].x, model.points[i].y));
    }
    if (model.points.empty()) lo = hi = glm::dvec2(0);
    if (windowed) lo = cfg.windowLo, hi = cfg.windowHi;
    const int width = std::clamp(cfg.width, 200, 8000);
    const double aspect = (hi.y - lo.y + 1) / (hi.x - lo.x + 1);
    const int height = std::clamp(static_cast<int>(width * aspect) + 60, 200, std::max(200, cfg.maxHeight));
    Canvas cv(width, height, {250, 250, 250, 255});
    cv.setView(lo, hi, 24);
    drawPlanPoints(cv, cfg, model);

    if (graph) {
        if (cfg.drawCylinders)
            for (const auto& n : graph->nodes)
                cv.worldCircle({n.position.x, n.position.y}, n.radius, 1.0, {60, 60, 160, 40});
        if (cfg.drawEdges)
            for (const auto& e : graph->edges) {
                const auto& a = graph->nodes[e.a].position;
                const auto& b = graph->nodes[e.b].position;
                cv.worldLine({a.x, a.y}, {b.x, b.y}, 1.0, e.isStair ? Rgba{150, 60, 150, 160} : Rgba{40, 40, 120, 60});
            }
        for (const auto& b : graph->barriers) {
            const glm::dvec2 p(b.position.x, b.position.y);
            cv.worldDisc(p, 5, BARRIER);
            cv.ring(cv.toPixel(p), 8, 1.5, BARRIER);
        }
    }
    if (route && route->reachable) {
        for (size_t k = route->paths.size(); k-- > 1;) {
            const auto& path = route->paths[k];
            for (size_t i = 1; i < path.nodes.size() && graph; ++i) {
                const auto& a = graph->nodes[path.nodes[i - 1]].position;
                const auto& b = graph->nodes[path.nodes[i]].position;
                cv.worldLine({a.x, a.y}, {b.x, b.y}, 2.0, withAlpha(paletteColour(static_cast<int>(k) + 3), 200));
            }
        }
        const auto& t = route->trajectory.floor;
        for (size_t i = 1; i < t.size(); ++i) cv.worldLine({t[i - 1].x, t[i - 1].y}, {t[i].x, t[i].y}, 3.5, PATH);
        cv.worldDisc({route->startOnFloor.x, route->startOnFloor.y}, 7, {44, 160, 44, 255});
        cv.worldDisc({route->goalOnFloor.x, route->goalOnFloor.y}, 7, {214, 39, 40, 255});
    }
    if (walk) {
        for (const auto& f : walk->footprints) {
            const glm::dvec2 heel(f.heel.x, f.heel.y);
            const glm::dvec2 dir(std::cos(f.yaw), std::sin(f.yaw));
            Rgba c = f.side == Side::Left ? LEFT_FOOT : RIGHT_FOOT;
            // A footprint a stair step put down is drawn green (a darker green for the left foot), a ramp step's
            // brown: the top view shows where the walk took the stairs and ramps.
            if (f.step >= 0 && size_t(f.step) < walk->steps.size()) {
                const StepMode m = walk->steps[size_t(f.step)].mode;
                if (m == StepMode::StairsUp || m == StepMode::StairsDown)
                    c = f.side == Side::Left ? Rgba{0, 110, 60, 255} : Rgba{60, 180, 90, 255};
                else if (m == StepMode::RampUp || m == StepMode::RampDown)
                    c = f.side == Side::Left ? Rgba{120, 70, 20, 255} : Rgba{190, 120, 50, 255};
            }
            cv.worldLine(heel, heel + 0.22 * dir, 6, c);
        }
    }
    for (const auto& m : cfg.markers) {
        const glm::dvec2 px = cv.toPixel(m.position);
        cv.disc(px, 9, {255, 255, 255, 230});
        cv.ring(px, 9, 2.5, m.colour);
        if (!m.label.empty()) cv.text(px + glm::dvec2(11, 5), m.label, 13, m.colour);
    }
    return cv.takeImage();
}

Image renderDhmSideView(const WalkResult& walk, const EnvironmentModel& model, size_t frame, int width, int height) {
    Canvas cv(width, height, {252, 252, 252, 255});
    if (walk.motion.frames.empty()) return cv.takeImage();
    frame = std::min(frame, walk.motion.frames.size() - 1);
    const double heading = frame < walk.headingOfFrame.size() ? walk.headingOfFrame[frame] : 0.0;
    const glm::dvec3 fwd(std::cos(heading), std::sin(heading), 0), side(-fwd.y, fwd.x, 0);
    const DhmPose pose = dhmForwardKinematics(walk.motion.body, walk.motion.frames[frame]);
    const glm::dvec3 centre = pose.position[static_cast<int>(DhmPoint::Pelvis)];
    // Picture coordinates: u along the walking direction, v up; 2.6 m × ~2.3 m around the pelvis.
    auto uv = [&](const glm::dvec3& p) {
        const glm::dvec3 d = p - centre;
        return glm::dvec2(glm::dot(d, fwd), d.z);
    };
    const double floorZ = centre.z - 1.05;
    cv.setView({-1.3, floorZ - 0.8 - centre.z + 0.8}, {1.3, 1.1}, 8);
    for (size_t i = 0; i < model.points.size(); ++i) {
        const glm::dvec3 p(model.points[i]);
        const glm::dvec3 d = p - centre;
        if (std::abs(glm::dot(d, side)) > 0.5 || std::abs(glm::dot(d, fwd)) > 1.4 || d.z > 1.2 || d.z < -1.9) continue;
        const bool walkPt = !model.isWalk.empty() && model.isWalk[i];
        cv.disc(cv.toPixel(uv(p)), 1.2, walkPt ? Rgba{120, 170, 120, 255} : Rgba{170, 170, 170, 255});
    }
    auto drawPose = [&](const DhmPose& ps, uint8_t alpha) {
        for (int k = 1; k < DHM_POINTS; ++k) {
            const DhmPoint parent = dhmPointInfo(static_cast<DhmPoint>(k)).parent;
            const std::string name = dhmPointInfo(static_cast<DhmPoint>(k)).name;
            const bool isLeft = name.size() > 2 && name.compare(name.size() - 2, 2, "_l") == 0;
            const Rgba c = withAlpha(isLeft ? LEFT_FOOT : Rgba{60, 60, 60, 255}, alpha);
            const glm::dvec3 a = ps.position[static_cast<int>(parent)], b = ps.position[k];
            const double depth = glm::dot(b - centre, side);
            cv.line(cv.toPixel(uv(a)), cv.toPixel(uv(b)), depth > 0 ? 5.0 : 4.0, depth > 0 ? c : shade(c, 1.2));
        }
    };
    for (int ghost = 3; ghost >= 1; --ghost) {
        const size_t f = frame >= static_cast<size_t>(ghost) * 12 ? frame - static_cast<size_t>(ghost) * 12 : 0;
        if (f == frame) continue;
        DhmPose g = dhmForwardKinematics(walk.motion.body, walk.motion.frames[f]);
        drawPose(g, static_cast<uint8_t>(40 + 15 * (3 - ghost)));
    }
    drawPose(pose, 255);
    char label[96];
    const double t = static_cast<double>(frame) * walk.motion.frameTime;
    const int step = frame < walk.stepOfFrame.size() ? walk.stepOfFrame[frame] : -1;
    std::snprintf(label, sizeof label, "t = %.2f s, step %d", t, step);
    cv.text({10, 20}, label, 14, {30, 30, 30, 255});
    return cv.takeImage();
}

Image renderJointPlot(const std::string& title, const PhaseCurve& dhm, const PhaseCurve& reference,
                      const std::string& referenceName) {
    PlotSpec spec;
    spec.title = title;
    spec.xLabel = "step phase";
    spec.yLabel = "deg";
    spec.width = 520;
    spec.height = 320;
    auto series = [](const std::string& name, const PhaseCurve& c, Rgba colour, bool dashed) {
        PlotSeries s{name, {}, {}, colour, 2.0, dashed};
        const size_t n = c.mean.size();
        for (size_t i = 0; i < n; ++i) {
            s.x.push_back(n > 1 ? static_cast<double>(i) / static_cast<double>(n - 1) : 0.0);
            s.y.push_back(c.mean[i] * 180.0 / 3.14159265358979323846);
        }
        return s;
    };
    if (!reference.mean.empty()) spec.series.push_back(series(referenceName, reference, {31, 119, 180, 255}, true));
    spec.series.push_back(series("DHM", dhm, {214, 39, 40, 255}, false));
    return linePlot(spec);
}

} // namespace host
