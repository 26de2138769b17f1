// Shared by the audit's scene tests (test_audit_scenes, test_audit_office): a built-in preset through the default
// model, graph and ADA audit, and the comparisons of its findings against the scene's truth.
#pragma once

#include "audit/audit.h"
#include "io/scan_reader.h"
#include "model/model_build.h"
#include "model/model_io.h"
#include "navgraph/graph_io.h"
#include "navgraph/navgraph.h"
#include "route/constraints.h"
#include "scenes/scenes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <tuple>

namespace auditscenes {

inline constexpr double DEG = 3.14159265358979323846 / 180.0;

struct Pipeline {
    scenes::BuiltScene scene;
    host::EnvironmentModel model;
    host::NavGraph graph;
    host::AuditResult audit;
};

/// Moves a scan in memory into the frame that reading it back from its file gives it (host::readScans: the centre of
/// its bounds, rounded to ReadScansConfig::originRounding), so that a model built from it is the one `walkscan model`
/// builds from the file `walkscan scene` writes. The graph's nodes depend on the model's frame (office-small: 638
/// nodes at the scan's origin, 735 centred), and so do its narrow passages, which the audit reports.
inline void frameAsRead(host::PointCloud& cloud) {
    if (cloud.positions.empty()) return;
    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (const auto& q : cloud.positions) {
        const glm::dvec3 w = cloud.origin + glm::dvec3(q);
        lo = glm::min(lo, w), hi = glm::max(hi, w);
    }
    const double step = host::ReadScansConfig{}.originRounding;
    const glm::dvec3 o = glm::round((lo + hi) * 0.5 / step) * step;
    for (auto& q : cloud.positions) q = glm::vec3(cloud.origin + glm::dvec3(q) - o);
    cloud.origin = o;
}

/// The preset scanned at its own density (or at about `points`), the model at the default config (CPU; or `voxel`),
/// the graph, the ADA audit with the built-in profiles from the largest walk surface; once per arguments. The scan is
/// put in the frame its written file is read in (frameAsRead): the pipeline is the command line's. With `modelDir` the
/// model and its graph are read from that saved model folder instead (the preset gives the truth).
inline const Pipeline& pipeline(const std::string& preset, size_t points = 0, double voxel = 0,
                                const std::string& modelDir = {}) {
    static std::map<std::string, std::unique_ptr<Pipeline>> cache;
    auto& p = cache[preset + std::to_string(points) + "/" + std::to_string(voxel) + modelDir];
    if (p) return *p;
    p = std::make_unique<Pipeline>();
    host::Context ctx;
    auto scene = scenes::loadPreset(ctx, preset);
    if (!scene) ADD_FAILURE() << scene.error().message;
    p->scene = std::move(*scene);
    size_t scanned = 0;
    if (!modelDir.empty()) {
        auto m = host::loadModel(modelDir);
        if (!m) ADD_FAILURE() << m.error().message;
        p->model = std::move(*m);
        auto g = host::loadNavGraph(modelDir);
        if (!g) ADD_FAILURE() << g.error().message;
        p->graph = std::move(*g);
    } else {
        scenes::ScanConfig scfg;
        scfg.targetPoints = points; // 0: the preset's own angular steps
        auto scan = scenes::scanScene(ctx, scfg, p->scene);
        if (!scan) ADD_FAILURE() << scan.error().message;
        scanned = scan->cloud.size();
        frameAsRead(scan->cloud);
        host::ModelConfig mcfg;
        mcfg.device = host::Device::Cpu;
        mcfg.grid.voxelSize = voxel; // 0: the default (the density or the scan's spacing)
        auto built = host::buildEnvironmentModel(ctx, mcfg, scan->cloud);
        if (!built) ADD_FAILURE() << built.error().message;
        p->model = std::move(built->model);
        auto g = host::buildNavGraph(ctx, {}, p->model);
        if (!g) ADD_FAILURE() << g.error().message;
        p->graph = std::move(*g);
    }
    auto standard = host::loadStandard("ada2010");
    if (!standard) ADD_FAILURE() << standard.error().message;
    auto audit = host::runAudit(ctx, {}, p->model, p->graph, *standard, host::builtinProfiles(), std::nullopt);
    if (!audit) ADD_FAILURE() << audit.error().message;
    p->audit = std::move(*audit);
    std::cout << preset << ": " << (modelDir.empty() ? std::to_string(scanned) + " points" : modelDir) << ", voxel "
              << p->model.voxelSize << " m, " << p->audit.findings.size() << " findings (" << p->audit.failCount()
              << " fail)\n";
    for (const auto& t : p->audit.timings)
        if (t.stage.rfind("audit", 0) == 0) std::cout << "  " << t.stage << ": " << t.seconds << " s\n";
    for (const auto& f : p->audit.findings)
        std::cout << "  " << host::findingKindName(f.kind) << " " << f.element << " " << f.measured << " at "
                  << f.location.x << "," << f.location.y << "," << f.location.z << (f.pass ? "" : " FAIL") << "\n";
    return *p;
}

inline std::vector<const host::Finding*> findingsOf(const Pipeline& p, host::FindingKind kind) {
    std::vector<const host::Finding*> out;
    for (const auto& f : p.audit.findings)
        if (f.kind == kind) out.push_back(&f);
    return out;
}

// The stairs' riser heights and tread depths (not their uniformity or open-riser verdicts).
inline void stairSteps(const Pipeline& p, std::vector<const host::Finding*>& risers,
                       std::vector<const host::Finding*>& treads) {
    for (const auto* f : findingsOf(p, host::FindingKind::StairRiser))
        if (f->limitKey != "stair_uniformity_max" && f->limitKey != "stair_open_riser_max") risers.push_back(f);
    for (const auto* f : findingsOf(p, host::FindingKind::StairTread))
        if (f->limitKey != "stair_uniformity_max") treads.push_back(f);
}

/// The change-in-level findings within 0.3 m of a truth cable's rectangle (its bevel-slope findings left out).
inline std::vector<const host::Finding*> cableFindings(const Pipeline& p, const scenes::TruthBarrier& b) {
    std::vector<const host::Finding*> out;
    for (const auto* f : findingsOf(p, host::FindingKind::ChangeInLevel)) {
        const glm::dvec3 q = f->location;
        if (q.x < b.rect.x0 - 0.3 || q.x > b.rect.x1 + 0.3 || q.y < b.rect.y0 - 0.3 || q.y > b.rect.y1 + 0.3 ||
            f->limitKey == "level_change_bevel_slope_max")
            continue;
        out.push_back(f);
    }
    return out;
}

/// A truth ramp's running slope (rise over run along its patch's direction).
inline double truthRampSlope(const scenes::Patch& patch) {
    const double run = (patch.dir == scenes::Dir::PosX || patch.dir == scenes::Dir::NegX)
                           ? patch.rect.x1 - patch.rect.x0
                           : patch.rect.y1 - patch.rect.y0;
    return (patch.zHigh - patch.zLow) / run;
}

inline double planDistance(glm::dvec3 a, glm::dvec3 b) {
    return glm::length(glm::dvec2(a) - glm::dvec2(b));
}

/// Doors and passages: each found (recall 1.0) with its clear width within 2 cm (a jamb face read from voxel
/// centroids is off by the scan noise, 3 mm, plus what the centroid of a partly filled voxel shifts); every door
/// finding is a truth door (precision).
/// Whether a finding counts among the level findings whose precision is checked (thresholds and raised strips; the
/// bevel-slope findings and the graph's too-high steps, "step ...", which are surfaces' edges, left out).
inline bool isLevelFinding(const host::Finding& f) {
    return (f.kind == host::FindingKind::Threshold || f.kind == host::FindingKind::ChangeInLevel) &&
           f.limitKey != "level_change_bevel_slope_max" && f.element.rfind("step ", 0) != 0;
}

/// Whether a level finding lies at a truth door's threshold or on a truth barrier (within 0.3 m of its rectangle).
inline bool levelFindingIsTrue(const scenes::SceneTruth& t, const host::Finding& f) {
    for (const auto& d : t.doors)
        if (d.threshold >= 0.005 && planDistance(f.location, d.centre) <= 0.6 &&
            std::abs(f.location.z - d.centre.z) < 0.3)
            return true;
    for (const auto& b : t.barriers) {
        const glm::dvec3 q = f.location;
        if (q.x >= b.rect.x0 - 0.3 && q.x <= b.rect.x1 + 0.3 && q.y >= b.rect.y0 - 0.3 && q.y <= b.rect.y1 + 0.3)
            return true;
    }
    return false;
}

/// The slope finding of a truth ramp: the last one inside its patch, or null.
inline const host::Finding* rampFindingIn(const Pipeline& p, const scenes::Patch& patch) {
    const host::Finding* found = nullptr;
    for (const auto* f : findingsOf(p, host::FindingKind::RampSlope))
        if (patch.rect.contains(glm::dvec2(f->location))) found = f;
    return found;
}

inline void checkDoors(const Pipeline& p) {
    const auto doors = findingsOf(p, host::FindingKind::DoorWidth);
    size_t truthDoors = 0;
    for (const auto& d : p.scene.truth.doors) {
        if (d.kind == "window") continue;
        ++truthDoors;
        const host::Finding* best = nullptr;
        for (const auto* f : doors)
            if (planDistance(f->location, d.centre) < 0.5 && std::abs(f->location.z - d.centre.z) < 0.3) best = f;
        ASSERT_NE(best, nullptr) << d.name << " (" << d.width << " m) not found";
        EXPECT_NEAR(best->measured, d.width, 0.02) << d.name;
        EXPECT_EQ(best->pass, d.width >= 0.815) << d.name;
        // The headroom under its lintel: the truth's clear height above the threshold, plus the threshold (the
        // audit measures from the floor beside it), within 2 cm.
        bool headroom = false;
        for (const auto& f : p.audit.findings) {
            if (f.kind != host::FindingKind::Headroom || planDistance(f.location, best->location) > 1e-6) continue;
            headroom = true;
            EXPECT_NEAR(f.measured, d.height + d.threshold, 0.02) << d.name << " headroom";
        }
        EXPECT_TRUE(headroom) << d.name << ": no headroom measured";
    }
    size_t matched = 0;
    for (const auto* f : doors)
        for (const auto& d : p.scene.truth.doors)
            if (d.kind != "window" && planDistance(f->location, d.centre) < 0.5) {
                ++matched;
                break;
            }
    EXPECT_GE(double(matched), 0.95 * double(doors.size()))
        << doors.size() << " door findings, " << truthDoors << " truth doors";
}

/// Each found threshold's and cable's height against its stated uncertainty: the uncertainty covers the error
/// (at least half of it: within two sigma) without overstating it many times (at most 5 times the error, or 2.5 mm
/// where the error is under 0.5 mm). Matched as in checkBarriers. Prints one line per finding.
inline void checkLevelUncertainties(const Pipeline& p, const std::string& scene) {
    auto check = [&](const host::Finding& f, double truth, const std::string& name) {
        const double err = std::abs(f.measured - truth);
        std::printf("%s %s: %.1f mm (truth %.1f), error %.2f mm, uncertainty %.2f mm\n", scene.c_str(), name.c_str(),
                    1000 * f.measured, 1000 * truth, 1000 * err, 1000 * f.uncertainty);
        EXPECT_GE(f.uncertainty, 0.5 * err) << scene << " " << name;
        EXPECT_LE(f.uncertainty, 5 * std::max(err, 0.0005)) << scene << " " << name;
    };
    for (const auto& d : p.scene.truth.doors) {
        if (d.threshold < 0.005) continue;
        for (const auto* f : findingsOf(p, host::FindingKind::Threshold))
            if (planDistance(f->location, d.centre) <= 0.6 && f->limitKey != "level_change_bevel_slope_max")
                check(*f, d.threshold, d.name + " threshold");
    }
    for (const auto& b : p.scene.truth.barriers) {
        if (b.kind != "cable") continue;
        for (const auto* f : cableFindings(p, b)) check(*f, b.height, b.name);
    }
}

/// Thresholds (in doors) and cables (changes in level elsewhere): found, heights within 5 mm.
inline void checkBarriers(const Pipeline& p) {
    for (const auto& d : p.scene.truth.doors) {
        if (d.threshold < 0.005) continue;
        bool found = false;
        for (const auto* f : findingsOf(p, host::FindingKind::Threshold)) {
            // The bevel of a threshold is judged on its own (BevelsMeasured...); here the height.
            if (planDistance(f->location, d.centre) > 0.6 || f->limitKey == "level_change_bevel_slope_max") continue;
            found = true;
            EXPECT_NEAR(f->measured, d.threshold, 0.005) << d.name;
            EXPECT_EQ(f->pass, d.threshold <= 0.013) << d.name;
        }
        EXPECT_TRUE(found) << d.name << ": threshold of " << d.threshold << " m not found";
    }
    for (const auto& b : p.scene.truth.barriers) {
        if (b.kind != "cable") continue;
        const auto found = cableFindings(p, b);
        for (const auto* f : found) EXPECT_NEAR(f->measured, b.height, 0.005) << b.name;
        EXPECT_FALSE(found.empty()) << b.name << " (" << b.height << " m) not found";
    }
    // Precision: 95 % or more of the threshold findings and the raised strips among the changes in level lie at a
    // truth door's threshold or on a truth barrier (a cable found in two strips is two true findings). The other
    // changes in level, named "step", are the graph's steps too high (a platform's edge, a ramp's side): edges of
    // the truth's surfaces, not barriers.
    size_t heights = 0, matched = 0;
    for (const auto& f : p.audit.findings) {
        if (!isLevelFinding(f)) continue;
        ++heights;
        const bool truth = levelFindingIsTrue(p.scene.truth, f);
        matched += truth ? 1 : 0;
        if (!truth)
            std::cout << "  not in the truth: " << f.element << " " << f.measured << " m at " << f.location.x << ","
                      << f.location.y << "," << f.location.z << "\n";
    }
    EXPECT_GE(double(matched), 0.95 * double(heights)) << matched << " of " << heights << " level findings are true";
}

/// The truth's clear run from p along the unit plan direction u: to the first solid in the body's height band or the
/// end of the walkable floor (a drop, a step of more than 0.1 m), at most 3 m. Sphere-traced in steps of 5-20 mm.
inline double truthRun(const scenes::SceneTruth& t, glm::dvec3 p, glm::dvec2 u) {
    double s = 0, z = p.z;
    while (s < 3.0) {
        const glm::dvec3 q(p.x + u.x * s, p.y + u.y * s, z);
        const scenes::TruthSurface* surf = t.surfaceAt(q, 0.1);
        if (!surf || !surf->walkable) return s;
        if (auto h = t.heightAt(surf->id, glm::dvec2(q))) z = *h;
        const double d = t.distanceToNearestObstacle(glm::dvec3(q.x, q.y, z));
        if (d <= 1e-4) return s;
        s += std::clamp(d, 0.005, 0.02);
    }
    return 3.0;
}

/// The truth's clear width through p: the shortest chord through it over directions 2 degrees apart (through a point
/// of a straight corridor the shortest chord is the one across).
inline double truthChord(const scenes::SceneTruth& t, glm::dvec3 p) {
    double best = 1e9;
    for (int k = 0; k < 90; ++k) {
        const glm::dvec2 u(std::cos(2.0 * k * DEG), std::sin(2.0 * k * DEG));
        best = std::min(best, truthRun(t, p, u) + truthRun(t, p, -u));
    }
    return best;
}

/// Every corridor finding's narrowest width equals the truth's chord there (precision); each truth
/// corridor leg (a patch of a "corridor" surface) has a finding inside it whose width is the leg's within 2 cm
/// (recall). Returns the number of corridor findings.
inline size_t checkCorridors(const Pipeline& p) {
    // Two faces, each read from its voxel centroids: within 2 cm, or half a voxel where the voxels are coarser.
    const double tol = std::max(0.02, 0.5 * p.model.voxelSize);
    size_t n = 0;
    for (const auto* f : findingsOf(p, host::FindingKind::CorridorWidth)) {
        if (f->limitKey == "ramp_width_min" || f->element.rfind("corridor ", 0) != 0) continue;
        ++n;
        const double truth = truthChord(p.scene.truth, f->location);
        std::cout << "  corridor " << f->element << ": measured " << f->measured << " +- " << f->uncertainty
                  << " m, truth " << truth << " m, narrow stretch " << f->extent << " m\n";
        // Where unseen space bounds the width (a face no station saw) it is a lower bound, and its uncertainty
        // reaches the chord between seen faces: never wider than what is there, the truth within the uncertainty.
        if (f->element.find("(bounded by unseen floor)") != std::string::npos) {
            EXPECT_LE(f->measured, truth + tol) << f->element << " at " << f->location.x << "," << f->location.y;
            EXPECT_GE(f->measured + f->uncertainty + tol, truth) << f->element;
        } else {
            EXPECT_NEAR(f->measured, truth, tol) << f->element << " at " << f->location.x << "," << f->location.y;
        }
    }
    for (const auto& s : p.scene.truth.surfaces) {
        if (s.kind != "corridor") continue;
        for (const auto& patch : s.patches) {
            const double w = std::min(patch.rect.x1 - patch.rect.x0, patch.rect.y1 - patch.rect.y0);
            const host::Finding* found = nullptr;
            for (const auto* f : findingsOf(p, host::FindingKind::CorridorWidth))
                if (f->element.rfind("corridor ", 0) == 0 && f->location.x > patch.rect.x0 &&
                    f->location.x < patch.rect.x1 && f->location.y > patch.rect.y0 && f->location.y < patch.rect.y1)
                    found = f;
            EXPECT_NE(found, nullptr) << s.name << " leg " << patch.rect.x0 << "," << patch.rect.y0 << " not found";
            if (!found) continue;
            if (found->element.find("(bounded by unseen floor)") != std::string::npos) {
                EXPECT_LE(found->measured, w + tol) << s.name << " leg at " << patch.rect.x0 << "," << patch.rect.y0;
                EXPECT_GE(found->measured + found->uncertainty + tol, w) << s.name << " leg at " << patch.rect.x0;
            } else {
                EXPECT_NEAR(found->measured, w, tol) << s.name << " leg at " << patch.rect.x0 << "," << patch.rect.y0;
            }
            EXPECT_EQ(found->pass, w >= 0.915);
        }
    }
    return n;
}

/// The truth's clear circle at c (diameter, at most 3 m): to the nearest solid, and to the end of the walkable floor
/// along rays 5 degrees apart (a stair well, a platform's edge: the solids' distance does not see a drop).
inline double truthCircleAt(const scenes::SceneTruth& t, glm::dvec3 c) {
    double r = std::min(1.5, t.distanceToNearestObstacle(c));
    for (int k = 0; k < 72 && r > 0; ++k)
        r = std::min(r, truthRun(t, c, {std::cos(5.0 * k * DEG), std::sin(5.0 * k * DEG)}));
    return 2 * r;
}

/// The truth's largest clear circle (diameter, at most 3 m) centred within `radius` of `place`, on a 2 cm grid. The
/// solids' distance bounds each centre's circle from above, so centres are tried best bound first.
inline double truthLargestCircle(const scenes::SceneTruth& t, glm::dvec3 place, double radius = 0.0) {
    std::vector<std::pair<double, glm::dvec3>> cand;
    for (double dx = -radius; dx <= radius + 1e-9; dx += 0.02)
        for (double dy = -radius; dy <= radius + 1e-9; dy += 0.02) {
            if (dx * dx + dy * dy > radius * radius + 1e-9) continue;
            const glm::dvec3 c(place.x + dx, place.y + dy, place.z);
            if (t.isFreeAt(c)) cand.emplace_back(std::min(3.0, 2.0 * t.distanceToNearestObstacle(c)), c);
        }
    std::sort(cand.begin(), cand.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    double best = 0;
    for (const auto& [bound, c] : cand) {
        if (bound <= best) break;
        best = std::max(best, truthCircleAt(t, c));
    }
    return best;
}

/// Whether the truth's nearest solid to p in the body's band is furniture (its footprint, a convex polygon).
inline bool nearestIsFurniture(const scenes::SceneTruth& t, glm::dvec3 p) {
    double best = 1e9;
    bool furniture = false;
    for (const auto& s : t.solids) {
        if (s.z1 < p.z + 0.2 || s.z0 > p.z + 1.8 || s.footprint.size() < 2) continue;
        double d = 1e9;
        for (size_t i = 0; i < s.footprint.size(); ++i) {
            const glm::dvec2 a = s.footprint[i], b = s.footprint[(i + 1) % s.footprint.size()];
            const double u = std::clamp(glm::dot(glm::dvec2(p) - a, b - a) / glm::dot(b - a, b - a), 0.0, 1.0);
            d = std::min(d, glm::length(glm::dvec2(p) - (a + u * (b - a))));
        }
        if (d < best) best = d, furniture = s.cls == scenes::SurfaceClass::FurnitureSide;
    }
    return furniture;
}

/// Turning spaces. At each finding's centre the truth's clear circle (to the nearest solid, or the end of the floor
/// along rays 5 degrees apart) has the measured diameter. In front of every truth door on both sides (the audit's
/// place: the standard's 1.525 m diameter out from the wall's face) a finding reports the truth's largest circle
/// there.
inline void checkTurning(const Pipeline& p) {
    // A circle is bounded by one face: a wall's face lies on its voxel centroids (a few mm), a table top's edge is
    // read from its outermost sample, up to a voxel inside it. Within a voxel plus 1 cm.
    // A table's top is sampled in the scan's rows, up to 10 cm apart at these densities: its edge is read up to
    // that far inside, the diameter up to twice that too large.
    const double wallTol = p.model.voxelSize + 0.01;
    const auto turns = findingsOf(p, host::FindingKind::TurningSpace);
    for (const auto* f : turns) {
        const double tol = nearestIsFurniture(p.scene.truth, f->location) ? 0.2 : wallTol;
        // Where unseen floor bounds the circle the diameter is a lower bound (the truth has no shadows).
        if (f->element.find("unseen") != std::string::npos) {
            EXPECT_LE(f->measured, truthCircleAt(p.scene.truth, f->location) + tol) << f->element;
            continue;
        }
        // The nearest solid exactly (a jamb's corner falls between rays), and the end of the floor along rays.
        const double r = 0.5 * truthCircleAt(p.scene.truth, f->location);
        std::cout << "  turning " << f->element << " at " << f->location.x << "," << f->location.y << ": measured "
                  << f->measured << " m, truth " << 2 * r << " m\n";
        EXPECT_NEAR(f->measured, 2 * r, tol) << f->element << " at " << f->location.x << "," << f->location.y;
    }
    for (const auto& d : p.scene.truth.doors) {
        if (d.kind == "window") continue;
        // Across the wall: the plan axis along which both sides are free floor.
        glm::dvec2 n(1, 0);
        if (!(p.scene.truth.isFreeAt(d.centre + glm::dvec3(1.0, 0, 0)) &&
              p.scene.truth.isFreeAt(d.centre - glm::dvec3(1.0, 0, 0))))
            n = glm::dvec2(0, 1);
        for (int side : {1, -1}) {
            const glm::dvec3 place = d.centre + glm::dvec3(double(side) * n * (0.075 + 0.5 * 1.525), 0.0);
            // The audit's place stands on the measured wall depth: the truth's search disc is taken 5 cm smaller
            // and 5 cm larger, and the measured diameter must lie between the two.
            const double tol = wallTol;
            const double lo = truthLargestCircle(p.scene.truth, place, 0.45);
            const double hi = truthLargestCircle(p.scene.truth, place, 0.55);
            const host::Finding* found = nullptr;
            for (const auto* f : turns)
                if (f->element.find(" side ") != std::string::npos && planDistance(f->location, place) < 0.6 &&
                    std::abs(f->location.z - place.z) < 0.3)
                    found = f;
            EXPECT_NE(found, nullptr) << d.name << " side " << side << " at " << place.x << "," << place.y
                                      << ": no turning space judged";
            if (!found) continue;
            std::cout << "  turning " << d.name << " side " << side << ": measured " << found->measured << " m, truth "
                      << lo << "-" << hi << " m\n";
            // Where unseen floor bounds it, the measured diameter is only a lower bound.
            if (found->element.find("unseen") == std::string::npos) {
                EXPECT_GE(found->measured, lo - tol) << d.name << " side " << side;
            }
            EXPECT_LE(found->measured, hi + tol) << d.name << " side " << side;
            EXPECT_EQ(found->pass, found->measured >= 1.525);
        }
    }
}

/// Headroom along routes against the truth's clear height (SceneTruth::headroomAt: the lowest underside of a solid,
/// a ceiling or a slab over the point). Every place finding (not a door's lintel) lies where the truth's clear height
/// is below the reporting height and measures it within 2 cm (precision and accuracy); every truth place of walkable
/// floor with a clear height in [1.0, 2.5) m outside the doors, sampled every 0.1 m, has a finding in it (recall).
/// Returns the number of place findings.
inline size_t checkHeadroom(const Pipeline& p, double limit) {
    const scenes::SceneTruth& t = p.scene.truth;
    size_t n = 0;
    std::vector<const host::Finding*> places;
    for (const auto* f : findingsOf(p, host::FindingKind::Headroom)) {
        if (f->element.rfind("headroom ", 0) != 0) continue;
        ++n;
        places.push_back(f);
        const double truth = t.headroomAt(f->location);
        std::cout << "  " << f->element << " at " << f->location.x << "," << f->location.y << "," << f->location.z
                  << ": measured " << f->measured << " m, truth " << truth << " m\n";
        EXPECT_NEAR(f->measured, truth, 0.02) << f->element;
        if (std::abs(truth - limit) > 0.02) {
            EXPECT_EQ(f->pass, truth >= limit) << f->element;
        }
    }
    // The truth's low places: walkable floor sampled every 0.1 m, outside the door openings (their lintels are
    // judged with the doors).
    auto inDoor = [&](glm::dvec3 q) {
        for (const auto& d : t.doors)
            if (planDistance(q, d.centre) < 0.5 * d.width + 0.3 && std::abs(q.z - d.centre.z) < 0.3) return true;
        return false;
    };
    std::vector<glm::dvec3> low;
    for (const auto& s : t.surfaces) {
        if (!s.walkable) continue;
        for (const auto& patch : s.patches)
            for (double x = patch.rect.x0 + 0.05; x < patch.rect.x1; x += 0.1)
                for (double y = patch.rect.y0 + 0.05; y < patch.rect.y1; y += 0.1) {
                    const glm::dvec3 q(x, y, patch.heightAt({x, y}));
                    const double h = t.headroomAt(q);
                    if (h >= 1.0 && h < 2.5 && t.isFreeAt(q) && !inDoor(q)) low.push_back(q);
                }
    }
    // Grouped by 0.15 m neighbourhoods; each group of 5 samples or more holds a finding within 0.15 m of a sample.
    std::vector<int> group(low.size(), -1);
    int groups = 0;
    for (size_t s = 0; s < low.size(); ++s) {
        if (group[s] >= 0) continue;
        std::vector<size_t> stack{s}, member;
        group[s] = groups;
        while (!stack.empty()) {
            const size_t k = stack.back();
            stack.pop_back();
            member.push_back(k);
            for (size_t q = 0; q < low.size(); ++q)
                if (group[q] < 0 && planDistance(low[q], low[k]) < 0.15 && std::abs(low[q].z - low[k].z) < 0.1)
                    group[q] = groups, stack.push_back(q);
        }
        ++groups;
        if (member.size() < 5) continue;
        bool found = false;
        for (const auto* f : places)
            for (size_t k : member)
                if (planDistance(f->location, low[k]) < 0.15 && std::abs(f->location.z - low[k].z) < 0.1) found = true;
        EXPECT_TRUE(found) << "a truth place of " << member.size() << " samples with clear height "
                           << t.headroomAt(low[member.front()]) << " m at " << low[member.front()].x << ","
                           << low[member.front()].y << " has no headroom finding";
    }
    return n;
}

/// The office's stair: every riser found (recall 1.0), each within 1 cm; the treads within 2 cm (the landing is not
/// a tread); its risers closed, every one judged is (no gap of more than two voxels in its plane), half or more
/// judged.
inline void checkStairs(const Pipeline& p) {
    ASSERT_FALSE(p.scene.truth.stairs.empty());
    const auto& st = p.scene.truth.stairs.front();
    std::vector<const host::Finding*> risers, treads;
    stairSteps(p, risers, treads);
    // Every riser (recall 1.0), each within 1 cm; the treads within 2 cm (the landing is not a tread).
    EXPECT_EQ(int(risers.size()), st.risers);
    for (const auto* f : risers) EXPECT_NEAR(f->measured, st.riser, 0.01) << f->element;
    EXPECT_GE(treads.size(), size_t(st.risers - 2));
    for (const auto* f : treads) EXPECT_NEAR(f->measured, st.tread, 0.02) << f->element;
    size_t judged = 0;
    for (const auto& f : p.audit.findings) {
        if (f.limitKey != "stair_open_riser_max" || !f.measurable) continue;
        ++judged;
        EXPECT_TRUE(f.pass) << f.element << ": open part " << f.measured << " m";
    }
    std::cout << "  closed risers judged: " << judged << " of " << st.risers << "\n";
    EXPECT_GE(judged, size_t(st.risers / 2));
}

/// The truth pairs whose wheelchair reachability, as the audit reports it from the pair's start, differs from the
/// truth's known routes under the same limits (`scenes::reachableFor`), each named with both reasons. `pairs`: how
/// many pairs were compared.
inline std::vector<std::string> wheelchairMismatches(const Pipeline& p, const std::string& preset, size_t* pairs) {
    std::vector<std::string> out;
    *pairs = 0;
    const host::AbilityProfile wheel = host::builtinProfiles()[2];
    const scenes::AbilityLimits limits{wheel.maxStepUp, wheel.minPassageWidth, wheel.mayUseStairs, wheel.maxSlopeDeg};
    auto standard = host::loadStandard("ada2010");
    if (!standard) {
        ADD_FAILURE() << standard.error().message;
        return out;
    }
    std::map<std::tuple<double, double, double>, host::AuditResult> byStart; // pairs sharing a start share its audit
    for (const auto& pair : p.scene.truth.pairs) {
        const auto key = std::make_tuple(pair.start.x, pair.start.y, pair.start.z);
        if (!byStart.count(key)) {
            host::Context ctx;
            auto audit = host::runAudit(ctx, {}, p.model, p.graph, *standard, {wheel}, pair.start);
            if (!audit) {
                ADD_FAILURE() << audit.error().message;
                return out;
            }
            byStart.emplace(key, std::move(*audit));
        }
        const host::AuditResult* a = &byStart.at(key);
        // The walk surface under the goal: the model's surface of the nearest walk point at its height (the
        // default density leaves gaps of a few decimetres in a floor).
        const glm::dvec3 goal(pair.goal - p.model.origin);
        int32_t sid = -1;
        double best = 1.0;
        for (size_t i = 0; i < p.model.size(); ++i) {
            const glm::dvec3 q(p.model.points[i]);
            if (p.model.surfaceId[i] >= 0 && std::abs(q.z - goal.z) < 0.1 && planDistance(q, goal) < best)
                best = planDistance(q, goal), sid = p.model.surfaceId[i];
        }
        ++*pairs;
        if (sid < 0) {
            out.push_back(pair.name + ": no walk surface under the goal");
            continue;
        }
        // The surface's own entry, unless the goal's node lies in a part of it the profile does not reach (a
        // room behind a narrow passage on the same floor). Where the graph's nearest node stands on no walk surface
        // (a scrap of floor too small for one), the goal's node is that surface's nearest within 1.5 m: office-small's
        // store at 2 M points, its floor mostly the blind disc under its scanner, has its nearest node on no surface
        // and 7 nodes on the ground floor's 1.06 m away, a part no way reaches; the store read reached.
        int32_t goalNode = host::NodeLocator(p.graph).nearest(glm::vec3(goal), 0.3f, 1.0f);
        if (goalNode < 0 || p.graph.nodes[size_t(goalNode)].surfaceId != sid) {
            goalNode = -1;
            double nearest = 1.5;
            for (uint32_t n = 0; n < p.graph.nodes.size(); ++n) {
                const glm::dvec3 q(p.graph.nodes[n].position);
                if (p.graph.nodes[n].surfaceId == sid && std::abs(q.z - goal.z) < 0.3 &&
                    planDistance(q, goal) < nearest)
                    nearest = planDistance(q, goal), goalNode = int32_t(n);
            }
        }
        bool reached = false;
        std::string why;
        for (const auto& s : a->reachability[0].surfaces)
            if (s.surfaceId == sid && s.nodes.empty()) reached = s.reachable, why = s.reason;
        for (const auto& s : a->reachability[0].surfaces)
            if (s.surfaceId == sid && std::find(s.nodes.begin(), s.nodes.end(), uint32_t(goalNode)) != s.nodes.end())
                reached = false, why = s.reason;
        if (reached != scenes::reachableFor(pair, limits).reachable)
            out.push_back(preset + ": " + pair.name + ": audit " + (reached ? "reached" : "not reached (" + why + ")") +
                          ", truth " + (reached ? "not: " + scenes::reachableFor(pair, limits).reason : "reached"));
    }
    return out;
}

/// The wheelchair reachability the audit reports from each truth pair's start agrees with the truth's known routes
/// under the same limits (`scenes::reachableFor`).
inline void checkWheelchairReachability(const Pipeline& p, const std::string& preset) {
    size_t pairs = 0;
    for (const auto& m : wheelchairMismatches(p, preset, &pairs)) ADD_FAILURE() << m;
}

} // namespace auditscenes
