// Report inputs: what the stages produced, gathered for report.html, for the CLI's job and the viewer's export.
#include "pipeline/pipeline.h"

namespace host {

ReportData reportInputs(const BuiltModel& model, const WalkOutput* walk) {
    ReportData r;
    r.model = model.model.get();
    r.graph = model.graph.get();
    if (!walk) return r;
    if (walk->subject) {
        const SubjectEntry& s = walk->subject->subject;
        r.subject = s.id + (s.source.empty() ? "" : " (" + s.source + ")");
        r.reference = &walk->subject->gait;
    }
    r.route = walk->route.get();
    r.walk = &walk->walk;
    r.metrics = walk->metrics;
    r.files = walk->files;
    return r;
}

Status writeReportStage(Context& ctx, const ReportData& data, const std::filesystem::path& dir) {
    ScopedTimer t(ctx, "report");
    auto written = writeReport(ctx, data, dir);
    if (!written) return written.error();
    return Ok{};
}

} // namespace host
