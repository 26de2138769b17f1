#pragma once
// The accessibility audit: every door, threshold, change in level, narrow passage, ramp and stair of an environment
// model measured against a standard (ADA 2010, DIN 18040-1, the Japanese Barrier-Free Act, or a user's file), plus
// which walk surfaces each ability profile reaches and what blocks the others. Everything is measured from the model
// (points, normals, walk surfaces) and its navigation graph; a scene's truth is only for the tests.
//
//   auto standard = host::loadStandard("ada2010");                  // or a FILE.json overriding any value
//   auto audit = host::runAudit(ctx, {}, model, graph, *standard, profiles, from);
//   host::writeAuditFiles(*audit, model, &graph, dir);              // audit.json, .csv, .html, .bcfzip
//
// Design: docs/design/audit.md.

#include "core/context.h"
#include "core/result.h"
#include "model/environment_model.h"
#include "navgraph/navgraph.h"
#include "report/image.h"
#include "route/profile.h"

#include <glm/vec4.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace host {

// ── standards ────────────────────────────────────────────────────────────────────────────────────────────────────
/// One limit of a standard: a value in SI units (metres; slopes as rise/run) and the clause it comes from.
struct StandardValue {
    double value = 0;
    std::string clause;
};

/// A standard: its limits by key (door_clear_width_min, threshold_max, level_change_vertical_max,
/// level_change_bevelled_max, ramp_slope_max, ramp_slope_low_rise_max, ramp_low_rise_max, ramp_cross_slope_max,
/// ramp_rise_max, ramp_run_length_max, ramp_width_min, landing_length_min, corridor_width_min,
/// corridor_width_short_min, corridor_short_length_max, turning_diameter_min, stair_riser_min, stair_riser_max,
/// stair_tread_min, stair_uniformity_max, headroom_min, door_clear_height_min (a door's clear height; headroom_min
/// where unset), level_change_bevel_slope_max (the bevel of a change in level above level_change_vertical_max),
/// stair_open_riser_max (the open part of a riser, m; 0: open risers are not permitted). A key a standard does not
/// set is not checked.
struct Standard {
    std::string id;    ///< ada2010, din18040, japan-bf, or the file's stem
    std::string name;  ///< its title
    std::string notes; ///< what is and is not confirmed about its clauses, how a rule is judged ("notes" in the file)
    std::map<std::string, StandardValue> values;
    const StandardValue* find(const std::string& key) const;
};

/// The keys a standard may set (the list above).
const std::vector<std::string>& standardKeys();
/// The shipped standards' ids: ada2010, din18040, japan-bf.
std::vector<std::string> builtinStandards();

/// A shipped standard by id, or a JSON file: {"base": "ada2010" (default), "name": "...", "notes": "...", "values":
/// {KEY: NUMBER or
/// {"value": NUMBER, "clause": "..."}}} whose values override the base's (a key may also stand at the top level).
/// BadInput naming the file and the key: an unknown key, a value that is not a number, a negative value, an unknown
/// base; a file that does not parse.
Result<Standard> loadStandard(const std::string& idOrFile);

// ── the audit ────────────────────────────────────────────────────────────────────────────────────────────────────
/// Parameters of runAudit. Lengths in metres.
struct AuditConfig {
    /// Range noise of the scanner (m, one sigma), [0, 0.05]: with the voxel size it gives each finding's uncertainty.
    double scanNoise = 0.003;
    /// Height above a walk surface of the band searched for a door lintel (m): an opening is walkable floor under
    /// something solid at [lintelMin, lintelMax] above it, with walls at both ends. Limits: 1.5 <= min < max <= 3.
    double lintelMin = 1.9, lintelMax = 2.6;
    /// Walk points whose normal leans more than this from +Z (degrees) may belong to a ramp, (0.5, 20).
    double rampMinTiltDeg = 2.5;
    /// Smallest plan area of a ramp (m²), > 0.
    double rampMinArea = 0.8;
    /// Smallest change in level measured (m), [0.003, 0.1]: a strip of floor raised this much above a level floor on
    /// both sides. Below 2.5 sigma of a voxel centroid's height the floor's own noise would be reported.
    double levelChangeMin = 0.008;
    /// Corridors and passages: stretches of the free floor's medial axis at least corridorMinLength long (m, > 0; a
    /// doorway's stretch through its wall is shorter) whose clear width lies in [corridorMinWidth, corridorMaxWidth]
    /// (m, 0 < min < max; narrower is a gap between obstacles, wider a room). Limits: length in (0, 10], max <= 5.
    double corridorMinWidth = 0.3, corridorMaxWidth = 2.5, corridorMinLength = 1.0;
    /// Turning spaces: the largest clear circle whose centre lies within turningSearchRadius (m, (0, 2]) of the
    /// place (a corridor's end; in front of a door, the standard's diameter out from the wall), reported up to
    /// turningMaxDiameter (m, (0, 10]: beyond it the place is a room).
    double turningSearchRadius = 0.5, turningMaxDiameter = 3.0;
    /// Plan view ceiling: what lies more than this above the walk surface below it is left out (m), [1, 5].
    double planHeadroom = 2.2;
    /// Headroom along routes: places of walkable floor whose clear height is below this (m), [1.8, 5], are
    /// reported, passing or not (the standard's headroom_min plus 0.1 m where that is higher).
    double headroomReportBelow = 2.5;
};

enum class FindingKind : uint8_t {
    DoorWidth,
    Threshold,
    ChangeInLevel,
    CorridorWidth,
    TurningSpace,
    RampSlope,
    RampCrossSlope,
    RampRise,
    LandingLength,
    StairRiser,
    StairTread,
    Headroom,
    RampRunLength,
};
/// "door_width", "threshold", "change_in_level", "corridor_width", "turning_space", "ramp_slope",
/// "ramp_cross_slope", "ramp_rise", "landing_length", "stair_riser", "stair_tread", "headroom", "ramp_run_length".
const char* findingKindName(FindingKind kind);

/// One measured element against one limit.
struct Finding {
    FindingKind kind = FindingKind::DoorWidth;
    std::string element;             ///< what was measured, e.g. "door 2", "ramp 1 run", "stairs 1 riser 3"
    glm::dvec3 location{0};          ///< world metres, on the walk surface
    double measured = 0;             ///< SI: metres, or rise/run for slopes
    double uncertainty = 0;          ///< one sigma, same unit, from the voxel size and the scan noise
    std::string unit = "m";          ///< "m" or "ratio" (rise/run)
    std::string limitKey;            ///< the standard's key
    double limit = 0;                ///< the standard's value
    bool isMinimum = true;           ///< limit is a minimum (measured >= limit passes) or a maximum
    std::string clause;              ///< the standard's clause
    bool pass = true;                ///< measured satisfies the limit
    std::vector<std::string> routes; ///< profiles whose reachable region the finding lies in (from --from)
    double extent = 0;               ///< plan size of the element along its axis (m): a narrow stretch's length,
                                     ///< a ramp run's length, a tread's depth; 0 when not meaningful
    /// False where the model's voxel is too coarse to judge the element (a bevel's run, an open riser below one
    /// voxel): then `measured` is NaN, `pass` is false and `note` says why; such a finding neither passes nor fails.
    bool measurable = true;
    std::string note; ///< e.g. "not measurable at this voxel (32 mm; the bevel's run at the limit is 26 mm)"
    /// A measurable finding that does not satisfy its limit.
    bool fails() const { return measurable && !pass; }
};

/// One walk surface, or the part of one a profile does not reach (its nodes in one connected piece), and whether the
/// profile reaches it.
struct SurfaceReach {
    int32_t surfaceId = -1;
    glm::dvec3 centroid{0}; ///< world
    double area = 0;        ///< m²
    bool reachable = false;
    int32_t blockedBy = -1;      ///< index into AuditResult::findings of what blocks it, or -1 (unknown or none)
    std::string reason;          ///< why not, when unreachable (the graph's limit that binds)
    std::vector<uint32_t> nodes; ///< the graph's nodes of a part of a surface (empty: the whole surface)
};

struct ProfileReach {
    std::string profile;
    std::vector<SurfaceReach> surfaces;
};

struct AuditResult {
    Standard standard;
    AuditConfig config;
    double voxelSize = 0;
    glm::dvec3 origin{0}; ///< the model's origin (world of local 0)
    glm::dvec3 from{0};   ///< where reachability starts, world
    std::vector<Finding> findings;
    std::vector<ProfileReach> reachability;
    std::vector<StageTiming> timings;
    size_t failCount() const;
};

/// Measures the model against the standard. `profiles`: the ability profiles whose reachability is judged (empty:
/// none); `from`: the start of reachability in world metres (nullopt: the centroid of the largest walk surface).
/// Errors: BadInput for a config outside its limits, a model without points; Cancelled.
Result<AuditResult> runAudit(Context& ctx, const AuditConfig& cfg, const EnvironmentModel& model, const NavGraph& graph,
                             const Standard& standard, const std::vector<AbilityProfile>& profiles,
                             std::optional<glm::dvec3> from);

// ── outputs ──────────────────────────────────────────────────────────────────────────────────────────────────────
nlohmann::json auditJson(const AuditResult& audit);
std::string auditCsv(const AuditResult& audit);

/// The plan: the model below each storey's ceiling, the graph's edges faint, the findings numbered (failing red,
/// passing green). `focus`: crop to a square of `radius` metres around that world point (a finding's picture).
/// `belowCeiling`: belowCeilingMask(model, planHeadroom) when the caller draws many plans (null: computed here);
/// `heightRange` pointHeightRange(model) likewise (lowest above highest: computed here); `chunkBounds`
/// planChunkBounds(model) likewise (null: every point is looked at).
Image renderAuditPlan(const AuditResult& audit, const EnvironmentModel& model, const NavGraph* graph, int width,
                      std::optional<glm::dvec3> focus = std::nullopt, double radius = 3.0,
                      const std::vector<uint8_t>* belowCeiling = nullptr, glm::vec2 heightRange = {1, 0},
                      const std::vector<glm::vec4>* chunkBounds = nullptr);

/// The HTML fragment (plan image path relative to the page, table, reachability) used by audit.html and the report.
std::string auditHtmlSection(const AuditResult& audit, const std::string& planImage);

/// BCF 2.1 (buildingSMART) as a zip: bcf.version, and per failing finding a folder named by its topic GUID with
/// markup.bcf, viewpoint.bcfv (a perspective camera looking at the finding) and snapshot.png. Runtime errors name
/// the file. `belowCeiling` as for renderAuditPlan (null: computed here).
Status writeBcfZip(const AuditResult& audit, const EnvironmentModel& model, const NavGraph* graph,
                   const std::filesystem::path& path, const std::vector<uint8_t>* belowCeiling = nullptr);

/// Writes audit.json, audit.csv, audit.html (with images/audit_plan.png) and audit.bcfzip into `dir` (created).
/// Returns the files written, relative to dir.
Result<std::vector<std::string>> writeAuditFiles(const AuditResult& audit, const EnvironmentModel& model,
                                                 const NavGraph* graph, const std::filesystem::path& dir);

} // namespace host
