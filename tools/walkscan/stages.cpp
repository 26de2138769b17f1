#include "stages.h"

#include "cli.h"
#include "versions.h"

#include "core/parse.h"

#include "walk/metrics_json.h"
#include "gait/export.h"
#include "gpu/context.h"
#include "gpu/kernels/voxel_model.h"
#include "model/model_io.h"
#include "navgraph/graph_io.h"

#include <cmath>
#include <cstdio>
#include <fstream>

namespace fs = std::filesystem;

namespace cli {

ModelDevice::ModelDevice() = default;
ModelDevice::~ModelDevice() { kernels.reset(); vk.reset(); }
ModelDevice::ModelDevice(ModelDevice&&) noexcept = default;
ModelDevice& ModelDevice::operator=(ModelDevice&&) noexcept = default;

host::Result<ModelDevice> openModelDevice(host::Context& ctx, host::Device device) {
    ModelDevice out;
    if (device == host::Device::Cpu) return out;
    auto made = gpu::Context::create();
    if (!made) {
        if (device == host::Device::Gpu) return made.error().withContext("--device gpu");
        ctx.info("no GPU for the model stages (" + made.error().message + "); using the CPU reference");
        return out;
    }
    std::shared_ptr<gpu::Context> vk(std::move(made).value());
    // On a CPU-only Vulkan device (lavapipe) the CPU reference is about 4x faster than the kernels (bench_model), so
    // auto uses the kernels on hardware GPUs only; --device gpu still runs them anywhere.
    if (device == host::Device::Auto && vk->chosen().type == gpu::DeviceType::Cpu) {
        ctx.info("the only Vulkan device is the CPU (" + vk->chosen().name + "); the model stages use the CPU "
                 "reference (--device gpu runs the Vulkan kernels there)");
        return out;
    }
    auto k = gpu::VoxelModelKernels::create(*vk);
    if (!k) {
        if (device == host::Device::Gpu) return k.error().withContext("--device gpu");
        ctx.info("no GPU kernels for the model stages (" + k.error().message + "); using the CPU reference");
        return out;
    }
    out.vk = std::move(vk);
    out.kernels = std::move(k).value();
    out.name = out.kernels->deviceName();
    return out;
}

host::Result<ModelStage> runModelStage(host::Context& ctx, const host::ModelConfig& cfg,
                                       const host::NavGraphConfig& graphCfg, const host::PointCloud& cloud,
                                       ModelDevice& device, const fs::path& dir, const nlohmann::json& extra) {
    auto built = host::buildEnvironmentModel(ctx, cfg, cloud, device.kernels.get());
    if (!built) return built.error();
    ModelStage out;
    out.model = std::move(built->model);
    {
        host::ScopedTimer t(ctx, "graph");
        auto g = host::buildNavGraph(ctx, graphCfg, out.model);
        if (!g) {
            // Keep the model on disk: the user can look at it and try other graph settings.
            (void)host::saveModelWithGraph(out.model, nullptr, dir, extra);
            return g.error().withContext("graph");
        }
        out.graph = std::move(*g);
    }
    host::ScopedTimer t(ctx, "write model");
    nlohmann::json j = extra;
    j["versions"] = libraryVersions();
    WS_TRY(host::saveModelWithGraph(out.model, &out.graph, dir, j));
    return out;
}

host::Result<ModelStage> loadModelStage(const fs::path& dir) {
    ModelStage out;
    auto m = host::loadModel(dir);
    if (!m) return m.error();
    out.model = std::move(*m);
    auto g = host::loadNavGraph(dir);
    if (!g) return g.error().withContext("the model has no usable navigation graph (rebuild it with 'walkscan model')");
    out.graph = std::move(*g);
    return out;
}

host::Result<host::SubjectGait> loadSubject(host::Context& ctx, const std::string& id,
                                            const std::optional<fs::path>& subjectsDir) {
    host::SubjectEntry subject;
    if (id == "builtin") {
        subject = host::builtinSubject();
    } else if (fs::exists(id)) {
        subject.id = fs::path(id).stem().string();
        subject.file = id;
    } else if (subjectsDir) {
        auto db = host::openGaitDatabase(*subjectsDir);
        if (!db) return db.error();
        const host::SubjectEntry* e = db->find(id);
        if (!e) return host::Error::badInput("subject '" + id + "' is not in the gait database " + subjectsDir->string());
        subject = *e;
    } else {
        return host::Error::badInput("--subject '" + id + "' is neither 'builtin', a clip file, nor an id (give --subjects DIR)");
    }
    host::ScopedTimer t(ctx, "subject");
    auto analysed = host::analyseSubject(ctx, subject);
    if (analysed && !host::gaitUnusableReason(analysed->gait).empty())
        return host::Error::badInput("subject '" + id + "': " + host::gaitUnusableReason(analysed->gait));
    return analysed;
}


host::Result<host::RouteQuery> routeQueryFromArgs(const ParsedArgs& args) {
    if (!args.has("start") || !args.has("goal")) return host::Error::badInput("--start and --goal are required");
    auto start = host::parseVec3(*args.get("start"), "--start");
    if (!start) return start.error();
    auto goal = host::parseVec3(*args.get("goal"), "--goal");
    if (!goal) return goal.error();
    auto profile = host::loadProfile(args.getOr("profile", "adult"));
    if (!profile) return profile.error();
    auto pref = host::parsePreference(args.getOr("prefer", "shortest"));
    if (!pref) return pref.error();
    return host::RouteQuery{*start, *goal, *profile, *pref};
}

host::Status writeText(const fs::path& path, const std::string& text) {
    std::ofstream f(path);
    if (!f) return host::Error::runtime("cannot write " + path.string());
    f << text;
    if (!f) return host::Error::runtime("write failed: " + path.string());
    return host::Ok{};
}


std::string footprintsCsv(const host::WalkResult& w, const glm::dvec3& o) {
    std::string s = "index,side,step,frame,heel_x,heel_y,heel_z,yaw_deg\n";
    char buf[256];
    for (size_t i = 0; i < w.footprints.size(); ++i) {
        const auto& f = w.footprints[i];
        std::snprintf(buf, sizeof buf, "%zu,%s,%d,%zu,%.4f,%.4f,%.4f,%.2f\n", i, f.side == host::Side::Left ? "L" : "R",
                      f.step, f.frame, f.heel.x + o.x, f.heel.y + o.y, f.heel.z + o.z, f.yaw * 180 / M_PI);
        s += buf;
    }
    return s;
}

std::string trajectoryCsv(const host::Trajectory& t, const glm::dvec3& o) {
    std::string s = "index,x,y,z,floor_z,clearance_m,promised_m,curvature_per_m\n";
    char buf[256];
    for (size_t i = 0; i < t.points.size(); ++i) {
        const auto p = t.points[i] + o;
        std::snprintf(buf, sizeof buf, "%zu,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f\n", i, p.x, p.y, p.z, t.floor[i].z + o.z,
                      t.clearance[i], t.promised[i], t.curvature[i]);
        s += buf;
    }
    return s;
}


nlohmann::json walkStageMetrics(const host::WalkResult& w, const host::RouteResult& route) {
    nlohmann::json j = host::walkMetricsJson(w.metrics);
    j["reached_goal"] = w.reachedGoal;
    j["route_length_m"] = route.trajectory.length;
    if (!w.reachedGoal) j["stop_reason"] = w.stopReason;
    j["per_step"] = host::walkStepsJson(w);
    return j;
}

host::Result<WalkStage> runWalkStage(host::Context& ctx, const ModelStage& ms, const host::SubjectGait& subject,
                                     const host::RouteQuery& query, const host::RouteConfig& routeCfg,
                                     const host::WalkConfig& walkCfg, const fs::path& dir) {
    WalkStage out;
    const glm::dvec3 o = ms.model.origin;
    {
        const double t0 = host::nowSeconds();
        auto r = host::planRoute(ctx, routeCfg, ms.model, ms.graph, query);
        if (!r) return r.error();
        out.route = std::move(*r);
        ctx.addTiming("route", host::nowSeconds() - t0);
    }
    nlohmann::json paths;
    paths["reachable"] = out.route.reachable;
    if (!out.route.reachable) paths["reason"] = out.route.reason;
    paths["paths"] = nlohmann::json::array();
    for (const auto& p : out.route.paths)
        paths["paths"].push_back({{"length_m", p.terms.length}, {"cost", p.cost}, {"nodes", p.nodes},
                                  {"min_width_m", p.minWidth}, {"uses_stairs", p.usesStairs}});
    paths["chosen"] = out.route.chosen;
    WS_TRY(writeText(dir / "paths.json", paths.dump(2) + "\n"));
    out.files.push_back("paths.json");
    if (!out.route.reachable)
        return host::Error::badInput("route: goal unreachable for profile '" + query.profile.name + "': " + out.route.reason);
    WS_TRY(writeText(dir / "trajectory.csv", trajectoryCsv(out.route.trajectory, o)));
    out.files.push_back("trajectory.csv");

    {
        // synthesiseWalk times itself ("micro level").
        host::WalkConfig cfg = walkCfg;
        if (query.profile.stairStepTo) cfg.stairPattern = host::StairPattern::StepTo;
        auto w = host::synthesiseWalk(ctx, cfg, ms.model, out.route.trajectory, subject.gait, subject.gait.motion.body);
        if (!w) return w.error().withContext("walk");
        out.walk = std::move(*w);
    }
    // The motion in world coordinates for the files: the pelvis positions carry the model's origin.
    host::DhmMotion world = out.walk.motion;
    world.name = "walk";
    for (auto& f : world.frames) {
        f[static_cast<int>(host::DhmDof::PelvisX)] += o.x;
        f[static_cast<int>(host::DhmDof::PelvisY)] += o.y;
        f[static_cast<int>(host::DhmDof::PelvisZ)] += o.z;
    }
    WS_TRY(host::writeMotionBvh(dir / "motion.bvh", world));
    WS_TRY(host::writeJointAnglesCsv(dir / "joint_angles.csv", world));
    WS_TRY(writeText(dir / "footprints.csv", footprintsCsv(out.walk, o)));
    out.metrics = walkStageMetrics(out.walk, out.route);
    out.metrics["subject"] = subject.subject.id;
    out.metrics["reference"] = subject.gait.motion.name;
    out.metrics["profile"] = query.profile.name;
    out.metrics["stride_m"] = walkCfg.stride > 0 ? walkCfg.stride : subject.gait.strideLength;
    out.metrics["origin"] = {o.x, o.y, o.z};
    WS_TRY(writeText(dir / "metrics.json", out.metrics.dump(2) + "\n"));
    for (const char* f : {"motion.bvh", "joint_angles.csv", "footprints.csv", "metrics.json"}) out.files.push_back(f);
    return out;
}

} // namespace cli

#include "cli.h"
#include "report/report_html.h"

#include <iostream>

namespace cli {

int runMainJob(host::Context& ctx, const MainJob& job) {
    const std::string& cmd = job.command;
    std::error_code ec;
    fs::create_directories(job.out, ec);
    if (ec)
        return fail(cmd,
                    host::Error::badInput("cannot create output folder '" + job.out.string() + "': " + ec.message()));

    // 1. The environment model and its graph.
    ModelStage ms;
    std::string device = "cpu";
    const fs::path modelDir = job.modelDir ? *job.modelDir : job.out / "model";
    if (job.modelDir) {
        host::ScopedTimer t(ctx, "load model");
        auto loaded = loadModelStage(*job.modelDir);
        if (!loaded) return fail(cmd, loaded.error());
        ms = std::move(*loaded);
        device = ms.model.device.empty() ? "unknown" : ms.model.device;
    } else {
        if (!job.cloud) return fail(cmd, host::Error::badInput("no scans and no model folder given"));
        auto dev = openModelDevice(ctx, job.model.device);
        if (!dev) return fail(cmd, dev.error());
        device = dev->name;
        auto built = runModelStage(ctx, job.model, job.graph, *job.cloud, *dev, modelDir, job.extra);
        if (!built) return fail(cmd, built.error());
        ms = std::move(*built);
    }
    std::cout << "model: " << ms.model.points.size() << " points, " << ms.model.surfaces.size() << " walk surfaces; graph: "
              << ms.graph.nodes.size() << " nodes, " << ms.graph.edges.size() << " edges, " << ms.graph.barriers.size()
              << " barriers (" << (job.modelDir ? *job.modelDir : modelDir).string() << ")\n";

    // 2. The subject.
    auto subject = loadSubject(ctx, job.subject, job.subjectsDir);
    if (!subject) return fail(cmd, subject.error());

    // 3. Route and walk.
    auto walked = runWalkStage(ctx, ms, *subject, job.query, job.route, job.walk, job.out);
    host::ReportData report;
    report.title = "walkscan: " + subject->subject.id + " walks through " + job.sceneName;
    report.scene = job.sceneName;
    report.subject = subject->subject.id + (subject->subject.source.empty() ? "" : " (" + subject->subject.source + ")");
    report.device = device;
    report.model = &ms.model;
    report.graph = &ms.graph;
    report.reference = &subject->gait;
    report.notes = job.notes;
    report.files = {"model/model.json", "model/points.ply", "model/grid.vdb", "model/graph.json", "model/graph.bin"};
    if (!walked) {
        // Keep what was written and say why in the report too.
        report.notes.push_back("stopped: " + walked.error().message);
        report.timings = ctx.timings();
        (void)host::writeReport(ctx, report, job.out);
        return fail(cmd, walked.error());
    }
    report.route = &walked->route;
    report.walk = &walked->walk;
    report.metrics = walked->metrics;
    for (const auto& f : walked->files) report.files.push_back(f);
    std::cout << "walk: " << walked->walk.metrics.steps << " steps, " << walked->walk.motion.frames.size() << " frames, "
              << walked->walk.metrics.pathLength << " m in " << walked->walk.metrics.duration << " s"
              << (walked->walk.reachedGoal ? "" : " (goal not reached)") << "\n";

    // 4. The report.
    {
        host::ScopedTimer t(ctx, "report");
        report.timings = ctx.timings();
        auto written = host::writeReport(ctx, report, job.out);
        if (!written) return fail(cmd, written.error());
    }
    std::cout << timingTable(ctx.timings(), cmd + " timings");
    if (!walked->walk.steps.empty()) {
        double sum = 0;
        for (const auto& s : walked->walk.steps) sum += s.computeSeconds;
        std::printf("micro level per step: %.3f ms (mean of %zu steps)\n", 1e3 * sum / double(walked->walk.steps.size()),
                    walked->walk.steps.size());
    }
    std::cout << "report: " << fs::absolute(job.out / "report.html").string() << "\n";
    return EXIT_OK;
}

} // namespace cli
