// `walkscan demo` as a user runs it, on the small office: the report, its pictures, metrics.json and the BVH.
// The demo runs once (a CTest fixture, cli.demo_small); these tests read what it wrote.
#include "gait/export.h"
#include "io/bvh_reader.h"
#include "report/image.h"

#include "test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <utility>

namespace fs = std::filesystem;

namespace {
const fs::path DIR = WALKSCAN_DEMO_DIR;

std::string slurp(const fs::path& p) {
    std::ifstream f(p);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}
} // namespace

TEST(DemoReport, EveryReferencedImageIsAValidNonBlankPng) {
    ASSERT_TRUE(fs::exists(DIR / "report.html")) << "run cli.demo_small first";
    const std::string html = slurp(DIR / "report.html");
    std::regex img(R"re(<img src="([^"]+)")re");
    size_t count = 0;
    for (auto it = std::sregex_iterator(html.begin(), html.end(), img); it != std::sregex_iterator(); ++it) {
        const fs::path p = DIR / (*it)[1].str();
        auto png = host::readPng(p);
        ASSERT_TRUE(png.ok()) << png.error().message;
        EXPECT_GT(host::countDistinctColours(*png), 20u) << p << " looks blank";
        ++count;
    }
    // The top view, four DHM views and six joint-angle plots.
    EXPECT_GE(count, 11u);
    for (const char* section :
         {"Stage timings", "Top view", "The digital human", "Joint angles", "Metrics", "Barriers"})
        EXPECT_NE(html.find(section), std::string::npos) << section;
    EXPECT_EQ(html.find("http://"), std::string::npos) << "self-contained: nothing fetched from the network";
    EXPECT_EQ(html.find("https://"), std::string::npos);
}

// The accessibility audit of the office beside the report and in it: its doors and its stairs measured.
TEST(DemoReport, TheAuditIsBesideTheReportAndInIt) {
    ASSERT_TRUE(fs::exists(DIR / "audit.json")) << "audit.json missing";
    const nlohmann::json j = nlohmann::json::parse(slurp(DIR / "audit.json"));
    std::map<std::string, int> kinds;
    for (const auto& f : j["findings"]) kinds[f["kind"].get<std::string>()]++;
    EXPECT_GE(kinds["door_width"], 5) << "the office has doors A-D, a passage and the mezzanine opening";
    EXPECT_GE(kinds["stair_riser"], 20) << "20 risers (and their uniformity)";
    for (const char* f : {"audit.csv", "audit.html", "audit.bcfzip", "images/audit_plan.png"})
        EXPECT_TRUE(fs::exists(DIR / f)) << f;
    EXPECT_NE(slurp(DIR / "report.html").find("Accessibility audit"), std::string::npos);
}

// The demo's stair walk reports its sagittal peaks for the flight it climbs and descends (metrics.json `stair_peaks`),
// and the report shows them against Camargo et al. (2021)'s healthy adults.
TEST(DemoReport, TheStairWalksPeaksAreInTheirMetricsAndTheReport) {
    for (const auto& [folder, key] : {std::pair{"stairs-up", "ascent"}, std::pair{"stairs-down", "descent"}}) {
        std::ifstream f(DIR / folder / "metrics.json");
        ASSERT_TRUE(f) << folder << "/metrics.json missing";
        const auto j = nlohmann::json::parse(f);
        ASSERT_TRUE(j.contains("stair_peaks")) << folder;
        const auto& p = j["stair_peaks"][key];
        ASSERT_TRUE(p.is_object()) << folder << ": " << j["stair_peaks"].dump();
        EXPECT_GE(p["steps"].get<int>(), 1) << folder;
        EXPECT_GT(p["knee_flexion_max_deg"].get<double>(), 45.0) << folder << ": a flight bends the knee";
    }
    const std::string html = slurp(DIR / "report.html");
    EXPECT_NE(html.find("Stair kinematics against healthy adults"), std::string::npos);
    EXPECT_NE(html.find("<td class=l>ascent</td>"), std::string::npos);
    EXPECT_NE(html.find("<td class=l>descent</td>"), std::string::npos);
}

TEST(DemoReport, MetricsHaveTheDocumentedFields) {
    std::ifstream f(DIR / "metrics.json");
    ASSERT_TRUE(f) << "metrics.json missing";
    auto j = nlohmann::json::parse(f);
    for (const char* key :
         {"steps", "frames", "path_length_m", "duration_s", "step_lengths_m", "cadence_steps_per_min", "speed_m_per_s",
          "joint_differences_to_clip", "foot_slip_mm", "penetration_mm", "per_step", "step_compute_s"})
        EXPECT_TRUE(j.contains(key)) << key;
    EXPECT_GT(j["steps"].get<int>(), 4);
    // The method's 100 frames per step (φ += 0.01), plus the first frame.
    EXPECT_EQ(j["frames"].get<int>(), 100 * j["steps"].get<int>() + 1);
    EXPECT_EQ(j["step_lengths_m"].size(), j["steps"].get<size_t>());
    EXPECT_EQ(j["per_step"].size(), j["steps"].get<size_t>());
    EXPECT_TRUE(j["joint_differences_to_clip"].contains("knee_l_flexion"));
}

TEST(DemoReport, TheWalkThroughTheOfficeKeepsItsFeetAndDoesNotCrossItsLegs) {
    std::ifstream f(DIR / "metrics.json");
    ASSERT_TRUE(f) << "metrics.json missing";
    auto j = nlohmann::json::parse(f);
    ASSERT_TRUE(j["reached_goal"].get<bool>());
    // The issue's acceptance values on the scanned office (noisy walk points, two corridor corners): a sole point in
    // contact (within 1 mm of the walk points) drifts by at most 1 mm, no sole point sinks more than 5 mm below them
    // (toe-off on the trailing foot was the deepest: 9.4 mm before its height was held), the stance foot floats at
    // most 5 mm.
    EXPECT_LE(j["foot_slip_mm"].get<double>(), 1.0);
    EXPECT_LE(j["penetration_mm"].get<double>(), 5.0);
    EXPECT_LE(j["float_mm"].get<double>(), 5.0);
    // Through the corners the left ankle stays left of the right one in the walking frame (≤ 0 is a leg crossing).
    EXPECT_GT(j["min_foot_separation_m"].get<double>(), 0.0);
    // The heading turns smoothly: at most WalkConfig::maxTurnPerStep (0.6 rad) spread over a step's 100 frames
    // (0.34° a frame), with margin.
    EXPECT_LE(j["max_yaw_rate_deg_per_frame"].get<double>(), 0.5);
}

TEST(DemoReport, TheBvhParsesWithWalkscansOwnReader) {
    auto clip = host::readBvh(DIR / "motion.bvh");
    ASSERT_TRUE(clip.ok()) << clip.error().message;
    EXPECT_GT(clip->frameCount, 100u);
    for (const char* file : {"joint_angles.csv", "footprints.csv", "trajectory.csv", "model/model.json",
                             "model/points.ply", "model/grid.vdb", "model/graph.json"})
        EXPECT_TRUE(fs::exists(DIR / file)) << file;
}
