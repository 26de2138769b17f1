// Walk stage: route then the micro level for one request or several on one model, and the walk's files.
#include "pipeline/pipeline.h"

#include "gait/export.h"
#include "walk/metrics_json.h"
#include "walk/stair_peaks.h"

#include <cmath>
#include <cstdio>

namespace host {

namespace fs = std::filesystem;

namespace {

// One walk with a route planner the caller owns (one per model, so several walks share its search graphs).
Result<WalkOutput> walkWithPlanner(Context& ctx, const PipelineConfig& cfg, const BuiltModel& model,
                                   RoutePlanner& planner, const WalkRequest& request) {
    if (!request.subject) return Error::badInput("walk: no subject given");
    if (!(request.stride >= 0 && request.stride <= 2))
        return Error::badInput("walk: stride " + std::to_string(request.stride) + " m is outside (0, 2] m");
    auto graph = model.requireGraph();
    if (!graph) return graph.error();
    const glm::dvec3 o = model.model->origin;
    const bool writing = !request.outDir.empty();
    WalkOutput out;
    out.subject = request.subject;
    out.query = request.query;
    out.origin = o;

    // 1. The macro level: candidate paths, the chosen one, the pelvis trajectory; its files at once.
    {
        const double t0 = nowSeconds();
        auto r = planner.plan(ctx, cfg.route, request.query);
        if (!r) return r.error();
        out.route = std::make_shared<RouteResult>(std::move(*r));
        ctx.addTiming("route", nowSeconds() - t0);
    }
    if (writing) {
        auto files = writeRouteFiles(request.outDir, *out.route, **graph, o);
        if (!files) return files.error();
        out.files = std::move(*files);
    }
    if (!out.route->reachable)
        return Error::badInput("route: goal unreachable for profile '" + request.query.profile.name +
                               "': " + out.route->reason);
    if (ctx.isCancelled()) return Error::cancelled();

    // 2. The micro level along the trajectory (synthesiseWalk times itself: "micro level").
    WalkConfig wcfg = cfg.walk;
    if (request.stride > 0) wcfg.stride = request.stride;
    // A profile that takes stairs step-to (both feet on each tread) walks them so.
    if (request.query.profile.stairStepTo) wcfg.stairPattern = StairPattern::StepTo;
    const SubjectGait& subject = *request.subject;
    auto walkPoints = model.walkPointGrid();
    if (!walkPoints) return walkPoints.error().withContext("walk");
    auto w = synthesiseWalk(ctx, wcfg, **walkPoints, out.route->trajectory, subject.gait, subject.gait.motion.body);
    if (!w) return w.error().withContext("walk");
    out.walk = std::move(*w);
    out.metrics = walkMetrics(out, wcfg.stride);

    // 3. Its files.
    if (writing) {
        auto files = writeWalkFiles(request.outDir, out);
        if (!files) return files.error();
        out.files.insert(out.files.end(), files->begin(), files->end());
    }
    return out;
}

} // namespace

Result<WalkOutput> runWalkStage(Context& ctx, const PipelineConfig& cfg, const BuiltModel& model,
                                const WalkRequest& request) {
    auto graph = model.requireGraph();
    if (!graph) return graph.error();
    RoutePlanner planner(*model.model, **graph);
    return walkWithPlanner(ctx, cfg, model, planner, request);
}

std::vector<Result<WalkOutput>> runWalkStages(Context& ctx, const PipelineConfig& cfg, const BuiltModel& model,
                                              const std::vector<WalkRequest>& requests) {
    std::vector<Result<WalkOutput>> out;
    auto graph = model.requireGraph();
    if (!graph) {
        for (size_t i = 0; i < requests.size(); ++i) out.push_back(graph.error());
        return out;
    }
    RoutePlanner planner(*model.model, **graph);
    for (const auto& request : requests) {
        if (ctx.isCancelled()) {
            out.push_back(Error::cancelled());
            continue;
        }
        out.push_back(walkWithPlanner(ctx, cfg, model, planner, request));
    }
    return out;
}

DhmMotion worldMotion(const WalkResult& walk, const glm::dvec3& o) {
    DhmMotion world = walk.motion;
    world.name = "walk";
    for (auto& f : world.frames) {
        f[static_cast<int>(DhmDof::PelvisX)] += o.x;
        f[static_cast<int>(DhmDof::PelvisY)] += o.y;
        f[static_cast<int>(DhmDof::PelvisZ)] += o.z;
    }
    return world;
}

std::string footprintsCsv(const WalkResult& w, const glm::dvec3& o) {
    std::string s = "index,side,step,frame,heel_x,heel_y,heel_z,yaw_deg\n";
    char buf[256];
    for (size_t i = 0; i < w.footprints.size(); ++i) {
        const auto& f = w.footprints[i];
        std::snprintf(buf, sizeof buf, "%zu,%s,%d,%zu,%.4f,%.4f,%.4f,%.2f\n", i, f.side == Side::Left ? "L" : "R",
                      f.step, f.frame, f.heel.x + o.x, f.heel.y + o.y, f.heel.z + o.z, f.yaw * 180 / M_PI);
        s += buf;
    }
    return s;
}

nlohmann::json walkMetrics(const WalkOutput& out, double stride) {
    const WalkResult& w = out.walk;
    const glm::dvec3 o = out.origin;
    nlohmann::json j = walkMetricsJson(w.metrics);
    j["reached_goal"] = w.reachedGoal;
    j["route_length_m"] = out.route ? out.route->trajectory.length : 0.0;
    if (!w.reachedGoal) j["stop_reason"] = w.stopReason;
    if (!w.startFallback.empty()) j["start_fallback"] = w.startFallback;
    j["per_step"] = walkStepsJson(w);
    j["stair_peaks"] = stairPeaksJson(w);
    if (out.subject) {
        j["subject"] = out.subject->subject.id;
        j["reference"] = out.subject->gait.motion.name;
    }
    j["profile"] = out.query.profile.name;
    j["stride_m"] = stride > 0 ? stride : (out.subject ? out.subject->gait.strideLength : 0.0);
    j["origin"] = {o.x, o.y, o.z};
    return j;
}

Result<std::vector<std::string>> writeWalkFiles(const fs::path& dir, const WalkOutput& walk) {
    const DhmMotion world = worldMotion(walk.walk, walk.origin);
    WS_TRY(writeMotionBvh(dir / "motion.bvh", world));
    WS_TRY(writeJointAnglesCsv(dir / "joint_angles.csv", world));
    WS_TRY(writeText(dir / "footprints.csv", footprintsCsv(walk.walk, walk.origin)));
    WS_TRY(writeText(dir / "metrics.json", walk.metrics.dump(2) + "\n"));
    return std::vector<std::string>{"motion.bvh", "joint_angles.csv", "footprints.csv", "metrics.json"};
}

} // namespace host
