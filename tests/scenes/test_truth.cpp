// The presets' truth: the features the issue lists are present with the right numbers, and the queries agree with
// the geometry they describe.
#include "scenes/scenes.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <cmath>

namespace {

scenes::BuiltScene preset(const std::string& name) {
    host::Context ctx;
    auto s = scenes::loadPreset(ctx, name);
    EXPECT_TRUE(s.ok()) << s.error().message;
    return std::move(s.value());
}

} // namespace

TEST(Truth, OfficeHasFourRoomsWithThresholdedDoorsAStaircaseAndAMezzanine) {
    const auto s = preset("office");
    const auto& t = s.truth;
    int rooms = 0;
    for (const auto& surf : t.surfaces) rooms += surf.kind == "room";
    EXPECT_EQ(rooms, 4);
    int thresholds = 0;
    for (const auto& d : t.doors)
        if (d.kind == "door") {
            EXPECT_GE(d.threshold, 0.01);
            EXPECT_LE(d.threshold, 0.03);
            ++thresholds;
        }
    EXPECT_EQ(thresholds, 4);
    ASSERT_EQ(t.stairs.size(), 1u);
    const auto& st = t.stairs[0];
    EXPECT_GE(st.riser, 0.15);
    EXPECT_LE(st.riser, 0.18);
    EXPECT_GE(st.tread, 0.27);
    EXPECT_LE(st.tread, 0.30);
    EXPECT_EQ(st.landingIds.size(), 1u);
    EXPECT_NEAR(st.topZ, t.storeys[1].floorZ, 1e-9) << "the stairs reach the mezzanine";
    // The mezzanine lies over room D: two walk surfaces at one plan position, 3.2 m apart.
    EXPECT_EQ(t.surfaceAt({20, 8, 0})->name, "room D");
    EXPECT_EQ(t.surfaceAt({20, 8, 3.2})->name, "mezzanine");
    // The narrow passage, the cable and the interior window.
    const auto narrow = t.narrowPassages(0.8);
    ASSERT_EQ(narrow.size(), 1u);
    EXPECT_NEAR(narrow[0].width, 0.70, 1e-9);
    bool cable = false;
    for (const auto& b : t.barriers) cable |= b.kind == "cable" && b.height > 0.005 && b.height < 0.03;
    EXPECT_TRUE(cable);
    bool window = false;
    for (const auto& d : t.doors) window |= d.kind == "window";
    EXPECT_TRUE(window);
}

TEST(Truth, RampsPresetHasA1to12RampAndOneSteeperThan1to8) {
    const auto s = preset("ramps");
    std::vector<double> grades;
    for (const auto& surf : s.truth.surfaces)
        if (surf.kind == "ramp") {
            const auto& p = surf.patches.at(0);
            const double run = (p.dir == scenes::Dir::PosX || p.dir == scenes::Dir::NegX) ? p.rect.x1 - p.rect.x0
                                                                                          : p.rect.y1 - p.rect.y0;
            grades.push_back((p.zHigh - p.zLow) / run);
        }
    ASSERT_EQ(grades.size(), 2u);
    std::sort(grades.begin(), grades.end());
    EXPECT_NEAR(grades[0], 1.0 / 12, 1e-9);
    EXPECT_GT(grades[1], 1.0 / 8);
}

TEST(Truth, QueriesAgreeWithTheLayout) {
    const auto s = preset("office-small");
    const auto& t = s.truth;
    // Corridor centre line between W1 (face at y 5.075) and W3 (face at 6.925).
    EXPECT_NEAR(t.distanceToNearestWall({3.5, 6.0, 1.0}), 0.925, 1e-9);
    // In a doorway the wall is open at walking height.
    EXPECT_GT(t.distanceToNearestWall({3.0, 5.0, 1.0}), 0.4);
    // At the top of the lintel it is not.
    EXPECT_NEAR(t.distanceToNearestWall({3.0, 5.0, 2.5}), 0.0, 1e-9);
    // A table is an obstacle for the body but not for a wall query.
    EXPECT_NEAR(t.distanceToNearestObstacle({1.8, 1.0, 0.0}), 0.0, 1e-9);
    EXPECT_GT(t.distanceToNearestWall({1.8, 1.0, 0.0}), 0.5);
    ASSERT_NE(t.surfaceAt({4, 2, 0}), nullptr);
    EXPECT_EQ(t.surfaceAt({4, 2, 0})->name, "room A");
    const auto* tread = t.surfaceAt({20.1, 13, 0.16});
    ASSERT_NE(tread, nullptr);
    EXPECT_EQ(tread->kind, "stair_tread");
    EXPECT_EQ(t.surfaceAt({4, 2, 0.5}), nullptr) << "half a metre above a floor is on no surface";
    EXPECT_TRUE(t.isFreeAt({4, 2, 0}));
    EXPECT_FALSE(t.isFreeAt({1.8, 1.0, 0})) << "under desk A";
    EXPECT_FALSE(t.isFreeAt({6.3, 0.5, 0})) << "in cabinet A";
    EXPECT_FALSE(t.isFreeAt({2.5, 9.0, 0})) << "in column C1";
    EXPECT_TRUE(t.isFreeAt({20.1, 13, 0.16})) << "on the first tread";
    const auto* wall = t.segmentHitsSolid({3.5, 3.0, 1.5}, {3.5, 6.0, 1.5});
    ASSERT_NE(wall, nullptr) << "room A to corridor through W1 away from the door";
    EXPECT_EQ(t.segmentHitsSolid({3.0, 3.0, 1.0}, {3.0, 6.0, 1.0}), nullptr) << "through door A";
}

TEST(Truth, PairsKnowWhoCanReachWhat) {
    const scenes::AbilityLimits walker{};
    const scenes::AbilityLimits wheelchair{0.02, 0.8, false, 4.8};
    auto find = [](const scenes::SceneTruth& t, const std::string& name) {
        for (const auto& p : t.pairs)
            if (p.name == name) return p;
        ADD_FAILURE() << "no pair " << name;
        return scenes::PairSpec{};
    };
    const auto office = preset("office");
    for (const auto& p : office.truth.pairs) {
        EXPECT_EQ(scenes::reachableFor(p, walker).reachable, p.reachable) << p.name;
        // Starts and goals lie on walk surfaces.
        EXPECT_NE(office.truth.surfaceAt(p.start), nullptr) << p.name;
        EXPECT_NE(office.truth.surfaceAt(p.goal), nullptr) << p.name;
    }
    auto r = scenes::reachableFor(find(office.truth, "corridor to mezzanine"), wheelchair);
    EXPECT_FALSE(r.reachable);
    EXPECT_NE(r.reason.find("needs stairs"), std::string::npos) << r.reason;
    EXPECT_TRUE(scenes::reachableFor(find(office.truth, "room A to room B"), wheelchair).reachable)
        << "around by the corridor";
    EXPECT_FALSE(scenes::reachableFor(find(office.truth, "corridor to closed store"), walker).reachable);

    const auto narrow = preset("narrow");
    r = scenes::reachableFor(find(narrow.truth, "room L to room R"), wheelchair);
    EXPECT_FALSE(r.reachable);
    EXPECT_NE(r.reason.find("passage 0.70 m narrower than 0.80 m"), std::string::npos) << r.reason;

    const auto ramps = preset("ramps");
    EXPECT_TRUE(scenes::reachableFor(find(ramps.truth, "hall east to the 1:12 platform"), wheelchair).reachable);
    r = scenes::reachableFor(find(ramps.truth, "hall to platform by the 1:6 ramp"), wheelchair);
    EXPECT_FALSE(r.reachable);
    EXPECT_NE(r.reason.find("slope"), std::string::npos);
}

TEST(Truth, SidecarRoundTrips) {
    const auto s = preset("office-small");
    const auto dir = testsupport::scratchDir("truth-roundtrip");
    const auto path = dir / "scan.truth.json";
    ASSERT_TRUE(scenes::writeTruthFile(path, s.truth).ok());
    auto back = scenes::readTruthFile(path);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->surfaces.size(), s.truth.surfaces.size());
    EXPECT_EQ(back->pairs.size(), s.truth.pairs.size());
    EXPECT_EQ(back->solids.size(), s.truth.solids.size());
    EXPECT_DOUBLE_EQ(back->distanceToNearestWall({3.5, 6.0, 1.0}), s.truth.distanceToNearestWall({3.5, 6.0, 1.0}));
    EXPECT_EQ(back->surfaceAt({20, 8, 3.2})->id, s.truth.surfaceAt({20, 8, 3.2})->id);
    EXPECT_EQ(scenes::truthPathFor("out/scan.ply"), std::filesystem::path("out/scan.truth.json"));
}
