// walkscan register: scans without poses aligned to the first one: a 4x4 pose per scan, its overlap and residual RMS.
#include "cli.h"
#include "commands.h"

#include "pipeline/pipeline.h"

#include <cstdio>
#include <iostream>

namespace cli {

namespace {

const CommandSpec& registerSpec() {
    static const CommandSpec SPEC{
        "register",
        "SCAN... -o DIR [--voxel M] [--min-overlap F] [--approximate-poses] [--json]",
        "Align scans without poses: a 4x4 pose per scan into the first scan's frame, levelled.",
        "Each scan is down-sampled to voxels with PCA normals and levelled on its dominant floor normal; its yaw "
        "comes\n"
        "from the wall directions, its position from the walls' plan and the floor heights, refined by point-to-plane\n"
        "ICP against the scans registered before it, then against all the others (docs/design/register.md). DIR gets\n"
        "register.json (pose, overlap, residual RMS per scan) and NN-STEM.pose.txt per scan, the format\n"
        "'walkscan model --transform SCAN=FILE' reads. A scan that does not register (overlap too small, ICP not\n"
        "converged, no floor) is listed with the reason and gets no pose; the command then exits with 2.",
        {{"output", "DIR", "folder to write register.json and the pose files into (required)", false, 'o'},
         {"voxel", "M", "sample voxel in metres, [0.01, 1] (default 0.05)"},
         {"min-overlap", "F", "a scan registers when this fraction of it lies on the others, (0, 1] (default 0.1)"},
         {"approximate-poses", "",
          "the scans' own poses (E57 poses, --stations-out files) are approximate, within 10 deg of yaw and 1 m: "
          "every scan is refined from there against all the others at once, in the frame they agree on, instead of "
          "searched from nothing"},
         {"json", "", "print register.json on stdout instead of the table"},
         {"verbose", "", "more log lines on stderr"}},
        1,
        SIZE_MAX};
    return SPEC;
}

std::string fixed(double v, int decimals) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return buf;
}

host::Result<host::RegisterConfig> registerConfigFromArgs(const ParsedArgs& args) {
    host::RegisterConfig cfg;
    auto voxel = args.number("voxel", cfg.sample.voxelSize);
    auto overlap = args.number("min-overlap", cfg.minOverlap);
    for (auto* r : {&voxel, &overlap})
        if (!r->ok()) return r->error();
    if (!(*voxel >= 0.01 && *voxel <= 1)) return host::Error::badInput("--voxel must be in [0.01, 1] m");
    if (!(*overlap > 0 && *overlap <= 1)) return host::Error::badInput("--min-overlap must be in (0, 1]");
    cfg.sample.voxelSize = *voxel;
    cfg.minOverlap = *overlap;
    cfg.approximatePoses = args.has("approximate-poses");
    // The ICP's last match distance follows the voxel: a sample lies within a voxel of its surface.
    cfg.icp.endDistance = std::max(cfg.icp.endDistance, *voxel);
    return cfg;
}

} // namespace

int cmdRegister(std::span<const std::string> args) {
    int code = EXIT_OK;
    auto parsed = parseOrExit(registerSpec(), args, code);
    if (!parsed) return code;
    const bool json = parsed->has("json");
    if (!parsed->has("output")) return fail("register", host::Error::badInput("missing -o DIR"));
    if (parsed->positional.size() < 2)
        return fail("register", host::Error::badInput("registration needs at least two scans, got " +
                                                      std::to_string(parsed->positional.size())));
    auto cfg = registerConfigFromArgs(*parsed);
    if (!cfg) return fail("register", cfg.error());
    std::vector<std::filesystem::path> scans(parsed->positional.begin(), parsed->positional.end());

    auto ctx = makeConsoleContext(json, parsed->has("verbose"));
    auto reg = host::runRegisterStage(*ctx, *cfg, scans);
    if (!reg) return fail("register", reg.error());
    nlohmann::json timings = nlohmann::json::object();
    for (const auto& t : ctx->timings()) timings[t.stage] = t.seconds;
    timings["total"] = ctx->totalSeconds();
    const std::filesystem::path out = *parsed->get("output");
    if (auto st = host::writeRegistration(*reg, out, timings); !st) return fail("register", st.error());

    if (json) {
        std::cout << host::registrationJson(*reg, timings).dump(2) << "\n";
    } else {
        std::cout << "registration: " << (out / "register.json").string() << " (voxel " << fixed(reg->voxelSize, 3)
                  << " m)\n";
        for (const auto& s : reg->scans) {
            std::cout << "  " << s.source << ": ";
            if (!s.registered) {
                std::cout << "NOT REGISTERED: " << s.reason << "\n";
                continue;
            }
            const glm::dvec3 t(s.pose[3]);
            std::cout << "overlap " << fixed(100 * s.overlap, 1) << " %, rms " << fixed(1000 * s.rms, 2) << " mm, tilt "
                      << fixed(s.tiltDeg, 3) << " deg, " << s.iterations << " ICP iterations, translation "
                      << fixed(t.x, 3) << ", " << fixed(t.y, 3) << ", " << fixed(t.z, 3) << " m\n";
            const auto& r = s.residual;
            std::cout << "    full resolution on the overlap: rms " << fixed(1000 * r.rms, 2) << " mm on the "
                      << fixed(100 * r.inlierFraction, 1) << " % within " << fixed(1000 * r.inlierThreshold, 0)
                      << " mm (" << r.overlapPoints << " points), walls " << fixed(1000 * r.wallRms, 2) << " mm ("
                      << r.wallPoints << " points); the scan's own noise floor " << fixed(1000 * s.noise.rms, 2)
                      << " mm\n";
        }
        std::cout << timingTable(ctx->timings()) << std::flush;
    }
    if (!reg->allRegistered())
        return fail("register", host::Error::badInput("not every scan registered: " + reg->failures()));
    return EXIT_OK;
}

} // namespace cli
