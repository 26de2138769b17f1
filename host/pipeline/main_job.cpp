// The main job: model, subjects, walks and the report, each writing its files as soon as it ends.
#include "pipeline/out_of_core_stage.h"
#include "pipeline/pipeline.h"

#include <map>
#include <system_error>
#include <utility>

namespace host {

namespace fs = std::filesystem;

Result<MainJobOutput> runMainJob(Context& ctx, const PipelineConfig& cfg, const MainJob& job) {
    if (job.walks.empty()) return Error::badInput("the job has no walk");
    std::error_code ec;
    fs::create_directories(job.out, ec);
    if (ec) return Error::badInput("cannot create output folder '" + job.out.string() + "': " + ec.message());
    MainJobOutput out;

    // 1. The environment model and its graph: built into OUT/model (kept even when the graph fails), or loaded.
    if (job.modelDir) {
        ScopedTimer t(ctx, "load model");
        auto loaded = loadModelFolder(*job.modelDir);
        if (!loaded) return loaded.error();
        out.model = std::move(*loaded);
        out.modelDir = *job.modelDir;
        out.device = out.model.model->device.empty() ? "unknown" : out.model.model->device;
    } else {
        if (!job.outOfCore && !job.cloud) return Error::badInput("no scans and no model folder given");
        out.modelDir = job.out / "model";
        ModelFolderJob folder;
        folder.dir = out.modelDir;
        if (job.outOfCore)
            folder.scans = &job.scans, folder.outOfCore = &*job.outOfCore;
        else
            folder.cloud = job.cloud;
        folder.accelerator = job.accelerator;
        folder.extra = [&job] { return job.extra; };
        auto built = buildModelFolder(ctx, cfg, folder);
        if (!built) return built.error();
        out.model = std::move(*built);
        out.device = job.deviceName;
    }
    if (auto g = out.model.requireGraph(); !g) return g.error();

    // 1b. The accessibility audit of the model, beside the report (audit.json, .csv, .html, .bcfzip).
    std::string auditSection;
    std::vector<std::string> auditFiles;
    if (job.audit) {
        auto audit = runAuditStage(ctx, out.model, *job.audit);
        if (!audit) return audit.error();
        auto written = writeAuditFiles(*audit, *out.model.model, out.model.graph.get(), job.out);
        if (!written) return written.error();
        auditFiles = *written;
        auditSection = auditHtmlSection(*audit, "images/audit_plan.png");
        out.audit = std::move(*audit);
    }

    // 2. The report, written at the end or where a later stage stops.
    // Keyed by subject id and the commanded stride: a stride picks the level gait of a subject with several clips.
    auto strideOf = [&](const MainJobWalk& w) { return w.stride > 0 ? w.stride : cfg.walk.stride; };
    std::map<std::pair<std::string, double>, std::shared_ptr<const SubjectGait>> subjects;
    auto report = [&](const WalkOutput* walk, const std::string& stopped) -> Status {
        ReportData r = reportInputs(out.model, walk);
        if (auto s = subjects.find({job.walks[0].subject, strideOf(job.walks[0])}); !walk && s != subjects.end()) {
            const SubjectEntry& e = s->second->subject;
            r.subject = e.id + (e.source.empty() ? "" : " (" + e.source + ")");
            r.reference = &s->second->gait;
        }
        r.title = "walkscan: " + (walk && walk->subject ? walk->subject->subject.id : job.walks[0].subject) +
                  " walks through " + job.sceneName;
        r.scene = job.sceneName;
        r.device = out.device;
        r.notes = job.notes;
        if (!stopped.empty()) r.notes.push_back("stopped: " + stopped);
        std::vector<std::string> files = {"model/model.json", "model/points.ply", "model/grid.vdb", "model/graph.json",
                                          "model/graph.bin"};
        for (const auto& w : out.walks) {
            const size_t i = static_cast<size_t>(&w - out.walks.data());
            const fs::path sub = job.walks[i].subdir;
            for (const auto& f : w.files) files.push_back(sub.empty() ? f : (sub / f).string());
        }
        files.insert(files.end(), auditFiles.begin(), auditFiles.end());
        r.files = std::move(files);
        r.auditSection = auditSection;
        for (size_t i = 1; i < out.walks.size(); ++i)
            r.otherWalks.push_back({job.walks[i].name.empty() ? job.walks[i].subdir.string() : job.walks[i].name,
                                    job.walks[i].subdir.string(), out.walks[i].metrics});
        r.timings = ctx.timings();
        return writeReportStage(ctx, r, job.out);
    };

    // 3. The subjects (each id and commanded stride once) and the walks, in order.
    for (const auto& w : job.walks) {
        if (subjects.count({w.subject, strideOf(w)})) continue;
        auto s = loadSubject(ctx, w.subject, job.subjectsDir, strideOf(w));
        if (!s) {
            (void)report(nullptr, s.error().message);
            return s.error();
        }
        subjects[{w.subject, strideOf(w)}] = *s;
    }
    for (const auto& w : job.walks) {
        WalkRequest request{w.query, subjects.at({w.subject, strideOf(w)}), w.stride,
                            w.subdir.empty() ? job.out : job.out / w.subdir};
        fs::create_directories(request.outDir, ec);
        if (ec) return Error::runtime("cannot create output folder '" + request.outDir.string() + "': " + ec.message());
        auto walked = runWalkStage(ctx, cfg, out.model, request);
        if (!walked) {
            // Keep what was written and say why in the report too.
            (void)report(out.walks.empty() ? nullptr : &out.walks[0], walked.error().message);
            return walked.error();
        }
        out.walks.push_back(std::move(*walked));
    }

    // 4. The report.
    WS_TRY(report(&out.walks[0], ""));
    return out;
}

} // namespace host
