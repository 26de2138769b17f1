// runAudit: the measuring steps in order, each element judged against the standard, then reachability per profile.
#include "audit/measure.h"

#include "core/parse.h"
#include "route/constraints.h"

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <unordered_set>

namespace host {

using namespace audit_detail;

const char* findingKindName(FindingKind kind) {
    switch (kind) {
    case FindingKind::DoorWidth:
        return "door_width";
    case FindingKind::Threshold:
        return "threshold";
    case FindingKind::ChangeInLevel:
        return "change_in_level";
    case FindingKind::CorridorWidth:
        return "corridor_width";
    case FindingKind::TurningSpace:
        return "turning_space";
    case FindingKind::RampSlope:
        return "ramp_slope";
    case FindingKind::RampCrossSlope:
        return "ramp_cross_slope";
    case FindingKind::RampRise:
        return "ramp_rise";
    case FindingKind::LandingLength:
        return "landing_length";
    case FindingKind::StairRiser:
        return "stair_riser";
    case FindingKind::StairTread:
        return "stair_tread";
    case FindingKind::Headroom:
        return "headroom";
    case FindingKind::RampRunLength:
        return "ramp_run_length";
    }
    return "unknown";
}

size_t AuditResult::failCount() const {
    return size_t(std::count_if(findings.begin(), findings.end(), [](const Finding& f) { return f.fails(); }));
}

namespace {

struct Judge {
    const Standard& standard;
    std::vector<Finding>& out;
    void add(FindingKind kind, const std::string& key, bool isMinimum, double measured, double sigma, glm::dvec3 at,
             std::string element, std::string unit = "m", double extent = 0) {
        if (auto f = judge(standard, kind, key, isMinimum, measured, sigma, at, std::move(element), std::move(unit))) {
            f->extent = extent;
            out.push_back(std::move(*f));
        }
    }
};

/// 1a. The bevel of a change in level above the vertical limit (ADA 303.3: 6.4-13 mm bevelled not steeper than 1:2).
/// A bevel at the limit runs h / slope_max; it can be told from a vertical edge only where that run spans two voxels
/// or more. Coarser, the finding says it is not measurable at this voxel: it neither passes nor fails.
void judgeBevel(const EnvironmentModel& model, const PlanGrid& grid, const LevelChange& b, FindingKind kind,
                const std::string& name, double sigma, Judge& j) {
    const StandardValue* vmax = j.standard.find("level_change_vertical_max");
    const StandardValue* smax = j.standard.find("level_change_bevel_slope_max");
    if (!vmax || !smax || !(smax->value > 0) || b.height <= vmax->value + 1e-9) return;
    auto f = judge(j.standard, kind, "level_change_bevel_slope_max", false, std::nan(""), std::nan(""), b.centre,
                   name + " bevel", "ratio");
    const double runAtLimit = b.height / smax->value;
    char note[160];
    const Bevel bevel = runAtLimit >= 2 * model.voxelSize ? measureBevel(model, grid, b) : Bevel{};
    if (!bevel.ok) {
        f->measurable = false;
        f->pass = false;
        std::snprintf(note, sizeof note,
                      "not measurable at this voxel (%.0f mm; a bevel of 1:%.0f on this %.0f mm edge runs %.0f mm)",
                      1000 * model.voxelSize, 1 / smax->value, 1000 * b.height, 1000 * runAtLimit);
        if (runAtLimit >= 2 * model.voxelSize)
            std::snprintf(note, sizeof note, "not measurable: too few points on the edge");
        f->note = note;
    } else {
        // A run under half a voxel is vertical as far as the voxel tells: the slope is then a lower bound.
        const double run = std::max(bevel.run, 0.5 * model.voxelSize);
        f->measured = b.height / run;
        if (bevel.run < 0.5 * model.voxelSize)
            f->note = "the edge is vertical within half a voxel: the slope is a lower bound";
        // The run is a difference of two positions; the slope's uncertainty follows from the run's.
        f->uncertainty = f->measured * std::sqrt(2.0) * sigma / run;
        f->pass = f->measured <= smax->value + 1e-9;
    }
    f->extent = b.length;
    j.out.push_back(std::move(*f));
}

/// One sigma of a change in level's height. The height is not a difference of two positions each read to a voxel:
/// it is the median of the strip's cells' rises, each a voxel centroid's height on the strip less the floor's on
/// both sides, and a centroid on a level face lies on the face whatever the voxel. The cells' rises differ by the
/// noise averaged in each voxel and by the strip's shape inside a voxel (how much of an edge voxel holds the lower
/// floor, a cable's round top). The latter is a bias common to the cells, which the median's standard error
/// (1.2533 spread / sqrt(m)) does not cover: it read 0.84 mm for the ramps scene's cable, 1.96 mm off. So the
/// uncertainty is the cells' spread itself, with the scan noise over one centroid per cell (sigma_n / sqrt(m)) as
/// its floor. Chosen against the scenes' errors (audit.md), not derived.
double levelChangeSigma(const LevelChange& lc, double noise) {
    return std::max(lc.riseSpread, noise / std::sqrt(double(std::max(1, lc.cells))));
}

/// 1. Doors and the changes in level (thresholds inside a door, others elsewhere), and the graph's narrow passages.
void auditDoorsAndBarriers(const EnvironmentModel& model, const PlanGrid& grid, const std::vector<Opening>& openings,
                           const std::vector<LevelChange>& levels, const NavGraph& graph,
                           const std::vector<Corridor>& corridors, double sigma, double noise, Judge& j) {
    std::vector<int> doorOf(levels.size(), -1);
    for (size_t d = 0; d < openings.size(); ++d) {
        const Opening& o = openings[d];
        j.add(FindingKind::DoorWidth, "door_clear_width_min", true, o.width, std::sqrt(2.0) * sigma, o.centre,
              "door " + std::to_string(d + 1), "m", o.depth);
        // A door's clear height where the standard sets one (DIN's 2.05 m), else the headroom of the route.
        j.add(FindingKind::Headroom,
              j.standard.find("door_clear_height_min") ? "door_clear_height_min" : "headroom_min", true, o.headroom,
              std::sqrt(2.0) * sigma, o.centre, "door " + std::to_string(d + 1) + " headroom under the lintel", "m",
              o.width);
        for (size_t b = 0; b < levels.size(); ++b) {
            const glm::dvec2 d2 = glm::dvec2(levels[b].centre) - glm::dvec2(o.centre);
            const double across = std::abs(glm::dot(d2, o.axis));
            const double through = std::abs(glm::dot(d2, glm::dvec2(-o.axis.y, o.axis.x)));
            if (across <= 0.5 * o.width + 0.05 && through <= 0.5 * o.depth + 0.3 &&
                std::abs(levels[b].centre.z - o.floorZ) < 0.1)
                doorOf[b] = int(d);
        }
    }
    int other = 0;
    const StandardValue* vmax = j.standard.find("level_change_vertical_max");
    for (size_t b = 0; b < levels.size(); ++b) {
        const LevelChange& lc = levels[b];
        if (doorOf[b] >= 0) {
            const std::string name = "door " + std::to_string(doorOf[b] + 1) + " threshold";
            j.add(FindingKind::Threshold, "threshold_max", false, lc.height, levelChangeSigma(lc, noise), lc.centre,
                  name, "m", lc.length);
            judgeBevel(model, grid, lc, FindingKind::Threshold, name, sigma, j);
        } else {
            // Above the vertical limit a bevelled edge may rise to level_change_bevelled_max (ADA 303.3); its bevel
            // is judged beside it.
            const bool bevelled = vmax && lc.height > vmax->value + 1e-9 &&
                                  j.standard.find("level_change_bevelled_max") &&
                                  j.standard.find("level_change_bevel_slope_max");
            const std::string name = "change in level " + std::to_string(++other);
            j.add(FindingKind::ChangeInLevel, bevelled ? "level_change_bevelled_max" : "level_change_vertical_max",
                  false, lc.height, levelChangeSigma(lc, noise), lc.centre, name, "m", lc.length);
            if (bevelled) judgeBevel(model, grid, lc, FindingKind::ChangeInLevel, name, sigma, j);
        }
    }
    for (size_t b = 0; b < graph.barriers.size(); ++b) {
        const Barrier& bar = graph.barriers[b];
        if (bar.kind == BarrierKind::HighStep) {
            j.add(FindingKind::ChangeInLevel, "level_change_vertical_max", false, double(bar.value),
                  std::sqrt(2.0) * sigma, glm::dvec3(bar.position), "step " + std::to_string(b), "m",
                  double(bar.extent));
            continue;
        }
        // A "passage" narrower than 0.3 m is a gap between obstacles that nobody walks through, not a passage.
        if (bar.kind != BarrierKind::NarrowPassage || bar.value < 0.3f) continue;
        // A corridor measured from the obstacle points already reports this stretch.
        if (std::any_of(corridors.begin(), corridors.end(), [&](const Corridor& c) {
                return glm::length(glm::dvec2(c.narrowest) - glm::dvec2(bar.position.x, bar.position.y)) < 1.0 &&
                       std::abs(c.narrowest.z - double(bar.position.z)) < 0.5;
            }))
            continue;
        const StandardValue* shortLen = j.standard.find("corridor_short_length_max");
        const bool isShort =
            shortLen && j.standard.find("corridor_width_short_min") && double(bar.extent) <= shortLen->value;
        j.add(FindingKind::CorridorWidth, isShort ? "corridor_width_short_min" : "corridor_width_min", true,
              double(bar.value), std::sqrt(2.0) * sigma, glm::dvec3(bar.position),
              "narrow passage " + std::to_string(b), "m", double(bar.extent));
    }
}

/// 1b. Corridors and passages: the narrowest clear width of each, against the short-stretch minimum where the
/// stretch narrower than the full minimum is short enough (ADA 403.5.1), else the full minimum. `extent` is the
/// narrow stretch's length (0: no part is narrower than the full minimum).
void auditCorridors(const std::vector<Corridor>& corridors, double sigma, Judge& j) {
    const StandardValue* shortLen = j.standard.find("corridor_short_length_max");
    for (size_t k = 0; k < corridors.size(); ++k) {
        const Corridor& c = corridors[k];
        const bool isShort = shortLen && j.standard.find("corridor_width_short_min") && c.narrowLength > 0 &&
                             c.narrowLength <= shortLen->value;
        char len[32];
        std::snprintf(len, sizeof len, "%.1f", c.length);
        // Unseen space bounding the narrowest chord: the width is a lower bound, its uncertainty covers the faces'.
        const double unseen = std::max(0.0, c.faceWidth - c.width);
        j.add(FindingKind::CorridorWidth, isShort ? "corridor_width_short_min" : "corridor_width_min", true, c.width,
              std::sqrt(2.0) * sigma + unseen, c.narrowest,
              "corridor " + std::to_string(k + 1) + " (" + len + " m long)" +
                  (unseen > 0 ? " (bounded by unseen floor)" : ""),
              "m", c.narrowLength);
    }
}

/// 1c. Turning spaces: in front of each door on both sides (the standard's diameter out from the wall's face) and at
/// both ends of each corridor, the largest clear circle nearby. A place within 0.5 m of one already judged is not
/// judged again (a corridor's end beside a door is the door's place).
void auditTurning(const AuditConfig& cfg, const std::vector<ClearanceMap>& maps, const std::vector<Corridor>& corridors,
                  const std::vector<Opening>& openings, double sigma, Judge& j) {
    const StandardValue* need = j.standard.find("turning_diameter_min");
    if (!need || maps.empty()) return;
    std::vector<glm::dvec3> done;
    auto levelAt = [&](double z) -> const ClearanceMap* {
        const ClearanceMap* best = nullptr;
        for (const auto& m : maps)
            if (std::abs(m.z - z) < 0.6 && (!best || std::abs(m.z - z) < std::abs(best->z - z))) best = &m;
        return best;
    };
    auto judgeAt = [&](glm::dvec3 place, const ClearanceMap* m, const std::string& element) {
        if (!m) return;
        for (const auto& d : done)
            if (glm::length(glm::dvec2(d) - glm::dvec2(place)) < 0.5 && std::abs(d.z - place.z) < 0.5) return;
        done.push_back(place);
        const TurningSpace t = largestCircle(*m, glm::dvec2(place), cfg.turningSearchRadius, cfg.turningMaxDiameter);
        if (!t.found) return;
        j.add(FindingKind::TurningSpace, "turning_diameter_min", true, t.diameter, std::sqrt(2.0) * sigma, t.centre,
              element + " turning space" + (t.unseenEdge ? " (bounded by unseen floor)" : ""), "m", t.diameter);
    };
    for (size_t d = 0; d < openings.size(); ++d) {
        const Opening& o = openings[d];
        const glm::dvec2 normal(-o.axis.y, o.axis.x);
        for (int side : {1, -1}) {
            const glm::dvec2 p = glm::dvec2(o.centre) + double(side) * normal * (0.5 * o.depth + 0.5 * need->value);
            judgeAt(glm::dvec3(p, o.floorZ), levelAt(o.floorZ),
                    "door " + std::to_string(d + 1) + (side > 0 ? " side 1" : " side 2"));
        }
    }
    for (size_t k = 0; k < corridors.size(); ++k)
        for (size_t e = 0; e < corridors[k].ends.size(); ++e)
            judgeAt(corridors[k].ends[e], &maps[size_t(corridors[k].level)],
                    "corridor " + std::to_string(k + 1) + " end " + std::to_string(e + 1));
}

/// 2. Ramps: running and cross slope, rise, width, the landings at both ends.
void auditRamps(const std::vector<Ramp>& ramps, double sigma, Judge& j) {
    for (size_t k = 0; k < ramps.size(); ++k) {
        const Ramp& r = ramps[k];
        const std::string name = "ramp " + std::to_string(k + 1);
        const double sSlope = std::sqrt(2.0) * sigma / std::max(r.length, 0.5);
        const StandardValue* lowRise = j.standard.find("ramp_low_rise_max");
        const bool low = lowRise && j.standard.find("ramp_slope_low_rise_max") && r.rise <= lowRise->value;
        j.add(FindingKind::RampSlope, low ? "ramp_slope_low_rise_max" : "ramp_slope_max", false, r.slope, sSlope,
              r.centre, name + " running slope", "ratio", r.length);
        j.add(FindingKind::RampCrossSlope, "ramp_cross_slope_max", false, r.crossSlope, sSlope, r.centre,
              name + " cross slope", "ratio", r.width);
        j.add(FindingKind::RampRise, "ramp_rise_max", false, r.rise, std::sqrt(2.0) * sigma, r.centre,
              name + " rise of the run", "m", r.length);
        // The run's length along its axis (DIN 18040-1: at most 6 m, then an intermediate landing): the rise over
        // the running slope, so its uncertainty is the rise's over the slope.
        j.add(FindingKind::RampRunLength, "ramp_run_length_max", false, r.length,
              std::sqrt(2.0) * sigma / std::max(r.slope, 0.01), r.centre, name + " length of the run", "m", r.length);
        j.add(FindingKind::CorridorWidth, "ramp_width_min", true, r.width, std::sqrt(2.0) * sigma, r.centre,
              name + " clear width", "m", r.length);
        j.add(FindingKind::LandingLength, "landing_length_min", true, r.landingBottom, std::sqrt(2.0) * sigma, r.bottom,
              name + " bottom landing", "m", r.landingBottom);
        j.add(FindingKind::LandingLength, "landing_length_min", true, r.landingTop, std::sqrt(2.0) * sigma, r.top,
              name + " top landing", "m", r.landingTop);
    }
}

/// 2b. Headroom along routes: each place of walkable floor with a low clear height above it.
void auditHeadroom(const std::vector<HeadroomPlace>& places, double sigma, Judge& j) {
    for (size_t k = 0; k < places.size(); ++k) {
        const HeadroomPlace& h = places[k];
        char what[96];
        std::snprintf(what, sizeof what, "headroom %zu (%.1f m² of floor, lowest cell %.3f m)", k + 1, h.area,
                      h.lowest);
        j.add(FindingKind::Headroom, "headroom_min", true, h.headroom, std::sqrt(2.0) * sigma, h.at, what, "m",
              h.extent);
    }
}

/// 3. Stairs: every riser and tread, and their uniformity over the flight.
void auditStairs(const EnvironmentModel& model, const std::vector<Stair>& stairs, double sigma, Judge& j) {
    const double s2 = std::sqrt(2.0) * sigma;
    for (size_t k = 0; k < stairs.size(); ++k) {
        const Stair& st = stairs[k];
        const std::string name = "stairs " + std::to_string(k + 1);
        std::vector<double> risers, treads;
        for (size_t i = 0; i + 1 < st.levels.size(); ++i) {
            const double h = st.levels[i + 1] - st.levels[i];
            risers.push_back(h);
            const glm::dvec3 at = 0.5 * (st.levelAt[i] + st.levelAt[i + 1]);
            const StandardValue* lo = j.standard.find("stair_riser_min");
            const bool tooLow = lo && h < lo->value;
            j.add(FindingKind::StairRiser, tooLow ? "stair_riser_min" : "stair_riser_max", tooLow, h, s2, at,
                  name + " riser " + std::to_string(i + 1));
        }
        // Treads: the levels between the bottom and the top that are not landings (deeper than 0.9 m).
        for (size_t i = 1; i + 1 < st.levels.size(); ++i) {
            if (st.levelDepth[i] > 0.9) continue;
            double depth = st.levelDepth[i];
            // The riser faces before and after the tread give its depth; the tread's walk points alone miss its
            // nosing and its back corner, so their extent is only the fallback.
            // Without riser faces (open risers, or faces not seen) the nosings give it: tread depth is measured
            // riser to riser (ADA 504.2), the same as nosing to nosing on a uniform flight.
            if (!std::isnan(st.riserPos[i - 1]) && !std::isnan(st.riserPos[i]))
                depth = st.riserPos[i] - st.riserPos[i - 1];
            else if (i + 1 < st.levelFront.size() && !std::isnan(st.levelFront[i]) && !std::isnan(st.levelFront[i + 1]))
                depth = st.levelFront[i + 1] - st.levelFront[i];
            treads.push_back(depth);
            j.add(FindingKind::StairTread, "stair_tread_min", true, depth, s2, st.levelAt[i],
                  name + " tread " + std::to_string(i), "m", depth);
        }
        // Open risers (ADA 504.3): a closed riser's face is sampled about every voxel, so a gap in its plane of up
        // to two voxels is closed; a larger one is open where points are seen through it, and not measurable where
        // nothing is (the face was not seen), or where the riser is under three voxels high.
        if (const StandardValue* open = j.standard.find("stair_open_riser_max"))
            for (size_t i = 0; i + 1 < st.levels.size() && i < st.riserGap.size(); ++i) {
                const double h = st.levels[i + 1] - st.levels[i];
                const glm::dvec3 at = 0.5 * (st.levelAt[i] + st.levelAt[i + 1]);
                auto f = judge(j.standard, FindingKind::StairRiser, "stair_open_riser_max", false, std::nan(""),
                               std::nan(""), at, name + " riser " + std::to_string(i + 1) + " open part");
                const double v = model.voxelSize, gap = st.riserGap[i];
                const bool see = st.riserSeeThrough[i] >= 3;
                if (std::isnan(gap) || h < 3 * v || (gap > 2 * v && !see)) {
                    f->measurable = false;
                    f->pass = false;
                    char note[128];
                    std::snprintf(note, sizeof note,
                                  h < 3 * v ? "not measurable at this voxel (%.0f mm; the riser is %.0f mm high)"
                                            : "not measurable: the riser's face was not seen (voxel %.0f mm, riser "
                                              "%.0f mm)",
                                  1000 * v, 1000 * h);
                    f->note = note;
                } else {
                    f->measured = gap > 2 * v ? gap : 0.0;
                    f->uncertainty = s2;
                    f->pass = f->measured <= open->value + 1e-9;
                }
                j.out.push_back(std::move(*f));
            }
        const glm::dvec3 mid = st.levelAt[st.levelAt.size() / 2];
        if (risers.size() >= 2) {
            const auto [a, b] = std::minmax_element(risers.begin(), risers.end());
            j.add(FindingKind::StairRiser, "stair_uniformity_max", false, *b - *a, s2, mid,
                  name + " riser uniformity (largest minus smallest)");
        }
        if (treads.size() >= 2) {
            const auto [a, b] = std::minmax_element(treads.begin(), treads.end());
            j.add(FindingKind::StairTread, "stair_uniformity_max", false, *b - *a, s2, mid,
                  name + " tread uniformity (largest minus smallest)");
        }
    }
}

/// Which edges a profile may take: the route stage's rule (host::profileAllowsEdge), except that a small step the
/// graph refuses is judged against the audit's own measure of the threshold or cable there, and a width the graph
/// refuses is judged again on the audit's clearance maps (measured from the obstacle points, as the corridors are):
/// the edge is wide enough when a disc of the profile's passage width fits, and moves, from beside one end to beside
/// the other (the free cells at least half that width from anything blocked, connected; floor between a station's
/// rings, unseen in a sparse scan, counted as floor: ClearanceMap::passDist). The graph reads clearance
/// on its coarser height field, and at the presets' default densities finds 0.45-0.64 m "passages" in a 1.0 m door
/// and on a 1.2 m ramp.
struct EdgeRule {
    const NavGraph& g;
    const std::vector<ClearanceMap>& maps;
    const AbilityProfile& profile;
    const std::vector<Finding>& findings;    // local positions
    std::vector<std::vector<int32_t>> label; // per map: the connected piece of wide-enough cells, or -1

    EdgeRule(const NavGraph& graph, const std::vector<ClearanceMap>& m, const AbilityProfile& p,
             const std::vector<Finding>& f)
        : g(graph), maps(m), profile(p), findings(f) {}

    /// The piece of the wide-enough cells nearest p (within 0.6 m) on the level nearest its height, or -1.
    int64_t pieceAt(glm::dvec3 p) {
        size_t mi = maps.size();
        for (size_t k = 0; k < maps.size(); ++k)
            if (std::abs(maps[k].z - p.z) < 0.6 &&
                (mi == maps.size() || std::abs(maps[k].z - p.z) < std::abs(maps[mi].z - p.z)))
                mi = k;
        if (mi == maps.size()) return -1;
        const ClearanceMap& m = maps[mi];
        if (label.empty()) label.resize(maps.size());
        std::vector<int32_t>& lab = label[mi];
        const size_t n = size_t(m.nx) * size_t(m.ny);
        if (lab.empty()) {
            lab.assign(n, -1);
            const float half = float(0.5 * profile.minPassageWidth);
            int32_t next = 0;
            for (size_t seed = 0; seed < n; ++seed) {
                if (lab[seed] >= 0 || m.passDist[seed] < half) continue;
                std::vector<size_t> stack{seed};
                lab[seed] = next;
                while (!stack.empty()) {
                    const size_t c = stack.back();
                    stack.pop_back();
                    const int ix = int(c % size_t(m.nx)), iy = int(c / size_t(m.nx));
                    const int nb[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
                    for (const auto& d : nb) {
                        const int x = ix + d[0], y = iy + d[1];
                        if (x < 0 || y < 0 || x >= m.nx || y >= m.ny) continue;
                        const size_t q = size_t(y) * size_t(m.nx) + size_t(x);
                        if (lab[q] >= 0 || m.passDist[q] < half) continue;
                        lab[q] = next;
                        stack.push_back(q);
                    }
                }
                ++next;
            }
        }
        const glm::ivec2 a = m.cellOf(glm::dvec2(p) - glm::dvec2(0.6)), b = m.cellOf(glm::dvec2(p) + glm::dvec2(0.6));
        double best = 0.6;
        int64_t piece = -1;
        for (int iy = std::max(0, a.y); iy <= std::min(m.ny - 1, b.y); ++iy)
            for (int ix = std::max(0, a.x); ix <= std::min(m.nx - 1, b.x); ++ix) {
                const size_t c = size_t(iy) * size_t(m.nx) + size_t(ix);
                const double d = glm::length(m.centre(ix, iy) - glm::dvec2(p));
                if (lab[c] >= 0 && d < best) best = d, piece = int64_t(mi) << 32 | int64_t(lab[c]);
            }
        return piece;
    }

    /// The highest change in level the audit measured within 0.6 m of the edge (a threshold, a cable), or -1.
    double measuredStepNear(uint32_t e) const {
        const glm::dvec3 a(g.nodes[g.edges[e].a].position), b(g.nodes[g.edges[e].b].position);
        double h = -1;
        for (const Finding& f : findings) {
            if (f.kind != FindingKind::Threshold && f.kind != FindingKind::ChangeInLevel) continue;
            const glm::dvec3 ab = b - a;
            const double t =
                glm::dot(ab, ab) > 0 ? std::clamp(glm::dot(f.location - a, ab) / glm::dot(ab, ab), 0.0, 1.0) : 0;
            if (glm::length(glm::dvec2(f.location - (a + t * ab))) < 0.6 &&
                std::abs(f.location.z - (a + t * ab).z) < 0.3)
                h = std::max(h, f.measured);
        }
        return h;
    }

    bool allows(uint32_t e, uint32_t from, std::string* why) {
        if (profileAllowsEdge(profile, g, e, from, why)) return true;
        if (maps.empty()) return false;
        // Refused: is it for a width, or a small step (up to 6 cm), alone? Those the audit measures itself.
        AbilityProfile relaxed = profile;
        relaxed.minPassageWidth = 0;
        relaxed.maxStepUp = std::max(profile.maxStepUp, 0.06);
        relaxed.maxStepDown = std::max(profile.maxStepDown, 0.06);
        if (!profileAllowsEdge(relaxed, g, e, from, nullptr)) return false;
        const NavEdge& ed = g.edges[e];
        if (double(ed.minWidth()) < profile.minPassageWidth) {
            const int64_t pa = pieceAt(glm::dvec3(g.nodes[ed.a].position));
            const int64_t pb = pieceAt(glm::dvec3(g.nodes[ed.b].position));
            if (pa < 0 || pa != pb) return false;
        }
        // A floor barrier the graph found on the edge (a threshold, a cable cover) is judged by its height, not the
        // edge's steps (route/constraints.cpp): an edge through office-small's door C at 1.5 M points steps 17 mm
        // while its threshold reads 30 mm, and judging the steps alone let a wheelchair through it.
        const double limit = std::min(profile.maxStepUp, profile.maxStepDown);
        const double barrier = edgeBarrierHeight(g, e);
        if (barrier > limit + 0.005 || double(ed.stepUpFrom(from)) > profile.maxStepUp ||
            double(ed.stepDownFrom(from)) > profile.maxStepDown) {
            // The graph's step against the audit's own measure of the threshold or cable there (the graph reads a
            // 20 mm threshold as 30 mm on its coarser height field); none measured there: the graph's stands.
            const double h = measuredStepNear(e);
            if (h < 0 || h > limit + 1e-9) return false;
        }
        if (why) why->clear();
        return true;
    }
};

/// Nodes reached from `source` over the edges the profile allows (or every edge without a profile), with the edge
/// each was reached by.
std::vector<int64_t> reach(const NavGraph& g, uint32_t source, EdgeRule* profile) {
    std::vector<int64_t> via(g.nodes.size(), -2); // -2 unseen, -1 the source, else the edge
    std::deque<uint32_t> q{source};
    via[source] = -1;
    while (!q.empty()) {
        const uint32_t n = q.front();
        q.pop_front();
        for (uint32_t k = g.adjStart[n]; k < g.adjStart[n + 1]; ++k) {
            const uint32_t e = g.adjEdges[k], m = g.other(e, n);
            if (via[m] != -2) continue;
            if (profile && !profile->allows(e, n, nullptr)) continue;
            via[m] = e;
            q.push_back(m);
        }
    }
    return via;
}

/// What blocks `from` (a node the unrestricted search reached) for profile p: walking back the unrestricted way, the
/// edge nearest the source the profile refuses, its reason and the finding nearest it (within 2 m; failing ones
/// count 0.5 m nearer).
void blockerOf(const NavGraph& g, const std::vector<int64_t>& any, uint32_t from, EdgeRule& p,
               const std::vector<Finding>& findings, SurfaceReach& sr) {
    std::vector<std::pair<uint32_t, uint32_t>> path; // (edge, from node)
    for (uint32_t n = from; any[n] >= 0;) {
        const uint32_t e = uint32_t(any[n]), m = g.other(e, n);
        path.emplace_back(e, m);
        n = m;
    }
    for (auto it = path.rbegin(); it != path.rend(); ++it) {
        std::string why;
        if (p.allows(it->first, it->second, &why)) continue;
        sr.reason = why;
        const glm::dvec3 mid = 0.5 * (glm::dvec3(g.nodes[g.edges[it->first].a].position) +
                                      glm::dvec3(g.nodes[g.edges[it->first].b].position));
        double best = 2.0;
        for (size_t f = 0; f < findings.size(); ++f) {
            const double d = glm::length(findings[f].location - mid) - (findings[f].pass ? 0 : 0.5);
            if (d < best) best = d, sr.blockedBy = int32_t(f);
        }
        return;
    }
}

/// The floor area (m²) the node discs of `nodes` cover, on a 10 cm raster.
double discArea(const NavGraph& g, const std::vector<uint32_t>& nodes) {
    constexpr double C = 0.1;
    std::unordered_set<int64_t> cells;
    for (uint32_t n : nodes) {
        const glm::dvec3 c(g.nodes[n].position);
        const double r = g.nodes[n].radius;
        for (int64_t i = int64_t(std::floor((c.x - r) / C)); i <= int64_t(std::floor((c.x + r) / C)); ++i)
            for (int64_t j = int64_t(std::floor((c.y - r) / C)); j <= int64_t(std::floor((c.y + r) / C)); ++j) {
                const double dx = (double(i) + 0.5) * C - c.x, dy = (double(j) + 0.5) * C - c.y;
                if (dx * dx + dy * dy <= r * r) cells.insert((i << 32) ^ (j & 0xffffffff));
            }
    }
    return double(cells.size()) * C * C;
}

/// 4. Reachability: per profile, which walk surfaces are reached from `source`, and what blocks the others. One walk
/// surface may hold rooms that a profile reaches only in part (one floor under a narrow passage and its doors): the
/// nodes of a reached surface that the profile does not reach are listed as regions of their own (connected parts),
/// each unreachable with its reason (what blocks it, or no walkable connection at all).
std::vector<ProfileReach> auditReach(const EnvironmentModel& model, const NavGraph& g, uint32_t source,
                                     const std::vector<AbilityProfile>& profiles, const std::vector<ClearanceMap>& maps,
                                     const std::vector<Finding>& findings,
                                     std::vector<std::vector<int64_t>>& reachedBy) {
    std::vector<ProfileReach> out;
    const std::vector<int64_t> any = reach(g, source, nullptr);
    for (const auto& prof : profiles) {
        ProfileReach pr{prof.name, {}};
        EdgeRule p(g, maps, prof, findings);
        const std::vector<int64_t> via = reach(g, source, &p);
        reachedBy.push_back(via);
        for (const auto& s : model.surfaces) {
            int64_t reached = -1, connected = -1;
            std::vector<uint32_t> missed; // the surface's nodes the profile does not reach
            bool hasNode = false;
            for (uint32_t n = 0; n < g.nodes.size(); ++n) {
                if (g.nodes[n].surfaceId != s.id) continue;
                hasNode = true;
                if (via[n] != -2) reached = n;
                if (any[n] != -2 && connected < 0) connected = n;
                // Also those no way reaches: one surface may span a wall (a closed room's floor level with the
                // rooms beside it), and its part there is not reached because the rest is.
                if (via[n] == -2) missed.push_back(n);
            }
            if (!hasNode) continue; // no node stands on it (a table top, a speck): not a place to go
            SurfaceReach sr;
            sr.surfaceId = s.id;
            sr.centroid = glm::dvec3(s.centroid) + model.origin;
            sr.area = s.area;
            sr.reachable = reached >= 0;
            if (!sr.reachable && connected < 0) sr.reason = "no walkable connection in the model";
            if (!sr.reachable && connected >= 0) blockerOf(g, any, uint32_t(connected), p, findings, sr);
            pr.surfaces.push_back(sr);
            if (!sr.reachable || missed.empty()) continue;
            // The parts of a reached surface the profile does not reach, each a connected set of its missed nodes.
            std::unordered_set<uint32_t> left(missed.begin(), missed.end());
            while (!left.empty()) {
                const uint32_t seed = *left.begin();
                std::vector<uint32_t> part{seed};
                left.erase(seed);
                for (size_t k = 0; k < part.size(); ++k)
                    for (uint32_t a = g.adjStart[part[k]]; a < g.adjStart[part[k] + 1]; ++a) {
                        const uint32_t m = g.other(g.adjEdges[a], part[k]);
                        if (left.erase(m)) part.push_back(m);
                    }
                const double area = discArea(g, part);
                if (area < 0.5) continue; // a corner a node's disc pokes into, not a place to go
                SurfaceReach pt;
                pt.surfaceId = s.id;
                glm::dvec3 c(0.0);
                for (uint32_t n : part) c += glm::dvec3(g.nodes[n].position);
                pt.centroid = c / double(part.size()) + model.origin;
                pt.area = area;
                pt.reachable = false;
                pt.nodes = part;
                // A part is one connected set, so the unrestricted way reaches all of it or none of it.
                if (any[part.front()] == -2)
                    pt.reason = "no walkable connection in the model";
                else
                    blockerOf(g, any, part.front(), p, findings, pt);
                pr.surfaces.push_back(pt);
            }
        }
        out.push_back(std::move(pr));
    }
    return out;
}

} // namespace

Result<AuditResult> runAudit(Context& ctx, const AuditConfig& cfg, const EnvironmentModel& model, const NavGraph& graph,
                             const Standard& standard, const std::vector<AbilityProfile>& profiles,
                             std::optional<glm::dvec3> from) {
    if (model.points.empty()) return Error::badInput("audit: the model has no points");
    if (!(cfg.scanNoise >= 0 && cfg.scanNoise <= 0.05)) return Error::badInput("audit: scan noise outside [0, 0.05] m");
    if (!(cfg.lintelMin >= 1.5 && cfg.lintelMin < cfg.lintelMax && cfg.lintelMax <= 3))
        return Error::badInput("audit: the lintel band must satisfy 1.5 <= min < max <= 3 m");
    if (!(cfg.rampMinTiltDeg > 0.5 && cfg.rampMinTiltDeg < 20) || !(cfg.rampMinArea > 0))
        return Error::badInput("audit: ramp tilt outside (0.5, 20) deg or ramp area not positive");
    if (!(cfg.levelChangeMin >= 0.003 && cfg.levelChangeMin <= 0.1))
        return Error::badInput("audit: smallest change in level outside [0.003, 0.1] m");
    if (!(cfg.corridorMinWidth > 0 && cfg.corridorMinWidth < cfg.corridorMaxWidth && cfg.corridorMaxWidth <= 5) ||
        !(cfg.corridorMinLength > 0 && cfg.corridorMinLength <= 10))
        return Error::badInput("audit: corridor widths must satisfy 0 < min < max <= 5 m, the length (0, 10] m");
    if (!(cfg.turningSearchRadius > 0 && cfg.turningSearchRadius <= 2) ||
        !(cfg.turningMaxDiameter > 0 && cfg.turningMaxDiameter <= 10))
        return Error::badInput("audit: turning search radius outside (0, 2] m or largest diameter outside (0, 10] m");
    if (!(cfg.planHeadroom >= 1 && cfg.planHeadroom <= 5))
        return Error::badInput("audit: plan headroom outside [1, 5] m");
    if (!(cfg.headroomReportBelow >= 1.8 && cfg.headroomReportBelow <= 5))
        return Error::badInput("audit: headroom reported below outside [1.8, 5] m");
    if (model.normals.size() != model.size() || model.isWalk.size() != model.size())
        return Error::badInput("audit: the model has no normals or walk flags");
    AuditResult out;
    out.standard = standard;
    out.config = cfg;
    out.voxelSize = model.voxelSize;
    out.origin = model.origin;
    const double sigma = positionSigma(model.voxelSize, cfg.scanNoise);
    Judge j{standard, out.findings};
    std::vector<ClearanceMap> maps;
    {
        ScopedTimer t(ctx, "audit: measuring");
        // The plan grid at the voxel size, coarser where the model's plan box would need more than 40 million
        // cells (a campus, or a scan with returns far outside the building): memory stays bounded.
        glm::dvec2 lo(1e30), hi(-1e30);
        for (const auto& p : model.points)
            lo = glm::min(lo, glm::dvec2(p.x, p.y)), hi = glm::max(hi, glm::dvec2(p.x, p.y));
        const double area = std::max(1.0, (hi.x - lo.x + 1) * (hi.y - lo.y + 1));
        std::optional<PlanGrid> planGrid;
        {
            ScopedTimer t1(ctx, "audit: plan grid");
            planGrid.emplace(model, std::max({model.voxelSize, 0.02, std::sqrt(area / 4e7)}));
        }
        const PlanGrid& grid = *planGrid;
        // The measuring steps read the model, the graph and the grid and nothing of each other but the openings:
        // the clearance maps and corridors (the longest serial chain) run beside the others, each isolated so that a
        // thread waiting inside one does not take up the other. The findings are judged afterwards, in the order
        // they always had.
        std::vector<Corridor> corridors;
        std::vector<Opening> openings;
        std::vector<LevelChange> levels;
        std::vector<HeadroomPlace> headroom;
        std::vector<Ramp> ramps;
        std::vector<Stair> stairs;
        const StandardValue* wmin = standard.find("corridor_width_min");
        const StandardValue* hmin = standard.find("headroom_min");
        tbb::task_group tasks;
        tasks.run([&] {
            tbb::this_task_arena::isolate([&] {
                {
                    ScopedTimer t3(ctx, "audit: clearance maps");
                    maps = clearanceMaps(model, graph, grid);
                }
                if (ctx.isCancelled()) return;
                ScopedTimer t3(ctx, "audit: corridors");
                corridors = findCorridors(cfg, maps, wmin ? wmin->value : 0.915);
            });
        });
        tbb::this_task_arena::isolate([&] {
            {
                ScopedTimer t3(ctx, "audit: openings");
                openings = findOpenings(cfg, model, grid);
            }
            if (ctx.isCancelled()) return;
            {
                ScopedTimer t3(ctx, "audit: changes in level");
                levels = findLevelChanges(model, grid, cfg.levelChangeMin);
            }
            {
                ScopedTimer t3(ctx, "audit: headroom");
                const double below = std::max(cfg.headroomReportBelow, hmin ? hmin->value + 0.1 : 0.0);
                headroom = findHeadroom(model, graph, grid, openings, below);
            }
            if (ctx.isCancelled()) return;
            ScopedTimer t3(ctx, "audit: ramps and stairs");
            ramps = findRamps(cfg, model, grid);
            stairs = findStairs(cfg, model, graph, grid);
        });
        tasks.wait();
        if (ctx.isCancelled()) return Error::cancelled();
        ScopedTimer t1(ctx, "audit: judging");
        auditCorridors(corridors, sigma, j);
        {
            ScopedTimer t3(ctx, "audit: turning spaces");
            auditTurning(cfg, maps, corridors, openings, sigma, j);
        }
        auditDoorsAndBarriers(model, grid, openings, levels, graph, corridors, sigma, cfg.scanNoise, j);
        auditHeadroom(headroom, sigma, j);
        auditRamps(ramps, sigma, j);
        auditStairs(model, stairs, sigma, j);
    }
    if (ctx.isCancelled()) return Error::cancelled();

    // Reachability from --from, or from the most open spot of the largest walk surface (its widest node: the
    // surface's centroid may lie in a doorway, or outside an L-shaped room).
    glm::dvec3 start(0);
    int64_t source = -1;
    double best = 1e30;
    if (from) {
        start = *from - model.origin;
        for (uint32_t n = 0; n < graph.nodes.size(); ++n) {
            const glm::dvec3 p(graph.nodes[n].position);
            const double d = glm::length(glm::dvec2(p - start)) + 4.0 * std::abs(p.z - start.z);
            if (d < best) best = d, source = n;
        }
    } else {
        const WalkSurface* big = nullptr;
        for (const auto& s : model.surfaces)
            if (!big || s.area > big->area) big = &s;
        float widest = -1;
        for (uint32_t n = 0; n < graph.nodes.size() && big; ++n)
            if (graph.nodes[n].surfaceId == big->id && graph.nodes[n].radius > widest)
                widest = graph.nodes[n].radius, source = n;
        if (source >= 0) start = glm::dvec3(graph.nodes[size_t(source)].position);
    }
    if (from && (source < 0 || best > 2.0))
        return Error::badInput("audit: --from " + formatVec3(*from) + " is more than 2 m from any node of the graph");
    out.from = start + model.origin;
    if (source >= 0) {
        ScopedTimer t(ctx, "audit: reachability");
        std::vector<std::vector<int64_t>> reachedBy;
        out.reachability = auditReach(model, graph, uint32_t(source), profiles, maps, out.findings, reachedBy);
        // The routes a finding lies on: the profiles that reach a node within 1 m of it.
        NodeLocator loc(graph);
        for (size_t k = 0; k < profiles.size(); ++k) {
            const AbilityProfile& p = profiles[k];
            const std::vector<int64_t>& via = reachedBy[k];
            for (auto& f : out.findings) {
                const auto near = loc.touching(glm::vec3(f.location), 1.0f, 0.6f);
                if (std::any_of(near.begin(), near.end(), [&](uint32_t n) { return via[n] != -2; }))
                    f.routes.push_back(p.name);
            }
        }
    }
    for (auto& f : out.findings) f.location += model.origin;
    out.timings = ctx.timings();
    return out;
}

} // namespace host
