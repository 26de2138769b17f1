// host/pipeline, the one orchestration the CLI and the viewer share: its decisions where they used to differ (a
// step height below the stair riser is refused, a failed graph keeps the model, files are in world coordinates) and
// several walks on one model.
#include "pipeline/pipeline.h"

#include "pipeline/batch.h"

#include "gait/database.h"
#include "gait/export.h"
#include "io/bvh_reader.h"
#include "io/ply_writer.h"
#include "scenes/scenes.h"

#include "test_data.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <thread>

using namespace host;
namespace fs = std::filesystem;

namespace {

// The "narrow" scene at 1.5 million points, offset by whole kilometres (so a file in local coordinates shows), and
// its model at 5 cm voxels, as the viewer's walk tests use it: built once for the tests below.
struct Narrow {
    PointCloud cloud;
    Result<BuiltModel> built = Error::runtime("not built");
};

const Narrow& narrow() {
    static Narrow* n = [] {
        auto* out = new Narrow;
        Context ctx;
        auto scene = scenes::loadPreset(ctx, "narrow");
        if (!scene) {
            out->built = scene.error();
            return out;
        }
        scenes::ScanConfig scfg;
        scfg.targetPoints = 1500000;
        scfg.offset = {2000, 3000, 100};
        auto scan = scenes::scanScene(ctx, scfg, *scene);
        if (!scan) {
            out->built = scan.error();
            return out;
        }
        out->cloud = std::move(scan->cloud);
        PipelineConfig cfg;
        cfg.model.device = Device::Cpu;
        cfg.model.grid.voxelSize = 0.05;
        out->built = runModelStage(ctx, cfg, out->cloud);
        return out;
    }();
    return *n;
}

const glm::dvec3 OFFSET{2000, 3000, 100};

TEST(PipelineGraphStage, RefusesAStepHeightBelowTheStairRiserNamingBoth) {
    NavGraphConfig g;
    g.stepHeight = 0.05;
    auto s = checkGraphConfig(g);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().code, ErrorCode::BadInput);
    EXPECT_NE(s.error().message.find("step height 0.05 m"), std::string::npos) << s.error().message;
    EXPECT_NE(s.error().message.find("stair riser height 0.1 m"), std::string::npos) << s.error().message;
    // The model stage refuses it before building anything, and does not lower the thresholds to fit.
    PipelineConfig cfg;
    cfg.graph.stepHeight = 0.05;
    Context ctx;
    auto built = runModelStage(ctx, cfg, PointCloud{});
    ASSERT_FALSE(built.ok());
    EXPECT_NE(built.error().message.find("stair riser"), std::string::npos) << built.error().message;
    EXPECT_TRUE(ctx.timings().empty()); // no stage ran
    // The default thresholds fit together.
    EXPECT_TRUE(checkGraphConfig(NavGraphConfig{}).ok());
}

TEST(PipelineModelStage, AFailedGraphKeepsTheModelAndSaysWhy) {
    const Narrow& n = narrow();
    ASSERT_TRUE(n.built.ok()) << n.built.error().message;
    PipelineConfig cfg;
    cfg.model.device = Device::Cpu;
    cfg.model.grid.voxelSize = 0.05;
    cfg.graph.minPassageWidth = 20; // outside the builder's (0, 10] m
    Context ctx;
    auto built = runModelStage(ctx, cfg, n.cloud);
    ASSERT_TRUE(built.ok()) << built.error().message;
    ASSERT_TRUE(built->model);
    EXPECT_GT(built->model->size(), 1000u);
    EXPECT_FALSE(built->graph);
    ASSERT_TRUE(built->graphError);
    EXPECT_NE(built->graphError->message.find("passage width"), std::string::npos) << built->graphError->message;
    // The folder is written without a graph; a stage that needs one says why there is none.
    const fs::path dir = testsupport::scratchDir("pipeline-no-graph") / "model";
    ASSERT_TRUE(writeModelFolder(*built, dir).ok());
    EXPECT_TRUE(fs::exists(dir / "model.json"));
    EXPECT_FALSE(fs::exists(dir / "graph.bin"));
    auto loaded = loadModelFolder(dir);
    ASSERT_TRUE(loaded.ok()) << loaded.error().message;
    auto graph = loaded->requireGraph();
    ASSERT_FALSE(graph.ok());
    EXPECT_NE(graph.error().message.find("graph.bin"), std::string::npos) << graph.error().message;
    auto route = runRouteStage(
        ctx, cfg.route, *loaded,
        *makeRouteQuery(OFFSET + glm::dvec3(6, 1, 0), OFFSET + glm::dvec3(9.2, 5, 0), "adult", "shortest"));
    ASSERT_FALSE(route.ok());
    EXPECT_EQ(route.error().code, ErrorCode::BadInput);
}

// Two walks on one model (two subjects' strides, two folders); each one's files are in world coordinates: the BVH
// read back gives the walk's local pelvis positions plus the model's origin.
TEST(PipelineWalkStage, SeveralWalksOnOneModelWriteWorldCoordinates) {
    const Narrow& n = narrow();
    ASSERT_TRUE(n.built.ok()) << n.built.error().message;
    const BuiltModel& model = *n.built;
    ASSERT_TRUE(model.graph) << (model.graphError ? model.graphError->message : "");
    Context ctx;
    auto subject = loadSubject(ctx, "builtin", std::nullopt);
    ASSERT_TRUE(subject.ok()) << subject.error().message;
    const fs::path dir = testsupport::scratchDir("pipeline-two-walks");
    fs::create_directories(dir / "a");
    fs::create_directories(dir / "b");
    auto query = makeRouteQuery(OFFSET + glm::dvec3(6, 1, 0), OFFSET + glm::dvec3(9.2, 5, 0), "adult", "shortest");
    ASSERT_TRUE(query.ok()) << query.error().message;
    auto back = makeRouteQuery(OFFSET + glm::dvec3(9.2, 5, 0), OFFSET + glm::dvec3(6, 1, 0), "adult", "shortest");
    ASSERT_TRUE(back.ok());
    const std::vector<WalkRequest> requests = {{*query, *subject, 0, dir / "a"}, {*back, *subject, 1.2, dir / "b"}};
    auto walks = runWalkStages(ctx, PipelineConfig{}, model, requests);
    ASSERT_EQ(walks.size(), 2u);
    for (size_t i = 0; i < walks.size(); ++i) {
        ASSERT_TRUE(walks[i].ok()) << i << ": " << walks[i].error().message;
        const WalkOutput& w = *walks[i];
        EXPECT_GT(w.walk.metrics.steps, 3) << i;
        for (const char* f :
             {"paths.json", "trajectory.csv", "motion.bvh", "joint_angles.csv", "footprints.csv", "metrics.json"})
            EXPECT_TRUE(fs::exists(requests[i].outDir / f)) << requests[i].outDir / f;
        auto clip = readBvh(requests[i].outDir / "motion.bvh");
        ASSERT_TRUE(clip.ok()) << clip.error().message;
        auto motion = dhmMotionFromClip(*clip);
        ASSERT_TRUE(motion.ok()) << motion.error().message;
        ASSERT_EQ(motion->frames.size(), w.walk.motion.frames.size());
        const glm::dvec3 o = model.model->origin;
        for (size_t f : {size_t(0), w.walk.motion.frames.size() / 2, w.walk.motion.frames.size() - 1}) {
            const auto& local = w.walk.motion.frames[f];
            const auto& world = motion->frames[f];
            // The BVH stores positions with a few decimals (written text): within a millimetre.
            EXPECT_NEAR(world[size_t(DhmDof::PelvisX)], local[size_t(DhmDof::PelvisX)] + o.x, 1e-3) << i << " " << f;
            EXPECT_NEAR(world[size_t(DhmDof::PelvisY)], local[size_t(DhmDof::PelvisY)] + o.y, 1e-3) << i << " " << f;
            EXPECT_NEAR(world[size_t(DhmDof::PelvisZ)], local[size_t(DhmDof::PelvisZ)] + o.z, 1e-3) << i << " " << f;
        }
        // The walk starts near its request's start, in world metres.
        const auto& f0 = motion->frames.front();
        EXPECT_LT(std::hypot(f0[size_t(DhmDof::PelvisX)] - requests[i].query.start.x,
                             f0[size_t(DhmDof::PelvisY)] - requests[i].query.start.y),
                  0.8);
    }
    EXPECT_NEAR((*walks[1]).metrics["stride_m"].get<double>(), 1.2, 1e-12);
    // One request without a subject fails alone; the others still walk.
    auto mixed = runWalkStages(ctx, PipelineConfig{}, model, {{*query, nullptr, 0, {}}, {*query, *subject, 0, {}}});
    ASSERT_EQ(mixed.size(), 2u);
    EXPECT_FALSE(mixed[0].ok());
    EXPECT_TRUE(mixed[1].ok()) << mixed[1].error().message;
}

// The walk-point grid is built data of the model: built once, on first use, and shared by every walk on the model
// and by the model's copies (batch rows, bench DHMs, several walks), also when several threads ask at once; a copy
// whose model was replaced indexes its own model.
TEST(PipelineWalkStage, TheModelsWalkPointGridIsBuiltOnceAndShared) {
    const Narrow& n = narrow();
    ASSERT_TRUE(n.built.ok()) << n.built.error().message;
    const BuiltModel copy = *n.built;
    std::vector<std::shared_ptr<const WalkPointGrid>> seen(4);
    std::vector<std::thread> threads;
    for (size_t t = 0; t < seen.size(); ++t)
        threads.emplace_back([&, t] {
            auto g = (t % 2 ? copy : *n.built).walkPointGrid();
            if (g) seen[t] = *g;
        });
    for (auto& t : threads) t.join();
    ASSERT_TRUE(seen[0]);
    for (const auto& g : seen) EXPECT_EQ(g.get(), seen[0].get());
    size_t walkPoints = 0;
    for (auto f : n.built->model->isWalk) walkPoints += f != 0;
    EXPECT_EQ(seen[0]->size(), walkPoints);

    // Another model in a copy: its own grid (half the walk points), never the first model's.
    BuiltModel other = copy;
    auto half = std::make_shared<EnvironmentModel>(*copy.model);
    size_t kept = 0;
    for (size_t i = 0; i < half->isWalk.size(); ++i)
        if (half->isWalk[i] && (i % 2)) half->isWalk[i] = 0;
    for (auto f : half->isWalk) kept += f != 0;
    other.model = half;
    auto g = other.walkPointGrid();
    ASSERT_TRUE(g.ok()) << g.error().message;
    EXPECT_NE(g->get(), seen[0].get());
    EXPECT_EQ((*g)->size(), kept);
    EXPECT_LT(kept, walkPoints);

    // No walk points: BadInput, as WalkPointGrid::build says.
    BuiltModel none = copy;
    auto bare = std::make_shared<EnvironmentModel>(*copy.model);
    std::fill(bare->isWalk.begin(), bare->isWalk.end(), 0);
    none.model = bare;
    auto empty = none.walkPointGrid();
    ASSERT_FALSE(empty.ok());
    EXPECT_EQ(empty.error().code, ErrorCode::BadInput);
}

// The main job (walkscan run, batch) out of core: the scan streamed from its file and modelled tile by tile gives the
// in-memory job's model and walk, and model.json records the tiles.
TEST(PipelineMainJob, OutOfCoreGivesTheInMemoryModelAndWalk) {
    Context ctx;
    auto scene = scenes::loadPreset(ctx, "narrow");
    ASSERT_TRUE(scene.ok()) << scene.error().message;
    scenes::ScanConfig scfg;
    scfg.targetPoints = 200000;
    auto scan = scenes::scanScene(ctx, scfg, *scene);
    ASSERT_TRUE(scan.ok()) << scan.error().message;
    const fs::path dir = testsupport::scratchDir("pipeline-out-of-core");
    const fs::path ply = dir / "narrow.ply";
    ASSERT_TRUE(writePly(ply, scan->cloud).ok());
    auto query = makeRouteQuery(glm::dvec3(6, 1, 0), glm::dvec3(9.2, 5, 0), "adult", "shortest");
    ASSERT_TRUE(query.ok()) << query.error().message;
    PipelineConfig cfg;
    cfg.model.device = Device::Cpu;
    std::string ids[2];
    int steps[2] = {0, 0};
    for (int outOfCore = 0; outOfCore < 2; ++outOfCore) {
        MainJob job;
        job.out = dir / (outOfCore ? "ooc" : "in-memory");
        job.walks.push_back({*query, "builtin", 0, {}, {}});
        job.audit.reset();
        job.sceneName = "narrow";
        PointCloud cloud;
        if (outOfCore) {
            job.scans = {{ply, {}, {}}};
            OutOfCoreConfig ooc;
            ooc.maxMemory = 1e9;
            ooc.tileBricks = 2;
            job.outOfCore = ooc;
        } else {
            auto c = readScanStage(ctx, {{ply, {}, {}}});
            ASSERT_TRUE(c.ok()) << c.error().message;
            cloud = std::move(*c);
            job.cloud = &cloud;
        }
        auto done = runMainJob(ctx, cfg, job);
        ASSERT_TRUE(done.ok()) << done.error().message;
        ASSERT_EQ(done->walks.size(), 1u);
        EXPECT_TRUE(done->walks[0].walk.reachedGoal);
        steps[outOfCore] = done->walks[0].walk.metrics.steps;
        std::ifstream f(job.out / "model" / "model.json");
        const auto j = nlohmann::json::parse(f);
        ids[outOfCore] = j.value("content_id", "");
        EXPECT_EQ(j.contains("out_of_core"), bool(outOfCore));
        if (outOfCore) {
            EXPECT_GT(j["out_of_core"]["tiles"].get<int>(), 1);
        }
    }
    EXPECT_FALSE(ids[0].empty());
    EXPECT_EQ(ids[0], ids[1]);
    EXPECT_EQ(steps[0], steps[1]);
}

// The model folder's points.ply and grid.vdb are written while the graph is built (buildModelFolder): a finished
// build leaves the folder whole, with `extra` in model.json; a build cancelled in the graph stage, after the write
// began, abandons it: no folder, and no temporary folder beside it.
TEST(PipelineModelFolder, IsWrittenWholeOrAbandonedWithTheGraphStage) {
    Context scanCtx;
    auto scene = scenes::loadPreset(scanCtx, "narrow");
    ASSERT_TRUE(scene.ok()) << scene.error().message;
    scenes::ScanConfig scfg;
    scfg.targetPoints = 200000;
    auto scan = scenes::scanScene(scanCtx, scfg, *scene);
    ASSERT_TRUE(scan.ok()) << scan.error().message;
    PipelineConfig cfg;
    cfg.model.device = Device::Cpu;
    const fs::path root = testsupport::scratchDir("pipeline-model-folder");
    auto entries = [](const fs::path& d) {
        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(d)) names.push_back(e.path().filename().string());
        return names;
    };
    ModelFolderJob job;
    job.cloud = &scan->cloud;
    job.extra = [] { return nlohmann::json{{"note", "kept"}}; };
    {
        Context ctx;
        job.dir = root / "whole" / "model";
        auto built = buildModelFolder(ctx, cfg, job);
        ASSERT_TRUE(built.ok()) << built.error().message;
        ASSERT_TRUE(built->graph);
        EXPECT_EQ(entries(root / "whole"), std::vector<std::string>{"model"});
        for (const char* f : {"points.ply", "grid.vdb", "model.json", "graph.bin", "graph.json"})
            EXPECT_TRUE(fs::exists(job.dir / f)) << f;
        std::ifstream f(job.dir / "model.json");
        EXPECT_EQ(nlohmann::json::parse(f).value("note", ""), "kept");
    }
    {
        // Cancelled as the graph stage starts, when the background write has begun in its temporary folder.
        Context* self = nullptr;
        std::vector<std::string> whileWriting;
        const fs::path parent = root / "cancelled";
        fs::create_directories(parent);
        Context ctx({}, [&](std::string_view stage, double) {
            if (stage != "graph" || self->isCancelled()) return;
            whileWriting = entries(parent);
            self->cancel();
        });
        self = &ctx;
        job.dir = parent / "model";
        auto built = buildModelFolder(ctx, cfg, job);
        ASSERT_FALSE(built.ok());
        EXPECT_EQ(built.error().code, ErrorCode::Cancelled);
        ASSERT_EQ(whileWriting.size(), 1u);
        EXPECT_EQ(whileWriting[0].rfind(".model.writing-", 0), 0u) << whileWriting[0];
        EXPECT_TRUE(entries(parent).empty());
    }
}

// The main job (walkscan run, demo) passes each walk's commanded stride to loadSubject (issue 18): a subject of two
// level clips whose strides differ (the built-in gait on a 1.6 m and a 1.9 m body) walks the blend picked at that
// stride, once per id and stride; a walk without a stride takes the first level clip.
TEST(PipelineMainJob, EachWalksStridePicksItsSubjectsLevelGait) {
    const Narrow& n = narrow();
    ASSERT_TRUE(n.built.ok()) << n.built.error().message;
    const fs::path dir = testsupport::scratchDir("pipeline-main-job-strides");
    const fs::path db = dir / "db";
    fs::create_directories(db);
    for (const auto& [file, height] : {std::pair{"h160.bvh", 1.6}, std::pair{"h190.bvh", 1.9}}) {
        DefaultGaitConfig g;
        g.cycles = 4;
        g.height = height;
        ASSERT_TRUE(writeMotionBvh(db / file, defaultGaitMotion(g)).ok());
    }
    {
        std::ofstream m(db / "manifest.json");
        m << R"({"subjects": [{"id": "walker", "clips": [{"file": "h160.bvh"}, {"file": "h190.bvh"}]}]})";
    }
    Context ctx;
    auto first = loadSubject(ctx, "walker", db);
    auto longer = loadSubject(ctx, "walker", db, 5.0);
    ASSERT_TRUE(first.ok() && longer.ok());
    const double s0 = (*first)->gait.strideLength, s1 = (*longer)->gait.strideLength;
    ASSERT_GT(s1, s0 * 1.1) << "the taller body's stride is longer";
    const double mid = 0.5 * (s0 + s1);
    ASSERT_TRUE(writeModelFolder(*n.built, dir / "model").ok());
    auto query = makeRouteQuery(OFFSET + glm::dvec3(6, 1, 0), OFFSET + glm::dvec3(9.2, 5, 0), "adult", "shortest");
    ASSERT_TRUE(query.ok()) << query.error().message;
    MainJob job;
    job.out = dir / "out";
    job.modelDir = dir / "model";
    job.subjectsDir = db;
    job.audit.reset();
    job.sceneName = "narrow";
    job.walks.push_back({*query, "walker", 0, "plain", {}});
    job.walks.push_back({*query, "walker", mid, "mid", "mid"});
    job.walks.push_back({*query, "walker", mid, "mid2", "mid again"});
    auto done = runMainJob(ctx, PipelineConfig{}, job);
    ASSERT_TRUE(done.ok()) << done.error().message;
    ASSERT_EQ(done->walks.size(), 3u);
    ASSERT_TRUE(done->walks[0].subject && done->walks[1].subject);
    EXPECT_NEAR(done->walks[0].subject->gait.strideLength, s0, 1e-9) << "without a stride: the first level clip";
    EXPECT_NEAR(done->walks[1].subject->gait.strideLength, mid, 1e-6) << "the blend at the commanded stride";
    EXPECT_EQ(done->walks[1].subject, done->walks[2].subject) << "one subject per id and stride";

    // walkscan batch likewise: the row with a stride walks the blend (its metrics.json names the blended clips).
    std::vector<BatchRow> rows(2);
    for (size_t i = 0; i < rows.size(); ++i) {
        rows[i].line = i + 2;
        rows[i].source = "model";
        rows[i].sourcePath = dir / "model";
        rows[i].subject = "walker";
        rows[i].start = OFFSET + glm::dvec3(6, 1, 0);
        rows[i].goal = OFFSET + glm::dvec3(9.2, 5, 0);
        rows[i].name = "00" + std::to_string(i + 1) + "-walker-adult";
    }
    rows[1].stride = mid;
    BatchOptions options;
    options.out = dir / "batch";
    options.subjectsDir = db;
    auto summary = runBatch(ctx, PipelineConfig{}, rows, options);
    ASSERT_TRUE(summary.ok()) << summary.error().message;
    for (size_t i = 0; i < rows.size(); ++i) {
        ASSERT_TRUE(summary->rows[i].ok) << i << ": " << summary->rows[i].reason;
        std::ifstream f(options.out / "walks" / rows[i].name / "metrics.json");
        const auto j = nlohmann::json::parse(f);
        EXPECT_EQ(j.value("reference", "").find("blended") != std::string::npos, i == 1) << j.value("reference", "");
    }
}

TEST(PipelineSubjects, UnknownSubjectWithoutADatabaseIsBadInput) {
    Context ctx;
    auto s = loadSubject(ctx, "nobody", std::nullopt);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().code, ErrorCode::BadInput);
    EXPECT_NE(s.error().message.find("'nobody'"), std::string::npos) << s.error().message;
}

} // namespace
