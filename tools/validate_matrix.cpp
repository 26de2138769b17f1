// The acceptance matrix of the micro level's fidelity (issue 18), as one table: `validate` with reference = target on
// every clip under mocap/ and gaitlab/ of the data folder, then every ordered pair of different trials of one style
// among the Bandai dataset-2 clips (reference A, target B). Each row gives the DHM's errors after normalisation by
// each walk's own detected events, the event timing offsets, the realised stride, and for the pairs the replay
// baseline (A's own curves against B) and the difference, and A's curves changed for B's speed against B (adRep).
//
//   validate_matrix [DATA_DIR] [OPTION...]    (--help lists the options: the table OPTIONS below)
// DATA_DIR defaults to $WALKSCAN_DATA, else ../shared/data beside the source tree. Exit 2 when it holds no clips or an
// option is not valid, 1 when a clip or pair fails the acceptance.
#include "walk/validate.h"

#include "gait/speed_norms.h"

#include "walkscan/version.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

using namespace host;
namespace fs = std::filesystem;

namespace {

// The acceptance's thresholds (reference = target): every hip DOF max 3°, RMS 1.5°; knee max 5°; stride 1 %; events
// within one of the target's frames.
constexpr double HIP_MAX = 3.0, HIP_RMS = 1.5, KNEE_MAX = 5.0, STRIDE_PCT = 1.0;

std::vector<fs::path> clipsUnder(const fs::path& dir) {
    std::vector<fs::path> out;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return out;
    for (const auto& e : fs::recursive_directory_iterator(dir, ec)) {
        const std::string ext = e.path().extension().string();
        if (e.is_regular_file() && (ext == ".bvh" || ext == ".c3d")) out.push_back(e.path());
    }
    std::sort(out.begin(), out.end());
    return out;
}

// "dataset-2_walk_normal_001.bvh" -> "normal"; empty for other names.
std::string bandaiStyle(const fs::path& p) {
    const std::string n = p.stem().string(), pre = "dataset-2_walk_";
    if (n.rfind(pre, 0) != 0) return {};
    const std::string rest = n.substr(pre.size());
    const auto us = rest.rfind('_');
    return us == std::string::npos ? std::string{} : rest.substr(0, us);
}

const GaitReference* gaitOf(const fs::path& p, const GaitConfig& gc,
                            std::map<std::string, std::unique_ptr<GaitReference>>& cache) {
    auto& g = cache[p.string()];
    if (!g) {
        Context ctx;
        auto r = gaitFromClipFile(ctx, p, gc);
        if (!r) {
            std::fprintf(stderr, "%s: %s\n", p.string().c_str(), r.error().message.c_str());
            return nullptr;
        }
        g = std::make_unique<GaitReference>(std::move(r).value());
    }
    return g.get();
}

double hipWorst(const std::vector<JointDifference>& e, bool rms) {
    double w = 0;
    for (const auto& j : e)
        if (j.dof.rfind("hip_", 0) == 0) w = std::max(w, rms ? j.rmsDeg : j.maxDeg);
    return w;
}
double hipRotationMax(const std::vector<JointDifference>& e) {
    double w = 0;
    for (const auto& j : e)
        if (j.dof.rfind("hip_", 0) == 0 && j.dof.find("internal_rotation") != std::string::npos)
            w = std::max(w, j.maxDeg);
    return w;
}

// Per DOF (by events and by the synthesised phase) and per event kind, for --detail.
void printDetail(const ValidationResult& r) {
    const EventValidation& ev = r.byEvents;
    for (size_t i = 0; i < ev.errors.size() && i < r.errors.size(); ++i)
        if (ev.errors[i].dof.find("hip_") == 0 || ev.errors[i].dof.find("knee_") == 0 ||
            ev.errors[i].dof.find("ankle_") == 0)
            std::printf("    %-28s events max %6.2f rms %6.2f | phase max %6.2f rms %6.2f\n", ev.errors[i].dof.c_str(),
                        ev.errors[i].maxDeg, ev.errors[i].rmsDeg, r.errors[i].maxDeg, r.errors[i].rmsDeg);
    for (const EventOffset& o : ev.offsets)
        std::printf("    %s %s: mean %+.1f ms, max |%.1f| ms, %d paired\n",
                    o.kind == GaitEventKind::InitialContact ? "heel strike" : "toe-off",
                    o.foot == Side::Left ? "left" : "right", o.meanMs, o.maxAbsMs, o.matched);
    std::printf("    DHM steps %zu (detected %d left-led, %d right-led), stride by events %.3f m, by footprints %.3f "
                "m, target %.3f m\n",
                r.walk.steps.size(), ev.dhmSteps[0], ev.dhmSteps[1], ev.dhmStride, r.dhmStride, r.targetStride);
    std::printf("    target's stance feet per step: heel slide %.3f m, forefoot %.3f m (of a %.3f m step)\n",
                r.targetFootTravel.heelSlide, r.targetFootTravel.forefoot, 0.5 * r.targetStride);
}

// --speed-model: the Schwartz 2008 slopes (gait/speed_norms.h) against the subjects' own change of angle with speed,
// over the Bandai dataset-2 pairs of one style. Per joint (both legs pooled, at each leg's own cycle phase: the
// leading leg's cycle is 0.5·φ of the step, the other's 0.5 + 0.5·φ) and per 10 % of the cycle: the subjects' slope,
// the least-squares line through the origin of the target's step curves less the reference's (each normalised by its
// own detected events, as the evaluator takes them) against the change of dimensionless speed, and the norms' slope
// there (degrees per unit of v*); then over the pairs whose speeds differ by 5 % or more, the RMS of that difference
// before and after adding the norms' change (slope × Δv*) to the reference's curves, and the gain k = Σ Δ·m / Σ m²
// that the norms' change m would need to fit the pairs best (1: the norms' size, < 0: the wrong sign).
struct SpeedModelRow {
    double sxy = 0, sxx = 0; // Δangle·Δv*, Δv*² (subjects' slope)
    double wxy = 0, wxx = 0, w2 = 0,
           wr2 = 0; // the DHM's: Δ·Δv*, Δv*², and over the pairs ≥ 5 % apart Σ Δ_DHM², Σ (Δ − Δ_DHM)²
    int nWalk = 0;
    double norm = 0;               // Σ norms' slope
    double d2 = 0, r2 = 0, dm = 0; // Σ Δ², Σ (Δ − m)², Σ Δ·m, pairs with |speed change| ≥ 5 %
    double m2 = 0;                 // Σ m²
    int n = 0, nBig = 0;
};

void printSpeedModel(const std::map<std::string, std::vector<fs::path>>& styles, const ValidateConfig& cfg,
                     std::map<std::string, std::unique_ptr<GaitReference>>& cache) {
    const GaitConfig& gc = cfg.gait;
    std::map<std::string, std::array<std::array<PhaseCurve, DHM_DOFS>, 2>> own; // the DHM at the reference's speed
    constexpr int BINS = 10, SAMPLES = 50;
    constexpr double RAD = 180.0 / 3.14159265358979323846;
    const SpeedNorms& norms = builtinSpeedNorms();
    const std::array<std::array<DhmDof, 2>, NORM_JOINTS> dofs = {{
        {DhmDof::HipLFlexion, DhmDof::HipRFlexion},
        {DhmDof::HipLAbduction, DhmDof::HipRAbduction},
        {DhmDof::HipLRotation, DhmDof::HipRRotation},
        {DhmDof::KneeLFlexion, DhmDof::KneeRFlexion},
        {DhmDof::AnkleLDorsiflexion, DhmDof::AnkleRDorsiflexion},
    }};
    const char* names[NORM_JOINTS] = {"hip flexion", "hip abduction", "hip rotation", "knee flexion",
                                      "ankle dorsiflex"};
    std::array<std::array<SpeedModelRow, BINS>, NORM_JOINTS> rows{};
    for (const auto& [style, list] : styles)
        for (const auto& a : list)
            for (const auto& b : list) {
                if (a == b) continue;
                const GaitReference *ga = gaitOf(a, gc, cache), *gb = gaitOf(b, gc, cache);
                if (!ga || !gb) continue;
                const double dv =
                    dimensionlessSpeed(gb->strideLength * gb->cadence / 120.0, gb->motion.body.legLength(Side::Left)) -
                    dimensionlessSpeed(ga->strideLength * ga->cadence / 120.0, ga->motion.body.legLength(Side::Left));
                const bool big = std::abs(gb->speed / ga->speed - 1) >= 0.05;
                // The DHM's own change: its walk at the target (the target's body, path and speed) less its walk
                // with the reference as its own target, each by its own detected events.
                const std::array<std::array<PhaseCurve, DHM_DOFS>, 2>* dhmA = nullptr;
                std::array<std::array<PhaseCurve, DHM_DOFS>, 2> dhmB{};
                if (big) {
                    Context ctx;
                    if (!own.count(a.string()))
                        if (auto r = validateWalk(ctx, cfg, *ga, *ga)) own[a.string()] = r->byEvents.dhmStepCurves;
                    auto r = validateWalk(ctx, cfg, *ga, *gb);
                    if (r && own.count(a.string())) dhmA = &own[a.string()], dhmB = r->byEvents.dhmStepCurves;
                }
                for (int lead = 0; lead < 2; ++lead)
                    for (int leg = 0; leg < 2; ++leg)
                        for (int j = 0; j < NORM_JOINTS; ++j) {
                            const size_t d = size_t(dofs[size_t(j)][size_t(leg)]);
                            const PhaseCurve &ca = ga->stepCurves[size_t(lead)][d],
                                             &cb = gb->stepCurves[size_t(lead)][d];
                            if (ca.mean.empty() || cb.mean.empty()) continue;
                            for (int k = 0; k < SAMPLES; ++k) {
                                const double phi = (k + 0.5) / SAMPLES;
                                const double cycle = leg == lead ? 0.5 * phi : 0.5 + 0.5 * phi;
                                const double delta = (cb.at(phi) - ca.at(phi)) * RAD;
                                const double slope = norms.slopeAt(NormJoint(j), cycle), m = slope * dv;
                                SpeedModelRow& r = rows[size_t(j)][std::min(BINS - 1, int(cycle * BINS))];
                                r.sxy += delta * dv, r.sxx += dv * dv, r.norm += slope, ++r.n;
                                if (big)
                                    r.d2 += delta * delta, r.r2 += (delta - m) * (delta - m), r.dm += delta * m,
                                        r.m2 += m * m, ++r.nBig;
                                const PhaseCurve* wa = dhmA ? &(*dhmA)[size_t(lead)][d] : nullptr;
                                const PhaseCurve& wb = dhmB[size_t(lead)][d];
                                if (wa && !wa->mean.empty() && !wb.mean.empty()) {
                                    const double w = (wb.at(phi) - wa->at(phi)) * RAD;
                                    r.wxy += w * dv, r.wxx += dv * dv, r.w2 += w * w,
                                        r.wr2 += (delta - w) * (delta - w);
                                    ++r.nWalk;
                                }
                            }
                        }
            }
    std::printf("speed model: subjects' slope (target less reference against dv*) and the norms' (deg per unit v*); "
                "over the pairs >= 5 %% apart: RMS of the difference before / after the norms' change, gain k\n");
    std::printf("%-16s %9s %9s %9s %8s %8s %7s %9s %8s %8s\n", "joint", "cycle %", "subjects", "norms", "rms", "+norms",
                "k", "DHM", "DHMrms", "-DHM");
    for (int j = 0; j < NORM_JOINTS; ++j) {
        SpeedModelRow all{};
        for (int b = 0; b < BINS; ++b) {
            const SpeedModelRow& r = rows[size_t(j)][size_t(b)];
            if (!r.n) continue;
            std::printf("%-16s %4d-%-4d %+9.1f %+9.1f %8.2f %8.2f %+7.2f %+9.1f %8.2f %8.2f\n", names[j], 10 * b,
                        10 * b + 10, r.sxx > 0 ? r.sxy / r.sxx : 0.0, r.norm / r.n,
                        r.nBig ? std::sqrt(r.d2 / r.nBig) : 0.0, r.nBig ? std::sqrt(r.r2 / r.nBig) : 0.0,
                        r.m2 > 0 ? r.dm / r.m2 : 0.0, r.wxx > 0 ? r.wxy / r.wxx : 0.0,
                        r.nWalk ? std::sqrt(r.w2 / r.nWalk) : 0.0, r.nWalk ? std::sqrt(r.wr2 / r.nWalk) : 0.0);
            all.sxy += r.sxy, all.sxx += r.sxx, all.norm += r.norm, all.n += r.n, all.d2 += r.d2, all.r2 += r.r2,
                all.dm += r.dm, all.m2 += r.m2, all.nBig += r.nBig, all.wxy += r.wxy, all.wxx += r.wxx, all.w2 += r.w2,
                all.wr2 += r.wr2, all.nWalk += r.nWalk;
        }
        std::printf("%-16s %9s %+9.1f %+9.1f %8.2f %8.2f %+7.2f %+9.1f %8.2f %8.2f\n", names[j], "all",
                    all.sxx > 0 ? all.sxy / all.sxx : 0.0, all.n ? all.norm / all.n : 0.0,
                    all.nBig ? std::sqrt(all.d2 / all.nBig) : 0.0, all.nBig ? std::sqrt(all.r2 / all.nBig) : 0.0,
                    all.m2 > 0 ? all.dm / all.m2 : 0.0, all.wxx > 0 ? all.wxy / all.wxx : 0.0,
                    all.nWalk ? std::sqrt(all.w2 / all.nWalk) : 0.0, all.nWalk ? std::sqrt(all.wr2 / all.nWalk) : 0.0);
    }
    std::printf("\n");
}

// What the command line asks for.
struct MatrixOptions {
    fs::path data;
    bool same = true, pairs = true, detail = false, speedModel = false;
    std::string only; // the clips whose path holds it
    ValidateConfig cfg;
};

// One command-line option: its name, the argument it takes (nullptr: none), what it does, and how it sets the
// options; apply returns false where the argument is not valid.
struct Option {
    const char* name;
    const char* arg;
    const char* help;
    bool (*apply)(MatrixOptions& o, const char* arg);
};

const Option OPTIONS[] = {
    {"--same-only", nullptr, "reference = target only",
     [](MatrixOptions& o, const char*) { return o.pairs = false, true; }},
    {"--pairs-only", nullptr, "the cross-trial pairs only",
     [](MatrixOptions& o, const char*) { return o.same = false, true; }},
    {"--twist", nullptr,
     "WalkConfig::stanceFootTwist on (the flat stance foot twisting about its contact point; the default)",
     [](MatrixOptions& o, const char*) { return o.cfg.walk.stanceFootTwist = true, true; }},
    {"--no-twist", nullptr, "WalkConfig::stanceFootTwist off",
     [](MatrixOptions& o, const char*) { return o.cfg.walk.stanceFootTwist = false, true; }},
    {"--exact-stride", nullptr, "WalkConfig::exactStride on",
     [](MatrixOptions& o, const char*) { return o.cfg.walk.exactStride = true, true; }},
    {"--no-heel-settle", nullptr,
     "ValidateConfig::heelSettle off (the level footprint where the key-frame at contact holds the heel, the walk's "
     "default)",
     [](MatrixOptions& o, const char*) { return o.cfg.heelSettle = false, true; }},
    {"--forefoot-advance", nullptr,
     "ValidateConfig::forefootAdvance on (the level footprint moved on by the clip's stance ball's advance from foot "
     "flat to the contact)",
     [](MatrixOptions& o, const char*) { return o.cfg.forefootAdvance = true, true; }},
    {"--no-speed-adaptation", nullptr,
     "WalkConfig::speedAdaptation off (the swing knee gains instead of the Schwartz 2008 knee slope)",
     [](MatrixOptions& o, const char*) { return o.cfg.walk.speedAdaptation = false, true; }},
    {"--no-swing-knee-gains", nullptr,
     "WalkConfig::swingKneeGain and swingKneeGainShorter 0 (with --no-speed-adaptation the walk keeps the clip's "
     "key-frame angles at any speed)",
     [](MatrixOptions& o, const char*) {
         return o.cfg.walk.swingKneeGain = o.cfg.walk.swingKneeGainShorter = 0, true;
     }},
    {"--stride-heading", nullptr,
     "GaitConfig::strideHeading on for the clips' and the DHM's analyses alike (each step's heading over its stride; "
     "the default)",
     [](MatrixOptions& o, const char*) { return o.cfg.gait.strideHeading = true, true; }},
    {"--no-stride-heading", nullptr,
     "GaitConfig::strideHeading off (the pelvis's direction at mid-step, the walk's default)",
     [](MatrixOptions& o, const char*) { return o.cfg.gait.strideHeading = false, true; }},
    {"--contact-span", nullptr,
     "ValidateConfig::contactSpan (the clips' curves over their first to last contact, the span the DHM's walk covers)",
     [](MatrixOptions& o, const char*) { return o.cfg.contactSpan = true, true; }},
    {"--no-refine-events", nullptr,
     "GaitConfig::refineEvents off (Zeni's events alone) for the clips' and the DHM's analyses alike",
     [](MatrixOptions& o, const char*) { return o.cfg.gait.refineEvents = false, true; }},
    {"--only", "TEXT", "keep the clips whose path holds TEXT",
     [](MatrixOptions& o, const char* arg) { return o.only = arg, true; }},
    {"--detail", nullptr, "print each clip's DOF, events and the target's stance-foot travel",
     [](MatrixOptions& o, const char*) { return o.detail = true, true; }},
    {"--speed-model", nullptr,
     "print the norms' and the DHM's change of angle with speed against the trial pairs' own, and run nothing else",
     [](MatrixOptions& o, const char*) { return o.speedModel = true, true; }},
};

void printUsage(std::FILE* to) {
    std::fprintf(to, "usage: validate_matrix [DATA_DIR] [OPTION...]\n"
                     "DATA_DIR defaults to $WALKSCAN_DATA, else ../shared/data beside the source tree.\n");
    for (const Option& op : OPTIONS) {
        const std::string name = std::string(op.name) + (op.arg ? std::string(" ") + op.arg : std::string());
        std::fprintf(to, "  %-24s %s\n", name.c_str(), op.help);
    }
}

// The options into o; 0 to go on, else the exit status (2: a bad option, after the usage; -1: --help shown).
int parseOptions(int argc, char** argv, MatrixOptions& o) {
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
            printUsage(stdout);
            return -1;
        }
        if (argv[i][0] != '-') {
            o.data = argv[i];
            continue;
        }
        const Option* op = std::find_if(std::begin(OPTIONS), std::end(OPTIONS),
                                        [&](const Option& x) { return !std::strcmp(x.name, argv[i]); });
        if (op == std::end(OPTIONS)) {
            std::fprintf(stderr, "validate_matrix: unknown option %s\n", argv[i]);
            printUsage(stderr);
            return 2;
        }
        if (op->arg && i + 1 >= argc) {
            std::fprintf(stderr, "validate_matrix: %s needs %s\n", op->name, op->arg);
            return 2;
        }
        const char* arg = op->arg ? argv[++i] : nullptr;
        if (!op->apply(o, arg)) {
            std::fprintf(stderr, "validate_matrix: %s %s: not valid (%s)\n", op->name, arg ? arg : "", op->help);
            return 2;
        }
    }
    return 0;
}

// Reference = target on every clip; the number of clips that fail the acceptance or do not walk.
int runSame(const MatrixOptions& o, const std::vector<fs::path>& clips,
            std::map<std::string, std::unique_ptr<GaitReference>>& cache) {
    int failures = 0;
    std::printf("reference = target, normalised by each walk's detected events (deg; events ms; stride %%)\n");
    std::printf("%-40s %6s %6s %6s %6s %6s %7s %7s %7s %6s %6s %6s\n", "clip", "hipMax", "hipRms", "hipRot", "knMax",
                "ankMax", "evMax", "frame", "stride", "slip", "soleSl", "legRms");
    int rows = 0, pass = 0;
    // #18's event timing over the clips: each clip's mean offset per foot and kind (|·|, split by kind), the largest
    // of those, and the clips whose largest single offset is within one of the target's frames (the acceptance).
    double offSum[2] = {0, 0}, offLargest = 0;
    int offCount[2] = {0, 0}, withinFrame = 0;
    for (const auto& p : clips) {
        const GaitReference* g = gaitOf(p, o.cfg.gait, cache);
        if (!g) continue;
        Context ctx;
        auto r = validateWalk(ctx, o.cfg, *g, *g);
        const std::string name = fs::relative(p, o.data).string();
        if (!r) {
            std::printf("%-40s error: %s\n", name.c_str(), r.error().message.c_str());
            ++failures;
            continue;
        }
        const EventValidation& ev = r->byEvents;
        const double stridePct = 100 * (ev.dhmStride / ev.targetStride - 1);
        const bool ok = hipWorst(ev.errors, false) <= HIP_MAX && hipWorst(ev.errors, true) <= HIP_RMS &&
                        ev.summary.kneeMaxDeg <= KNEE_MAX && std::abs(stridePct) <= STRIDE_PCT &&
                        ev.maxAbsOffsetMs <= ev.targetFrameMs && r->walk.metrics.footSlipMm <= 1.0;
        ++rows, pass += ok;
        for (const EventOffset& e : ev.offsets) {
            if (e.matched == 0 || !std::isfinite(e.meanMs)) continue;
            const int k = e.kind == GaitEventKind::InitialContact ? 0 : 1;
            offSum[k] += std::abs(e.meanMs), ++offCount[k];
            offLargest = std::max(offLargest, std::abs(e.meanMs));
        }
        withinFrame += ev.maxAbsOffsetMs <= ev.targetFrameMs;
        std::printf("%-40s %6.2f %6.2f %6.2f %6.2f %6.2f %7.1f %7.1f %+7.2f %6.2f %6.3f %6.2f %s\n", name.c_str(),
                    hipWorst(ev.errors, false), hipWorst(ev.errors, true), hipRotationMax(ev.errors),
                    ev.summary.kneeMaxDeg, ev.summary.ankleMaxDeg, ev.maxAbsOffsetMs, ev.targetFrameMs, stridePct,
                    r->walk.metrics.footSlipMm, r->walk.metrics.solePointSlipMm, ev.summary.meanLegRmsDeg,
                    ok ? "pass" : "FAIL");
        if (o.detail) printDetail(*r);
    }
    std::printf("reference = target: %d of %d clips meet hip max %.0f/rms %.1f, knee max %.0f, stride %.0f %%, "
                "events 1 frame, contact slip 1 mm\n",
                pass, rows, HIP_MAX, HIP_RMS, KNEE_MAX, STRIDE_PCT);
    const auto meanOf = [](double sum, int n) { return n > 0 ? sum / n : std::numeric_limits<double>::quiet_NaN(); };
    std::printf("reference = target events: mean |offset| %.2f ms per clip, foot and kind (heel strikes %.2f, toe-offs "
                "%.2f), largest %.1f ms; every event within 1 frame on %d of %d clips\n\n",
                meanOf(offSum[0] + offSum[1], offCount[0] + offCount[1]), meanOf(offSum[0], offCount[0]),
                meanOf(offSum[1], offCount[1]), offLargest, withinFrame, rows);
    return rows - pass + failures;
}

// Every ordered pair of different trials of one Bandai style; the number of pairs that fail or do not walk.
int runPairs(const MatrixOptions& o, const std::vector<fs::path>& clips,
             std::map<std::string, std::unique_ptr<GaitReference>>& cache) {
    int failures = 0;
    std::map<std::string, std::vector<fs::path>> styles;
    for (const auto& p : clips)
        if (const std::string s = bandaiStyle(p); !s.empty()) styles[s].push_back(p);
    std::printf("cross-trial Bandai dataset-2 pairs (reference -> target), mean leg RMS after event "
                "normalisation (deg)\n");
    std::printf("%-24s %-24s %7s %7s %7s %7s %7s %7s\n", "reference", "target", "dSpeed%", "DHM", "replay", "DHM-rep",
                "knDHM", "adRep");
    int rows = 0, pass = 0;
    double diffSum = 0;
    for (const auto& [style, list] : styles) {
        if (list.size() < 2) continue;
        for (const auto& a : list)
            for (const auto& b : list) {
                if (a == b) continue;
                const GaitReference *ga = gaitOf(a, o.cfg.gait, cache), *gb = gaitOf(b, o.cfg.gait, cache);
                if (!ga || !gb) continue;
                Context ctx;
                auto r = validateWalk(ctx, o.cfg, *ga, *gb);
                if (!r) {
                    std::printf("%-24s %-24s error: %s\n", a.stem().string().c_str(), b.stem().string().c_str(),
                                r.error().message.c_str());
                    ++failures;
                    continue;
                }
                const EventValidation& ev = r->byEvents;
                const double dSpeed = 100 * (gb->speed / ga->speed - 1);
                const double diff = ev.summary.meanLegRmsDeg - ev.replaySummary.meanLegRmsDeg;
                // The acceptance: no worse than replay, and 1° better where the speeds differ by 10 % or more.
                const bool ok = std::abs(dSpeed) >= 10 ? diff <= -1.0 : diff <= 0.0;
                ++rows, pass += ok, diffSum += diff;
                std::printf("%-24s %-24s %+7.1f %7.2f %7.2f %+7.2f %7.2f %7.2f %s\n",
                            a.stem().string().substr(15).c_str(), b.stem().string().substr(15).c_str(), dSpeed,
                            ev.summary.meanLegRmsDeg, ev.replaySummary.meanLegRmsDeg, diff, ev.summary.kneeRmsDeg,
                            ev.adaptedReplaySummary.meanLegRmsDeg, ok ? "pass" : "FAIL");
                if (o.detail)
                    for (size_t i = 0; i < ev.errors.size(); ++i)
                        if (ev.errors[i].dof.find("hip_") == 0 || ev.errors[i].dof.find("knee_") == 0 ||
                            ev.errors[i].dof.find("ankle_") == 0)
                            std::printf("    %-28s rms DHM %5.2f replay %5.2f adapted replay %5.2f\n",
                                        ev.errors[i].dof.c_str(), ev.errors[i].rmsDeg, ev.replayErrors[i].rmsDeg,
                                        ev.adaptedReplayErrors[i].rmsDeg);
            }
    }
    std::printf("cross-trial: %d of %d pairs meet DHM <= replay (1 deg better where speeds differ >= 10 %%); mean "
                "DHM - replay %+.3f deg\n",
                pass, rows, rows > 0 ? diffSum / rows : std::numeric_limits<double>::quiet_NaN());
    return rows - pass + failures;
}

} // namespace

int main(int argc, char** argv) {
    MatrixOptions opt;
    if (const int rc = parseOptions(argc, argv, opt)) return rc < 0 ? 0 : rc;
    if (opt.data.empty()) {
        const char* env = std::getenv("WALKSCAN_DATA");
        opt.data = env && *env ? fs::path(env) : fs::path(WALKSCAN_DATA_DIR_DEFAULT);
    }
    std::vector<fs::path> clips = clipsUnder(opt.data / "mocap");
    for (const auto& p : clipsUnder(opt.data / "gaitlab")) clips.push_back(p);
    if (!opt.only.empty())
        std::erase_if(clips, [&](const fs::path& p) { return p.string().find(opt.only) == std::string::npos; });
    if (clips.empty()) {
        std::fprintf(stderr, "validate_matrix: %s: no .bvh or .c3d clips under mocap/ or gaitlab/%s\n",
                     opt.data.string().c_str(),
                     opt.only.empty() ? "" : (" whose path holds '" + opt.only + "'").c_str());
        return 2;
    }
    std::map<std::string, std::unique_ptr<GaitReference>> cache;
    if (opt.speedModel) { // the clips' analyses alone, no walks
        std::map<std::string, std::vector<fs::path>> styles;
        for (const auto& p : clips)
            if (const std::string s = bandaiStyle(p); !s.empty()) styles[s].push_back(p);
        printSpeedModel(styles, opt.cfg, cache);
        return 0;
    }
    int failures = 0;
    if (opt.same) failures += runSame(opt, clips, cache);
    if (opt.pairs) failures += runPairs(opt, clips, cache);
    return failures == 0 ? 0 : 1;
}
