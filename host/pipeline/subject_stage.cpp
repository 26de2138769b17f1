// Subjects: the one place a subject id becomes an analysed gait reference, and the listing of a gait database.
#include "pipeline/pipeline.h"

#include <system_error>

namespace host {

namespace fs = std::filesystem;

Result<std::shared_ptr<const SubjectGait>> loadSubject(Context& ctx, const std::string& id,
                                                       const std::optional<fs::path>& subjectsDir, double stride,
                                                       const GaitConfig& gait) {
    SubjectEntry subject;
    std::error_code ec;
    if (id.empty() || id == "builtin") {
        subject = builtinSubject();
    } else if (fs::exists(id, ec)) {
        subject.id = fs::path(id).stem().string();
        subject.file = id;
    } else if (subjectsDir && !subjectsDir->empty()) {
        auto db = openGaitDatabase(*subjectsDir);
        if (!db) return db.error();
        const SubjectEntry* e = db->find(id);
        if (!e) return Error::badInput("subject '" + id + "' is not in the gait database " + subjectsDir->string());
        subject = *e;
    } else {
        return Error::badInput("--subject '" + id +
                               "' is neither 'builtin', a clip file, nor an id (give --subjects DIR)");
    }
    ScopedTimer t(ctx, "subject");
    auto g = stride > 0 ? analyseSubjectAtStride(ctx, subject, stride, gait) : analyseSubject(ctx, subject, gait);
    if (!g) return g.error();
    if (const std::string why = gaitUnusableReason(g->gait); !why.empty())
        return Error::badInput("subject '" + id + "': " + why);
    return std::shared_ptr<const SubjectGait>(std::make_shared<SubjectGait>(std::move(*g)));
}

Result<std::vector<SubjectRow>> listSubjects(Context& ctx, const fs::path& folder) {
    std::vector<SubjectEntry> entries = {builtinSubject()};
    if (!folder.empty()) {
        auto db = openGaitDatabase(folder);
        if (!db) return db.error();
        entries.insert(entries.end(), db->subjects.begin(), db->subjects.end());
    }
    std::vector<SubjectRow> rows;
    for (size_t i = 0; i < entries.size(); ++i) {
        if (ctx.isCancelled()) return Error::cancelled();
        ctx.progress("subjects", static_cast<double>(i) / static_cast<double>(entries.size()));
        SubjectRow row;
        row.entry = entries[i];
        auto g = analyseSubject(ctx, entries[i]);
        if (g) {
            row.speed = g->gait.speed;
            row.stride = g->gait.strideLength;
            row.cadence = g->gait.cadence;
            if (!row.entry.height && g->gait.motion.body.height > 0) row.entry.height = g->gait.motion.body.height;
        } else {
            row.error = g.error().message;
        }
        rows.push_back(std::move(row));
    }
    ctx.progress("subjects", 1.0);
    return rows;
}

} // namespace host
