// #19's acceptance line by line on one scene (test_audit_scenes, test_audit_office): each line's measure against
// the truth, its verdict, and whether the audit's own uncertainty says it cannot meet the tolerance.
#pragma once

#include "audit_scene_checks.h"

namespace auditscenes {

/// One line of #19's acceptance on one scene: what it asks, what the audit measured against the truth, whether it
/// holds, and (a measurement out of its tolerance) whether the audit's own uncertainty says it cannot meet it: the
/// largest error's finding carries a one-sigma uncertainty above the tolerance and the error lies within two of it
/// (a detection fault, such as two risers read as one, lies further out and is not excused).
struct AcceptanceLine {
    std::string line, measured;
    bool pass = false;
    bool saysSo = false;
};

/// Every line of the acceptance on one scene (doors, the narrow passage, thresholds, cables, stairs, ramps, their
/// precision, the wheelchair reachability), as rows; nothing here adds a test failure. The match rules are those of
/// the checks above: a door within 0.5 m in plan (0.3 m in height), a threshold within 0.6 m of its door, a cable's
/// strip within 0.3 m of its rectangle, a ramp's slope finding inside its patch, a riser or tread on its flight.
inline std::vector<AcceptanceLine> acceptanceLines(const Pipeline& p, const std::string& preset) {
    const scenes::SceneTruth& t = p.scene.truth;
    std::vector<AcceptanceLine> rows;
    char buf[256];
    // The largest |measured - truth| among matched findings and its finding's uncertainty, for one tolerance.
    struct Errors {
        double worst = 0, sigma = 0;
        size_t n = 0;
        void add(double err, double unc) {
            ++n;
            if (std::abs(err) > std::abs(worst)) worst = err, sigma = unc;
        }
    };
    auto within = [&](const std::string& line, const Errors& e, double tol, double scale, const char* unit) {
        AcceptanceLine r{line, "", e.n == 0 || std::abs(e.worst) <= tol + 1e-12, false};
        std::snprintf(buf, sizeof buf, "%zu measured, worst %+.1f %s (uncertainty %.1f %s)", e.n, scale * e.worst, unit,
                      scale * e.sigma, unit);
        r.measured = e.n ? buf : "none measured";
        r.saysSo = !r.pass && e.sigma > tol && std::abs(e.worst) <= 2 * e.sigma;
        rows.push_back(r);
    };
    auto count = [&](const std::string& line, size_t found, size_t of, bool pass) {
        std::snprintf(buf, sizeof buf, "%zu of %zu", found, of);
        rows.push_back({line, buf, pass, false});
    };

    // Doors, passages and openings; the narrow passages (narrower than 0.8 m) on their own line.
    const auto doors = findingsOf(p, host::FindingKind::DoorWidth);
    size_t truthDoors = 0, foundDoors = 0;
    Errors doorErr, passageErr;
    std::string missingDoors;
    for (const auto& d : t.doors) {
        if (d.kind == "window") continue;
        ++truthDoors;
        const host::Finding* best = nullptr;
        for (const auto* f : doors)
            if (planDistance(f->location, d.centre) < 0.5 && std::abs(f->location.z - d.centre.z) < 0.3) best = f;
        if (!best) {
            missingDoors += " " + d.name;
            continue;
        }
        ++foundDoors;
        (d.width < 0.8 ? passageErr : doorErr).add(best->measured - d.width, best->uncertainty);
    }
    if (truthDoors)
        count("doors found (recall 1.0)" + (missingDoors.empty() ? std::string() : "; missing:" + missingDoors),
              foundDoors, truthDoors, foundDoors == truthDoors);
    size_t doorsTrue = 0;
    for (const auto* f : doors)
        for (const auto& d : t.doors)
            if (d.kind != "window" && planDistance(f->location, d.centre) < 0.5) {
                ++doorsTrue;
                break;
            }
    if (truthDoors) within("door clear widths within 2 cm", doorErr, 0.02, 100, "cm");
    if (!t.narrowPassages().empty()) within("narrow passage width within 2 cm", passageErr, 0.02, 100, "cm");

    // Thresholds (in the doors) and cables (changes in level elsewhere); the bevels are judged on their own.
    size_t truthThresholds = 0, foundThresholds = 0;
    Errors thresholdErr, cableErr;
    std::string missingThresholds;
    for (const auto& d : t.doors) {
        if (d.threshold < 0.005) continue;
        ++truthThresholds;
        bool found = false;
        for (const auto* f : findingsOf(p, host::FindingKind::Threshold)) {
            if (planDistance(f->location, d.centre) > 0.6 || f->limitKey == "level_change_bevel_slope_max") continue;
            found = true;
            thresholdErr.add(f->measured - d.threshold, f->uncertainty);
        }
        foundThresholds += found ? 1 : 0;
        if (!found) missingThresholds += " " + d.name;
    }
    if (truthThresholds)
        count("thresholds found (recall 1.0)" +
                  (missingThresholds.empty() ? std::string() : "; missing at:" + missingThresholds),
              foundThresholds, truthThresholds, foundThresholds == truthThresholds);
    if (truthThresholds) within("threshold heights within 5 mm", thresholdErr, 0.005, 1000, "mm");
    size_t truthCables = 0, foundCables = 0;
    for (const auto& b : t.barriers) {
        if (b.kind != "cable") continue;
        ++truthCables;
        const auto found = cableFindings(p, b);
        for (const auto* f : found) cableErr.add(f->measured - b.height, f->uncertainty);
        foundCables += found.empty() ? 0 : 1;
    }
    if (truthCables) count("cables found (recall 1.0)", foundCables, truthCables, foundCables == truthCables);
    if (truthCables) within("cable heights within 5 mm", cableErr, 0.005, 1000, "mm");
    // The level findings' precision (the graph's too-high steps, "step ...", are surfaces' edges, not barriers).
    size_t heights = 0, heightsTrue = 0;
    for (const auto& f : p.audit.findings) {
        if (!isLevelFinding(f)) continue;
        ++heights;
        heightsTrue += levelFindingIsTrue(t, f) ? 1 : 0;
    }

    // Stairs: every riser (recall), each within 1 cm; the treads within 2 cm. A riser or tread finding lies on the
    // flight when it is within 0.5 m in plan of one of its treads or landings.
    std::vector<const host::Finding*> risers, treads;
    stairSteps(p, risers, treads);
    size_t stepsTrue = 0;
    auto onStair = [&](const host::Finding* f) {
        for (const auto& st : t.stairs) {
            std::vector<int> ids = st.treadIds;
            ids.insert(ids.end(), st.landingIds.begin(), st.landingIds.end());
            for (int id : ids)
                if (const scenes::TruthSurface* s = t.surface(id))
                    for (const auto& patch : s->patches)
                        if (patch.rect.contains(glm::dvec2(f->location), 0.5)) return true;
        }
        return false;
    };
    for (const auto* f : risers) stepsTrue += onStair(f) ? 1 : 0;
    for (const auto* f : treads) stepsTrue += onStair(f) ? 1 : 0;
    if (!t.stairs.empty()) {
        int truthRisers = 0;
        for (const auto& st : t.stairs) truthRisers += st.risers;
        const auto& st = t.stairs.front();
        count("stair risers found (recall 1.0; as many as the truth's)", risers.size(), size_t(truthRisers),
              int(risers.size()) == truthRisers);
        Errors riserErr, treadErr;
        for (const auto* f : risers) riserErr.add(f->measured - st.riser, f->uncertainty);
        for (const auto* f : treads) treadErr.add(f->measured - st.tread, f->uncertainty);
        within("risers within 1 cm", riserErr, 0.01, 100, "cm");
        count("treads found (the truth's less the landing, at most one more missed)", treads.size(),
              size_t(truthRisers - 1), int(treads.size()) >= truthRisers - 2);
        within("treads within 2 cm", treadErr, 0.02, 100, "cm");
    }

    // Ramps: every truth ramp has a slope finding inside its patch, within 0.3 degrees.
    const auto slopes = findingsOf(p, host::FindingKind::RampSlope);
    size_t truthRamps = 0, foundRamps = 0, rampsTrue = 0;
    Errors slopeErr;
    for (const auto& s : t.surfaces) {
        if (s.kind != "ramp") continue;
        ++truthRamps;
        const scenes::Patch& patch = s.patches.front();
        const double truthSlope = truthRampSlope(patch);
        const host::Finding* found = rampFindingIn(p, patch);
        if (!found) continue;
        ++foundRamps;
        // In degrees; the slope's uncertainty (rise/run) taken to degrees at the measured slope.
        const double m = found->measured;
        slopeErr.add((std::atan(m) - std::atan(truthSlope)) / DEG, found->uncertainty / (1 + m * m) / DEG);
    }
    for (const auto* f : slopes)
        for (const auto& s : t.surfaces)
            if (s.kind == "ramp" && s.patches.front().rect.contains(glm::dvec2(f->location))) {
                ++rampsTrue;
                break;
            }
    if (truthRamps) {
        count("ramps found (recall 1.0)", foundRamps, truthRamps, foundRamps == truthRamps);
        within("ramp slopes within 0.3 deg", slopeErr, 0.3, 1, "deg");
    }

    // Precision among the findings of those kinds (doors, thresholds and raised strips, risers and treads, ramps).
    const size_t all = doors.size() + heights + risers.size() + treads.size() + slopes.size();
    const size_t correct = doorsTrue + heightsTrue + stepsTrue + rampsTrue;
    std::snprintf(buf, sizeof buf,
                  "%zu of %zu true (doors %zu/%zu, levels %zu/%zu, stair steps %zu/%zu, ramps %zu/%zu)", correct, all,
                  doorsTrue, doors.size(), heightsTrue, heights, stepsTrue, risers.size() + treads.size(), rampsTrue,
                  slopes.size());
    rows.push_back({"precision >= 0.95 among those kinds", buf, double(correct) >= 0.95 * double(all), false});

    size_t pairs = 0;
    const auto mismatches = wheelchairMismatches(p, preset, &pairs);
    std::string why;
    for (const auto& m : mismatches) why += "; " + m;
    std::snprintf(buf, sizeof buf, "%zu of %zu pairs agree", pairs - mismatches.size(), pairs);
    rows.push_back({"wheelchair reachability = scenes::reachableFor", buf + why, mismatches.empty(), false});
    return rows;
}

/// Prints the lines as a table (scene, voxel, each line with its measure and verdict) and returns how many fail.
inline size_t printAcceptance(const Pipeline& p, const std::string& preset, const std::vector<AcceptanceLine>& rows) {
    size_t failing = 0;
    std::cout << "acceptance of #19 on " << preset << " (voxel " << p.model.voxelSize << " m):\n";
    for (const auto& r : rows) {
        failing += r.pass ? 0 : 1;
        std::cout << "  | " << r.line << " | " << r.measured << " | "
                  << (r.pass     ? "pass"
                      : r.saysSo ? "FAIL (the uncertainty says so)"
                                 : "FAIL")
                  << " |\n";
    }
    return failing;
}

} // namespace auditscenes
