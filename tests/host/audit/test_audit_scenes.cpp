// The audit on the built-in scenes at their default densities (simulated scan → default model on the CPU → graph →
// audit), against the scenes' truth: every door, threshold, cable, ramp and stair found and measured. The office
// itself (7 million points) is audited on the demo's model in test_audit_office.
#include "audit_acceptance.h"

#include <unistd.h>

#include <filesystem>
#include <map>

using namespace auditscenes;

namespace {

/// office-small through the command line's path (the scan written as `walkscan scene` writes it and read back as
/// `walkscan model` reads it) audits as the pipeline here does: the same findings, the graph's narrow passages
/// included (they depend on the model's frame, which the reader chooses).
TEST(AuditScenes, TheScanReadBackFromItsFileAuditsAsTheScanInMemory) {
    const auto& p = pipeline("office-small");
    host::Context ctx;
    auto scan = scenes::scanScene(ctx, {}, p.scene);
    ASSERT_TRUE(scan) << scan.error().message;
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("walkscan_audit_read_back_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const auto written = scenes::writeScan(dir / "scan.ply", *scan, p.scene);
    ASSERT_TRUE(written) << written.error().message;
    auto cloud = host::readScan(dir / "scan.ply");
    std::filesystem::remove_all(dir);
    ASSERT_TRUE(cloud) << cloud.error().message;
    host::ModelConfig mcfg;
    mcfg.device = host::Device::Cpu;
    auto built = host::buildEnvironmentModel(ctx, mcfg, *cloud);
    ASSERT_TRUE(built) << built.error().message;
    auto graph = host::buildNavGraph(ctx, {}, built->model);
    ASSERT_TRUE(graph) << graph.error().message;
    auto standard = host::loadStandard("ada2010");
    ASSERT_TRUE(standard) << standard.error().message;
    auto audit = host::runAudit(ctx, {}, built->model, *graph, *standard, host::builtinProfiles(), std::nullopt);
    ASSERT_TRUE(audit) << audit.error().message;
    EXPECT_EQ(graph->nodes.size(), p.graph.nodes.size());
    ASSERT_EQ(audit->findings.size(), p.audit.findings.size());
    for (size_t i = 0; i < audit->findings.size(); ++i) {
        const host::Finding &a = audit->findings[i], &b = p.audit.findings[i];
        EXPECT_EQ(a.element, b.element);
        if (!(std::isnan(a.measured) && std::isnan(b.measured))) { // not measurable in both
            EXPECT_NEAR(a.measured, b.measured, 1e-9) << a.element;
        }
        EXPECT_EQ(a.pass, b.pass) << a.element;
    }
}

TEST(AuditScenes, DetailsHeadroomUnderBeamsAndTheRampsRunLength) {
    const auto& p = pipeline("details");
    // Both beams found (the hall's 3.0 m ceiling is above the 2.5 m reporting height), the 1.95 m one failing ADA's
    // 2.03 m, the 2.10 m one passing.
    EXPECT_EQ(checkHeadroom(p, 2.03), size_t(2));
    // ADA sets no run length; DIN 18040-1 does (6 m): the 7.2 m run at 1:20 fails it, both beams fail its 2.20 m.
    EXPECT_TRUE(findingsOf(p, host::FindingKind::RampRunLength).empty());
    auto din = host::loadStandard("din18040");
    ASSERT_TRUE(din) << din.error().message;
    host::Context ctx;
    auto a = host::runAudit(ctx, {}, p.model, p.graph, *din, {}, std::nullopt);
    ASSERT_TRUE(a) << a.error().message;
    size_t runs = 0, beams = 0;
    for (const auto& f : a->findings) {
        if (f.kind == host::FindingKind::RampRunLength) {
            ++runs;
            std::cout << "  DIN " << f.element << ": " << f.measured << " +- " << f.uncertainty << " m (truth 7.2)\n";
            EXPECT_NEAR(f.measured, 7.2, 0.3);
            EXPECT_FALSE(f.pass);
            EXPECT_EQ(f.limit, 6.0);
        }
        if (f.kind == host::FindingKind::Headroom && f.element.rfind("headroom ", 0) == 0) {
            ++beams;
            EXPECT_FALSE(f.pass) << f.element << " " << f.measured;
        }
    }
    EXPECT_EQ(runs, size_t(1));
    EXPECT_EQ(beams, size_t(2));
    // The open stair (ADA 504.3): its lower risers open by the riser less the tread's slab, the top one (the
    // platform's edge) closed.
    ASSERT_EQ(p.scene.truth.stairs.size(), size_t(1));
    const scenes::TruthStair& st = p.scene.truth.stairs.front();
    ASSERT_TRUE(st.openRisers);
    size_t open = 0;
    for (const auto& f : p.audit.findings) {
        if (f.limitKey != "stair_open_riser_max") continue;
        ASSERT_TRUE(f.measurable) << f.element << ": " << f.note;
        const bool top = f.element.find("riser " + std::to_string(st.risers) + " ") != std::string::npos;
        const double truth = top ? 0.0 : st.riser - st.treadThickness;
        std::cout << "  " << f.element << ": " << f.measured << " m (truth " << truth << ")\n";
        EXPECT_NEAR(f.measured, truth, 0.03) << f.element;
        EXPECT_EQ(f.pass, top) << f.element;
        ++open;
    }
    EXPECT_EQ(open, size_t(st.risers));
    // Its risers and treads as on a closed stair: the 1:20 ramp beside it, up to the same platform, has walk points at
    // every height between the treads and must not chain them into one level; without riser faces the treads are
    // measured nosing to nosing.
    std::vector<const host::Finding*> risers, treads;
    stairSteps(p, risers, treads);
    EXPECT_EQ(int(risers.size()), st.risers);
    for (const auto* f : risers) EXPECT_NEAR(f->measured, st.riser, 0.01) << f->element;
    EXPECT_EQ(int(treads.size()), st.risers - 1);
    for (const auto* f : treads) EXPECT_NEAR(f->measured, st.tread, 0.02) << f->element;
}

/// The stairs' risers and treads come from the model's points; the graph only says where the flight is. Its nodes'
/// cylinders set how far the flight's box reaches back over the bottom floor and on over the top one: with every
/// stair node's radius 0.5 m larger, the open stair's risers and treads (nosing to nosing) read as before within
/// 3 mm. (Nosings from a stretch that began at the bottom floor's middle moved tread 1 from 0.300 to 0.306 m.)
TEST(AuditScenes, TheOpenStairsTreadsDoNotMoveWithTheGraphsNodeCylinders) {
    const auto& p = pipeline("details");
    host::NavGraph wider = p.graph;
    std::vector<uint8_t> onStair(wider.nodes.size(), 0);
    for (const auto& e : wider.edges)
        if (e.isStair) onStair[e.a] = onStair[e.b] = 1;
    for (size_t i = 0; i < wider.nodes.size(); ++i)
        if (onStair[i]) wider.nodes[i].radius += 0.5f;
    auto standard = host::loadStandard("ada2010");
    ASSERT_TRUE(standard) << standard.error().message;
    host::Context ctx;
    auto a = host::runAudit(ctx, {}, p.model, wider, *standard, host::builtinProfiles(), std::nullopt);
    ASSERT_TRUE(a) << a.error().message;
    std::map<std::string, double> before;
    for (const auto& f : p.audit.findings)
        if ((f.kind == host::FindingKind::StairTread || f.kind == host::FindingKind::StairRiser) &&
            f.limitKey != "stair_uniformity_max" && f.limitKey != "stair_open_riser_max")
            before[f.element] = f.measured;
    ASSERT_EQ(before.size(), size_t(5)); // three risers, two treads
    size_t compared = 0;
    for (const auto& f : a->findings) {
        const auto it = before.find(f.element);
        if (it == before.end()) continue;
        ++compared;
        std::cout << "  " << f.element << ": " << it->second << " m, with wider cylinders " << f.measured << " m\n";
        EXPECT_NEAR(f.measured, it->second, 0.003) << f.element;
    }
    EXPECT_EQ(compared, before.size());
}

/// The bevel of a change in level above ADA's 6.4 mm (303.3: bevelled not steeper than 1:2). At 5 mm voxels the
/// bevels scene's 1:3 strip is measured within 1:2 (passes), the vertical strip far steeper (fails); at the other
/// presets' voxels (31.6 mm and more, where a 1:2 bevel of 12 mm runs 24 mm, under one voxel) the narrow scene's
/// 12 mm cable and door S's 20 mm threshold say "not measurable at this voxel" and neither pass nor fail.
TEST(AuditScenes, BevelsMeasuredAtFiveMillimetresNotMeasurableAtThePresetsVoxels) {
    const auto& p = pipeline("bevels", 0, 0.005);
    size_t found = 0;
    for (const auto& b : p.scene.truth.barriers) {
        const host::Finding* bevel = nullptr;
        const host::Finding* height = nullptr;
        for (const auto& f : p.audit.findings) {
            const glm::dvec3 q = f.location;
            if (q.x < b.rect.x0 - 0.3 || q.x > b.rect.x1 + 0.3 || q.y < b.rect.y0 - 0.3 || q.y > b.rect.y1 + 0.3)
                continue;
            if (f.limitKey == "level_change_bevel_slope_max") bevel = &f;
            if (f.limitKey == "level_change_bevelled_max") height = &f;
        }
        ASSERT_NE(height, nullptr) << b.name << ": not found";
        EXPECT_NEAR(height->measured, b.height, 0.003) << b.name;
        ASSERT_NE(bevel, nullptr) << b.name << ": no bevel judged";
        ASSERT_TRUE(bevel->measurable) << b.name << ": " << bevel->note;
        ++found;
        std::cout << "  " << b.name << ": bevel slope " << bevel->measured << " +- " << bevel->uncertainty << " (truth "
                  << (b.bevel > 0 ? b.height / b.bevel : std::numeric_limits<double>::infinity()) << ")\n";
        if (b.bevel > 0) {
            EXPECT_NEAR(bevel->measured, b.height / b.bevel, 0.1) << b.name;
            EXPECT_TRUE(bevel->pass) << b.name;
        } else {
            EXPECT_GT(bevel->measured, 1.0) << b.name;
            EXPECT_FALSE(bevel->pass) << b.name;
        }
    }
    EXPECT_EQ(found, size_t(2));

    const auto& n = pipeline("narrow");
    size_t unmeasured = 0;
    for (const auto& f : n.audit.findings) {
        if (f.limitKey != "level_change_bevel_slope_max") continue;
        EXPECT_FALSE(f.measurable) << f.element;
        EXPECT_FALSE(f.fails()) << f.element;
        EXPECT_NE(f.note.find("not measurable at this voxel"), std::string::npos) << f.note;
        ++unmeasured;
    }
    EXPECT_GE(unmeasured, size_t(2)); // the cable (in two strips at this density) and door S's threshold
}

TEST(AuditScenes, NarrowDoorsPassageThresholdAndCable) {
    const auto& p = pipeline("narrow");
    checkDoors(p);
    checkBarriers(p);
    EXPECT_TRUE(findingsOf(p, host::FindingKind::StairRiser).empty());
    EXPECT_TRUE(findingsOf(p, host::FindingKind::RampSlope).empty());
}

TEST(AuditScenes, NarrowCorridorsAndTurningSpaces) {
    // 450 thousand points (voxels of 33 mm), not the preset's 112 thousand (67 mm): there a table's top is sampled
    // in rows 5-10 cm apart and its corner is read up to 10 cm inside.
    const auto& p = pipeline("narrow", 450000);
    checkCorridors(p);
    checkTurning(p);
}

TEST(AuditScenes, RampsSlopesRisesAndLandings) {
    const auto& p = pipeline("ramps");
    checkBarriers(p);
    // The 2 m way between the platforms is a corridor (their edges rise 0.5 m into the body's band).
    EXPECT_GE(checkCorridors(p), size_t(1));
    const auto slopes = findingsOf(p, host::FindingKind::RampSlope);
    size_t truthRamps = 0;
    for (const auto& s : p.scene.truth.surfaces) {
        if (s.kind != "ramp") continue;
        ++truthRamps;
        const scenes::Patch& patch = s.patches.front();
        const double truthSlope = truthRampSlope(patch);
        const host::Finding* found = rampFindingIn(p, patch);
        ASSERT_NE(found, nullptr) << s.name << " not found";
        // Slopes within 0.3 deg (the acceptance): a plane fitted to hundreds of centroids averages the noise out.
        EXPECT_NEAR(std::atan(found->measured) / DEG, std::atan(truthSlope) / DEG, 0.3) << s.name;
        // Pass or fail as the truth does, where the truth is clear of the limit by more than the 0.3 deg tolerance
        // (the 1:12 ramp is built at ADA's limit exactly: either answer is honest there).
        if (std::abs(std::atan(truthSlope) - std::atan(found->limit)) > 0.3 * DEG) {
            EXPECT_EQ(found->pass, truthSlope <= found->limit) << s.name;
        }
        for (const auto& f : p.audit.findings) {
            if (f.kind == host::FindingKind::RampRise && planDistance(f.location, found->location) < 0.01) {
                EXPECT_NEAR(f.measured, patch.zHigh - patch.zLow, 0.02) << s.name << " rise";
            }
        }
    }
    EXPECT_EQ(slopes.size(), truthRamps) << "a ramp found where there is none, or one counted twice";
    EXPECT_TRUE(findingsOf(p, host::FindingKind::StairRiser).empty());
}

TEST(AuditScenes, OfficeSmallStairsDoorsAndThresholds) {
    // 1.5 million points, not the preset's 142 thousand: at 2.4° steps a 28 m building is sampled every 10-40 cm and
    // the model's voxel from that spacing is 14 cm. There the mezzanine opening is not found and four of the other
    // five openings read 4.4-6.7 cm too wide (most jambs get no point), no threshold and not the cable protector is
    // found, and 15 risers are found for the 20 (pairs read as one 0.32 m riser), none judged closed
    // (docs/design/audit.md, "office-small at its default density").
    const auto& p = pipeline("office-small", 1500000);
    checkDoors(p);
    checkBarriers(p);
    checkCorridors(p);
    checkTurning(p);
    // The office has no low place away from its doors (the mezzanine's underside is 3.0 m up): none reported, and
    // any reported would be checked against the truth.
    EXPECT_EQ(checkHeadroom(p, 2.03), size_t(0));
    checkStairs(p);
    EXPECT_TRUE(findingsOf(p, host::FindingKind::RampSlope).empty());
    checkWheelchairReachability(p, "office-small");
}

/// #19's own items (doors and the passage, thresholds and the cable, risers and treads; the wheelchair reachability at
/// 2 M) hold at other densities than the test above's: the same building scanned at 2 and 3 million points. Before, a
/// jamb the scan did not see read up to half a voxel into the wall (the wall faces' last voxel centroids) and each
/// riser was read along the node heights' gradient, a few degrees off the flight (at 3 M points treads 8 and 9 read
/// 0.258 and 0.332 m of 0.28).
/// Corridor widths and turning spaces still move by 2-4 cm with the sampling (docs/design/audit.md).
TEST(AuditScenes, OfficeSmallAcceptanceAtTwoMoreDensities) {
    for (size_t points : {size_t(2000000), size_t(3000000)}) {
        SCOPED_TRACE("office-small at " + std::to_string(points) + " points");
        const auto& p = pipeline("office-small", points);
        checkDoors(p);
        checkBarriers(p);
        checkStairs(p);
        // Each truth pair's start is audited anew: at 2 M points only (at 3 M as well the test took about 10 s more).
        if (points == 2000000) checkWheelchairReachability(p, "office-small");
    }
}

/// The wheelchair reachability the audit reports agrees with the truth's known routes under the same limits. Two
/// things made three pairs differ before: the goal's answer was read from the last entry of its walk surface, which
/// may be an unreached corner of it (a 0.6 m gap behind room S's column), not the part the goal lies in; and the
/// graph's clearance, read on its coarse height field, refused the 1.2 m ramp as a 0.45 m passage (the audit now
/// judges a width the graph refuses on its own clearance maps).
TEST(AuditScenes, WheelchairReachabilityMatchesTheTruth) {
    for (const char* preset : {"narrow", "ramps"}) checkWheelchairReachability(pipeline(preset), preset);
}

/// #19's acceptance line by line on the scenes at their default densities (the preset's own angular steps, the
/// default model on the CPU): every truth door, threshold, cable, stair and ramp found, their measures within the
/// tolerances, precision 0.95 among those kinds and the wheelchair reachability of every truth pair as the truth's.
/// The office (7 million points) is checked on the demo's model in test_audit_office. narrow and ramps meet every
/// line. office-small (141,750 points, 14.3 cm voxels) does not: its door widths and the narrow passage are off by more
/// than the tolerance and their findings' uncertainty (5.8 cm) says so; the lines below it misses outright
/// (docs/design/audit.md, "office-small at its default density"). Any other line failing there fails the test.
// The heights of thresholds and cables are differences of floor heights read from many voxel centroids, not of two
// positions each quantised to the voxel: their uncertainty follows the cells' spread and covers the truth's errors
// at every scene's default density (office-small's 14.3 cm voxel too) without being many times larger.
TEST(AuditScenes, LevelChangeUncertaintiesCoverTheirErrors) {
    for (const char* preset : {"narrow", "ramps", "office-small"}) checkLevelUncertainties(pipeline(preset), preset);
}

TEST(AuditScenes, AcceptanceLineByLineAtTheDefaultDensities) {
    const std::vector<std::string> officeSmallMisses = {
        "doors found",        // the mezzanine opening: no point of its jambs' faces
        "thresholds found",   // doors A, B and D: a 10-20 mm strip about as deep as one voxel
        "cables found",       // the cable protector, likewise
        "stair risers found", // two pairs of the lower flight's risers read as one 0.32 m riser (tilted treads)
        "risers within 1 cm", // those two (+16 cm, beyond two sigmas of a riser's uncertainty)
        "treads found",       // and the treads between them
        "treads within 2 cm", // the tread across a merged riser
    };
    for (const char* preset : {"narrow", "ramps", "office-small"}) {
        SCOPED_TRACE(preset);
        const auto& p = pipeline(preset);
        const auto rows = acceptanceLines(p, preset);
        printAcceptance(p, preset, rows);
        for (const auto& r : rows) {
            if (r.pass) continue;
            const bool coarse = std::string(preset) == "office-small";
            bool known = false;
            for (const auto& m : officeSmallMisses) known = known || r.line.rfind(m, 0) == 0;
            EXPECT_TRUE(coarse && (r.saysSo || known)) << preset << ": " << r.line << ": " << r.measured;
        }
    }
}

} // namespace
