// walkscan batch: many walks from a CSV manifest, each model built once, resumable, with a summary table.
#include "cli.h"
#include "commands.h"

#include "pipeline/batch.h"
#include "pipeline/pipeline.h"

#include <cstdio>
#include <filesystem>
#include <iostream>

namespace cli {

int cmdBatch(std::span<const std::string> args) {
    static const CommandSpec SPEC{
        "batch",
        "MANIFEST.csv -o DIR [--jobs N] [--subjects DIR] [--voxel M | --density N]",
        "Walk every row of a CSV manifest (subjects, ability profiles, routes, models) and summarise the walks.",
        "The manifest's first line names its columns, in any order: model (or scan), subject, profile, start, goal,\n"
        "and optionally stride and preference. model is a model folder (walkscan model) or a scan file, which is\n"
        "modelled once into DIR/models/NN-NAME and shared by its rows; subject is 'builtin', a clip file (.bvh, .c3d)\n"
        "or an id from --subjects; profile is adult, elderly, wheelchair or a JSON file; start and goal are world\n"
        "metres, quoted \"X,Y,Z\" or X Y Z; stride is metres (empty: the subject's own); preference is shortest\n"
        "(default), fewest-turns, widest or avoid-stairs. Relative paths are from the manifest's folder; lines\n"
        "starting with # are comments. Example:\n"
        "  model,subject,profile,start,goal,stride\n"
        "  scans/narrow.ply,builtin,adult,\"2.5,1,0\",\"8.5,1,0\",\n"
        "  scans/narrow.ply,builtin,elderly,\"8.5,1,0\",\"12.5,2.5,0\",0.6\n"
        "Each row writes DIR/walks/NNN-SUBJECT-PROFILE (the walk's files as 'walkscan walk' writes them, and\n"
        "batch_row.json); a folder is written under a temporary name and renamed when whole, so a re-run skips the\n"
        "rows already done. The summary is DIR/batch.csv and DIR/batch.html, one row per walk: reached, reason,\n"
        "length, steps, duration, speed, barriers met, narrowest width and the joint-angle difference to the\n"
        "subject's clip. A row that fails (a missing file, an unreachable goal) is reported there with its reason\n"
        "and the others still run; the exit status is 0 then. A malformed manifest exits 2 naming the line.",
        {{"output", "DIR", "output folder (required)", false, 'o'},
         {"jobs", "N", "walks run at once, threads (default 1)"},
         {"subjects", "DIR", "gait database folder for subject ids"},
         {"voxel", "M", "voxel size in metres of the models built from scans"},
         {"density", "N", "target points per m^2 of the models built from scans (default 1000)"}},
        1,
        1};
    int code = EXIT_OK;
    auto parsed = parseOrExit(SPEC, args, code);
    if (!parsed) return code;
    if (!parsed->has("output")) return fail("batch", host::Error::badInput("-o DIR is required"));
    if (parsed->has("voxel") && parsed->has("density"))
        return fail("batch", host::Error::badInput("give --voxel or --density, not both"));
    auto jobs = parsed->number("jobs", 1);
    if (!jobs) return fail("batch", jobs.error());
    if (!(*jobs >= 1 && *jobs <= 1024 && *jobs == static_cast<int>(*jobs)))
        return fail("batch",
                    host::Error::badInput("--jobs " + *parsed->get("jobs") + " is not a whole number in [1, 1024]"));
    host::PipelineConfig cfg;
    auto voxel = parsed->number("voxel", 0);
    auto density = parsed->number("density", 1000);
    if (!voxel) return fail("batch", voxel.error());
    if (!density) return fail("batch", density.error());
    cfg.model.grid.voxelSize = *voxel;
    cfg.model.grid.density = *density;

    auto rows = host::readBatchManifest(parsed->positional[0]);
    if (!rows) return fail("batch", rows.error());
    auto ctx = makeConsoleContext(false);
    host::BatchOptions options;
    options.out = *parsed->get("output");
    options.jobs = static_cast<unsigned>(*jobs);
    if (auto d = parsed->get("subjects")) options.subjectsDir = *d;
    auto done = host::runBatch(*ctx, cfg, *rows, options);
    if (!done) return fail("batch", done.error());

    std::printf("%zu rows: %zu walked, %zu skipped (complete), %zu failed\n", done->rows.size(), done->walked,
                done->skipped, done->failed);
    for (size_t i = 0; i < done->rows.size(); ++i) {
        const auto& r = done->rows[i];
        if (!r.ok)
            std::printf("  %s: failed: %s\n", r.row.name.c_str(), r.reason.c_str());
        else
            std::printf("  %s: %s, %.2f m, %d steps, %.2f m/s%s\n", r.row.name.c_str(),
                        r.reached ? "reached" : "stopped", r.length, r.steps, r.speed, r.skipped ? " (skipped)" : "");
    }
    const auto out = std::filesystem::absolute(options.out);
    std::printf("summary: %s, %s\n", (out / "batch.csv").string().c_str(), (out / "batch.html").string().c_str());
    return EXIT_OK;
}

} // namespace cli
