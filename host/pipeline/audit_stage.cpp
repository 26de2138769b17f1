// The audit stage: the standard and profiles by name, the audit of the model and its graph.
#include "pipeline/pipeline.h"

namespace host {

Result<AuditResult> runAuditStage(Context& ctx, const BuiltModel& model, const AuditRequest& request) {
    auto graph = model.requireGraph();
    if (!graph) return graph.error();
    auto standard = loadStandard(request.standard);
    if (!standard) return standard.error();
    std::vector<AbilityProfile> profiles;
    for (const auto& name : request.profiles) {
        auto p = loadProfile(name);
        if (!p) return p.error();
        profiles.push_back(*p);
    }
    ScopedTimer t(ctx, "audit");
    return runAudit(ctx, request.config, *model.model, **graph, *standard, profiles, request.from);
}

} // namespace host
