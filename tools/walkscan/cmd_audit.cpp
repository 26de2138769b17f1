// walkscan audit: a model folder measured against an accessibility standard.
#include "cli.h"
#include "commands.h"

#include "core/parse.h"
#include "pipeline/pipeline.h"

#include <cstdio>
#include <filesystem>
#include <iostream>

namespace cli {

int cmdAudit(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "audit",
        "MODEL [--standard ada2010|din18040|japan-bf|FILE.json] [--profile NAME|FILE]... [--from X,Y,Z] -o DIR "
        "[--json]",
        "Measure every door, threshold, change in level, narrow passage, ramp and stair of a model against an "
        "accessibility standard, and which walk surfaces each profile reaches.",
        "Writes DIR/audit.json, audit.csv, audit.html (with images/audit_plan.png) and audit.bcfzip (BCF 2.1: one "
        "topic per failing finding). A standard FILE.json overrides any value of its \"base\" (default ada2010): "
        "{\"base\": \"din18040\", \"values\": {\"door_clear_width_min\": 0.95}}; an unknown key or a value that is "
        "not a number exits 2 naming it. --profile may repeat (default adult, elderly and wheelchair). --from is in "
        "world metres (default: the largest walk surface). docs/design/audit.md describes the measurements.",
        {{"standard", "ID|FILE", "ada2010 (default), din18040, japan-bf, or a JSON file"},
         {"profile", "NAME|FILE", "ability profile whose reachability is judged (repeatable)", true},
         {"from", "X,Y,Z", "where reachability starts, world metres"},
         {"scan-noise", "M", "range noise of the scanner, one sigma (default 0.003)"},
         {"output", "DIR", "output folder", false, 'o'},
         {"json", "", "print audit.json on stdout"}},
        1,
        1};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    if (!parsed->has("output")) return fail("audit", host::Error::badInput("-o DIR is required"));
    const bool json = parsed->has("json");
    auto ctx = makeConsoleContext(json);
    host::AuditRequest request;
    request.standard = parsed->getOr("standard", "ada2010");
    if (parsed->has("profile")) request.profiles = parsed->all("profile");
    if (auto f = parsed->get("from")) {
        auto p = host::parseVec3(*f, "--from");
        if (!p) return fail("audit", p.error());
        request.from = *p;
    }
    auto noise = parsed->number("scan-noise", request.config.scanNoise);
    if (!noise) return fail("audit", noise.error());
    request.config.scanNoise = *noise;
    // The standard and the profiles are checked before the model is read.
    if (auto s = host::loadStandard(request.standard); !s) return fail("audit", s.error());
    for (const auto& p : request.profiles)
        if (auto r = host::loadProfile(p); !r) return fail("audit", r.error());

    host::Result<host::BuiltModel> model = host::Error::runtime("no model");
    {
        host::ScopedTimer t(*ctx, "load model");
        // The audit reads each point's voxel from the point itself: grid.vdb (0.4 s on the 7 M office) is not read.
        model = host::loadModelFolder(parsed->positional[0], true, false);
    }
    if (!model) return fail("audit", model.error());
    auto audit = host::runAuditStage(*ctx, *model, request);
    if (!audit) return fail("audit", audit.error());
    const std::filesystem::path out = *parsed->get("output");
    host::Result<std::vector<std::string>> files = host::Error::runtime("not written");
    {
        host::ScopedTimer t(*ctx, "write");
        files = host::writeAuditFiles(*audit, *model->model, model->graph.get(), out);
    }
    if (!files) return fail("audit", files.error());
    if (json) {
        std::cout << host::auditJson(*audit).dump(2) << "\n";
        return EXIT_OK;
    }
    std::printf("audit against %s: %zu findings, %zu fail\n", audit->standard.name.c_str(), audit->findings.size(),
                audit->failCount());
    for (size_t i = 0; i < audit->findings.size(); ++i) {
        const host::Finding& f = audit->findings[i];
        std::printf("  %3zu %-4s %-16s %-44s %9.4f %s (limit %s %.4f, %s)\n", i + 1, f.pass ? "pass" : "FAIL",
                    host::findingKindName(f.kind), f.element.c_str(), f.measured, f.unit.c_str(),
                    f.isMinimum ? ">=" : "<=", f.limit, f.clause.c_str());
    }
    for (const auto& p : audit->reachability) {
        size_t n = 0;
        for (const auto& s : p.surfaces) n += s.reachable;
        std::printf("  %s reaches %zu of %zu walk surfaces\n", p.profile.c_str(), n, p.surfaces.size());
    }
    for (const auto& f : *files) std::printf("wrote %s\n", (out / f).string().c_str());
    std::cout << timingTable(ctx->timings(), "audit timings");
    return EXIT_OK;
}

} // namespace cli
