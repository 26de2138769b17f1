// The office's scanner stations see every tread of every flight, the landing between the flights and the level they
// lead up to the way a surveyor sets up for a stair: each cell of a tread or landing gets returns from some station at
// a density the model can fit, not a grazing ring every two metres or nothing at all (a station's blind cone under the
// tripod, a landing's nosing in the way). Tested from the geometry (the stations, the scanner's angular steps,
// elevation band and range, rays against the scene's triangles), without a scan.
#include "scenes/scenes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace {

constexpr double kCell = 0.05;       ///< treads are rasterised in cells of this size (m)
constexpr double kWallMargin = 0.10; ///< cells whose centre is nearer a wall than this are left out (m)

/// Expected returns per m² on a level surface at p from a station at o; 0 where the station cannot see p: not above
/// p, outside the scanner's elevation band or range, or something in the way. An az × el grid of steps at range r
/// meets a level surface h below the scanner and r_h away in plan in cells of r_h·Δaz across by r²·Δel / h along
/// the ray's plan direction, so the density is h / (r² · r_h · Δaz · Δel).
double levelDensity(const scenes::RayQuery& rq, const scenes::ScannerSpec& sc, glm::dvec3 o, glm::dvec3 p) {
    const double h = o.z - p.z;
    const double rh = std::hypot(p.x - o.x, p.y - o.y);
    const double r = std::hypot(rh, h);
    if (h <= 0 || rh <= 0) return 0;
    const double el = std::atan2(-h, rh) * 180.0 / M_PI;
    if (el < sc.elMinDeg || el > sc.elMaxDeg || r < sc.minRange || r > sc.maxRange) return 0;
    // Aim 1 mm above the surface: the ray stays above the surface's plane all the way, so a hit short of the target
    // is something in the way.
    const glm::dvec3 target = p + glm::dvec3(0, 0, 0.001);
    const double d = glm::length(target - o);
    if (rq.cast(o, (target - o) / d, d - 0.005)) return 0;
    const double deg = M_PI / 180.0;
    return h / (r * r * rh * (sc.azStepDeg * deg) * (sc.elStepDeg * deg));
}

struct Gap {
    std::string tread;
    int cells = 0;
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9, fewest = 1e9;
};

/// The cells of every flight's treads and landings, and of the landing the stair leads up to, that get less than
/// `minDensity` returns per m² from all stations together.
/// Left out: cells nearer a wall than kWallMargin, and the strip at a tread's back that the next riser hides from
/// every station above the flight. A station looks down at most −elMinDeg, so the riser's top edge shades at least
/// riser / tan(−elMinDeg) of the tread behind it (0.092 m for 0.16 m and −60°); only a station at the flight's foot
/// sees into it, at a grazing angle. A tread's or a landing's middle in a blind cone is what this is after.
std::vector<Gap> coverageGaps(const scenes::BuiltScene& s, double minDensity, int* checked) {
    auto rq = scenes::RayQuery::create(s.mesh);
    EXPECT_TRUE(rq.ok()) << rq.error().message;
    if (!rq.ok()) return {};
    std::vector<Gap> gaps;
    for (const auto& st : s.truth.stairs) {
        // The way up in plan, from the first tread to the second.
        glm::dvec2 up{0};
        if (st.treadIds.size() >= 2) {
            const auto* a = s.truth.surface(st.treadIds[0]);
            const auto* b = s.truth.surface(st.treadIds[1]);
            if (a && b && !a->patches.empty() && !b->patches.empty()) {
                const auto &ra = a->patches[0].rect, &rb = b->patches[0].rect;
                const glm::dvec2 d{(rb.x0 + rb.x1) - (ra.x0 + ra.x1), (rb.y0 + rb.y1) - (ra.y0 + ra.y1)};
                up = std::abs(d.x) > std::abs(d.y) ? glm::dvec2(d.x > 0 ? 1 : -1, 0) : glm::dvec2(0, d.y > 0 ? 1 : -1);
            }
        }
        const double riserShade = st.riser / std::tan(-s.scanner.elMinDeg * M_PI / 180.0);
        // The treads and the landing between the flights, each with a riser at its back, then the level the
        // flights lead up to (the office's upper landing, a walk surface of kind landing that no stair owns): its
        // back is a wall, the riser at its front edge (the head riser) shades nothing on it.
        std::vector<std::pair<int, double>> checks;
        for (int id : st.treadIds) checks.emplace_back(id, riserShade);
        for (int id : st.landingIds) checks.emplace_back(id, riserShade);
        for (const auto& surf : s.truth.surfaces)
            if (surf.kind == "landing" && surf.walkable && std::abs(surf.zMin - st.topZ) < 1e-6 &&
                std::find(st.landingIds.begin(), st.landingIds.end(), surf.id) == st.landingIds.end())
                checks.emplace_back(surf.id, 0.0);
        for (const auto& [id, shade] : checks) {
            const auto* surf = s.truth.surface(id);
            EXPECT_NE(surf, nullptr) << "surface " << id;
            if (!surf) continue;
            Gap gap;
            gap.tread = surf->name;
            for (const auto& patch : surf->patches) {
                const auto& rc = patch.rect;
                const int nx = int(std::floor((rc.x1 - rc.x0) / kCell)), ny = int(std::floor((rc.y1 - rc.y0) / kCell));
                const double ox = rc.x0 + 0.5 * (rc.x1 - rc.x0 - nx * kCell);
                const double oy = rc.y0 + 0.5 * (rc.y1 - rc.y0 - ny * kCell);
                for (int i = 0; i < nx; ++i)
                    for (int j = 0; j < ny; ++j) {
                        const glm::dvec2 c{ox + (i + 0.5) * kCell, oy + (j + 0.5) * kCell};
                        const double toBack = up.x > 0   ? rc.x1 - c.x
                                              : up.x < 0 ? c.x - rc.x0
                                              : up.y > 0 ? rc.y1 - c.y
                                                         : c.y - rc.y0;
                        const glm::dvec3 p{c, patch.heightAt(c)};
                        if (toBack < shade || s.truth.distanceToNearestWall(p + glm::dvec3(0, 0, 0.1)) < kWallMargin)
                            continue;
                        ++*checked;
                        double density = 0;
                        for (const auto& station : s.stations)
                            density += levelDensity(rq.value(), s.scanner, station.position, p);
                        if (density >= minDensity) continue;
                        ++gap.cells;
                        gap.x0 = std::min(gap.x0, c.x), gap.x1 = std::max(gap.x1, c.x);
                        gap.y0 = std::min(gap.y0, c.y), gap.y1 = std::max(gap.y1, c.y);
                        gap.fewest = std::min(gap.fewest, density);
                    }
            }
            if (gap.cells) gaps.push_back(gap);
        }
    }
    return gaps;
}

std::string describe(const std::vector<Gap>& gaps) {
    std::ostringstream os;
    for (const auto& g : gaps)
        os << "\n  " << g.tread << ": " << g.cells << " cells in x " << g.x0 << "–" << g.x1 << ", y " << g.y0 << "–"
           << g.y1 << " (fewest " << g.fewest << " /m²)";
    return os.str();
}

/// The office's stations as they stand, or as they stood before: the first fifteen (S15 0.76 m from the top riser, no
/// S16 or S17), or the sixteen that saw every tread (S16 1.0 m over the landing at (23.2, 12.96), S15 moved back, no
/// S17).
enum class Layout { Now, Fifteen, Sixteen };
scenes::BuiltScene office(Layout layout = Layout::Now) {
    host::Context ctx;
    auto d = scenes::presetDescription("office");
    EXPECT_TRUE(d.ok());
    auto& stations = d.value().stations;
    if (layout == Layout::Fifteen) {
        stations.resize(15);
        stations.back().position = {27.0, 13.0, 4.7};
    } else if (layout == Layout::Sixteen) {
        stations.resize(16);
        stations.back().position = {23.2, 12.96, 2.6};
    }
    auto s = scenes::buildScene(ctx, d.value());
    EXPECT_TRUE(s.ok()) << s.error().message;
    return std::move(s.value());
}

// One expected return per 5 cm cell (400 /m²): chosen, not derived from the model. On the 7 M office's first flight
// the treads' sides got 1,800–6,600 returns /m² and the landing's middle, seen from the upper landing alone at about
// 760 /m², still made walk voxels; the flight's top tread, in one station's cone and seen by the others past a
// nosing or at a grazing angle, got 147 /m² in its middle and no walk voxels.
constexpr double kMinDensity = 1.0 / (kCell * kCell);

TEST(StationCoverage, OfficeStationsSeeEveryTreadAndLanding) {
    const auto s = office();
    int checked = 0;
    const auto gaps = coverageGaps(s, kMinDensity, &checked);
    EXPECT_GT(checked, 2500); // 18 treads, 3 cells deep outside the riser's shade, 31 across; two landings
    EXPECT_TRUE(gaps.empty()) << "cells seen at less than " << kMinDensity << " returns /m²:" << describe(gaps);
}

// The check finds what the stairs' stations left unseen before they were placed for it: S12 1.5 m over the landing
// puts the first flight's top tread into its cone (r 0.96 m), S15 0.76 m from the top riser put the second flight's
// top tread into its own, and S8 1.5 m up at the flight's foot and S12 see both at a grazing angle.
TEST(StationCoverage, StationsOverTheTopTreadsLeaveThemUnseen) {
    const auto s = office(Layout::Fifteen);
    int checked = 0;
    const auto gaps = coverageGaps(s, kMinDensity, &checked);
    std::printf("fifteen stations, cells under %.0f /m²:%s\n", kMinDensity, describe(gaps).c_str());
    bool first = false, second = false;
    for (const auto& g : gaps) {
        first |= g.tread == "main stairs tread 9" && g.y0 < 12.7 && g.y1 > 13.2;
        second |= g.tread == "main stairs tread 19" && g.y0 < 12.8 && g.y1 > 13.2;
    }
    EXPECT_TRUE(first) << "the first flight's top tread unseen in its middle:" << describe(gaps);
    EXPECT_TRUE(second) << "the second flight's top tread unseen in its middle:" << describe(gaps);
}

/// Whether `gaps` holds the landing between the flights unseen at its back (x over 23.5, across the walks' band),
/// short of the strip the second flight's first riser shades.
bool landingBackUnseen(const std::vector<Gap>& gaps) {
    for (const auto& g : gaps)
        if (g.tread == "main stairs landing 10" && g.x1 > 23.5 && g.y0 < 12.9 && g.y1 > 13.1) return true;
    return false;
}

// With S15 moved back (1.7 m over the upper landing) and no station that sees the landing from off it, the landing
// inside S15's cone (r 0.98 m) is seen by the mezzanine's stations alone, 9-10 m away at a grazing angle past the
// opening: on the 7 M scan 0-2 of the 8 cells of 5 cm in each row held a walk point between x 26.35 and 26.75, and
// the held stance foot of the first stair step down stood its forefoot there.
TEST(StationCoverage, AStationOnTheUpperLandingLeavesItsConeUnseen) {
    const auto s = office(Layout::Sixteen);
    int checked = 0;
    const auto gaps = coverageGaps(s, kMinDensity, &checked);
    std::printf("sixteen stations, cells under %.0f /m²:%s\n", kMinDensity, describe(gaps).c_str());
    bool landing = false;
    for (const auto& g : gaps) landing |= g.tread == "upper landing" && g.x0 < 26.5 && g.y1 > 13.3;
    EXPECT_TRUE(landing) << "the upper landing unseen in S15's cone:" << describe(gaps);
}

// The landing between the flights at its back, 10-18 cm short of the second flight's first riser: inside the cones
// of the stations over the landing (S12 1.5 m up, r 0.87 m; S16 1.0 m up at x 23.2, r 0.58 m), and shaded by that
// riser from S15 on the upper landing (0.16 m x 3.7 m / 3.3 m = 18 cm). On the 7 M scans with either layout 2 walk
// voxels lay in x 23.54-23.64 across y 12.56-13.36; with S16 lower and further back (2.2 m, x 22.9), which sees it
// from 0.6 m, 75.
TEST(StationCoverage, TheLandingsOwnStationsLeaveItsBackUnseen) {
    for (const auto layout : {Layout::Fifteen, Layout::Sixteen}) {
        const auto s = office(layout);
        int checked = 0;
        const auto gaps = coverageGaps(s, kMinDensity, &checked);
        EXPECT_TRUE(landingBackUnseen(gaps)) << (layout == Layout::Fifteen ? "fifteen" : "sixteen")
                                             << " stations: the landing's back unseen:" << describe(gaps);
    }
}

} // namespace
