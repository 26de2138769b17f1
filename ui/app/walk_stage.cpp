#include "ui/app/walk_stage.h"

#include "gait/database.h"

namespace ui {

host::Result<std::shared_ptr<const WalkOutput>> computeWalk(host::Context& ctx, const host::EnvironmentModel& model,
                                                            const host::NavGraph& graph, const WalkRequest& request,
                                                            const std::filesystem::path& subjectFolder) {
    auto out = std::make_shared<WalkOutput>();
    // 1. Macro level: the route and its pelvis trajectory.
    auto route = planWalkRoute(ctx, model, graph, request);
    if (!route) return route.error();
    if (!(*route)->reachable) return host::Error::badInput("the goal cannot be reached: " + (*route)->reason);
    out->route = *route;

    // 2. The subject's gait reference.
    if (request.subject.empty() || request.subject == "builtin") {
        auto g = host::defaultReferenceGait(ctx);
        if (!g) return g.error();
        out->reference = std::move(*g);
    } else {
        if (subjectFolder.empty())
            return host::Error::badInput("subject '" + request.subject + "': list a gait database folder first");
        auto db = host::openGaitDatabase(subjectFolder);
        if (!db) return db.error();
        const host::SubjectEntry* s = db->find(request.subject);
        if (!s) return host::Error::badInput("subject '" + request.subject + "' is not in " + subjectFolder.string());
        auto g = host::analyseSubject(ctx, *s);
        if (!g) return g.error();
        out->reference = std::move(g->gait);
    }
    if (ctx.isCancelled()) return host::Error::cancelled();

    // 3. Micro level along the trajectory.
    host::WalkConfig cfg;
    cfg.stride = request.stride;
    auto walk =
        host::synthesiseWalk(ctx, cfg, model, out->route->trajectory, out->reference, out->reference.motion.body);
    if (!walk) return walk.error();
    out->walk = std::move(*walk);
    return std::shared_ptr<const WalkOutput>(std::move(out));
}

} // namespace ui
