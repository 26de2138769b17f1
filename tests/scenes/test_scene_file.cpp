// Scene JSON files: a preset written out reads back to the same scan; bad files give errors that name the file
// and the field.
#include "scenes/scenes.h"

#include "io/ply_writer.h"
#include "test_data.h"

#include <gtest/gtest.h>

#include <fstream>

namespace {

std::filesystem::path writeFile(const std::string& name, const std::string& text) {
    static const auto dir = testsupport::scratchDir("scene-files");
    const auto p = dir / name;
    std::ofstream(p) << text;
    return p;
}

host::Error loadError(const std::filesystem::path& p) {
    host::Context ctx;
    auto r = scenes::loadScene(ctx, p.string());
    EXPECT_FALSE(r.ok());
    if (r.ok()) return host::Error::runtime("loaded");
    EXPECT_EQ(r.error().code, host::ErrorCode::BadInput) << r.error().message;
    return r.error();
}

bool has(const host::Error& e, const std::string& s) {
    return e.message.find(s) != std::string::npos;
}

} // namespace

TEST(SceneFile, PresetWrittenAsJsonScansToTheSameBytes) {
    host::Context ctx;
    for (const char* name : {"narrow", "ramps", "office-small"}) {
        auto d = scenes::presetDescription(name);
        ASSERT_TRUE(d.ok());
        const auto path = writeFile(std::string(name) + ".json", scenes::sceneToJson(*d));
        auto fromFile = scenes::loadScene(ctx, path.string());
        ASSERT_TRUE(fromFile.ok()) << fromFile.error().message;
        auto fromPreset = scenes::loadPreset(ctx, name);
        ASSERT_TRUE(fromPreset.ok());
        EXPECT_EQ(fromFile->mesh.triangleCount(), fromPreset->mesh.triangleCount());
        scenes::ScanConfig cfg;
        cfg.targetPoints = 20000;
        auto a = scenes::scanScene(ctx, cfg, *fromFile), b = scenes::scanScene(ctx, cfg, *fromPreset);
        ASSERT_TRUE(a.ok() && b.ok());
        EXPECT_EQ(host::encodePly(a->cloud).value(), host::encodePly(b->cloud).value()) << name;
    }
}

TEST(SceneFile, MissingFileNamesIt) {
    const auto e = loadError("/nonexistent/building.json");
    EXPECT_TRUE(has(e, "/nonexistent/building.json")) << e.message;
}

TEST(SceneFile, MalformedJsonNamesFileAndPosition) {
    const auto p = writeFile("broken.json", "{\"name\": \"x\", \"storeys\": [ {\"floor_z\": 0, }\n");
    const auto e = loadError(p);
    EXPECT_TRUE(has(e, p.string()) && has(e, "not valid JSON") && has(e, "line")) << e.message;
}

TEST(SceneFile, NumberTooLargeForADoubleIsAnErrorNotATermination) {
    // Found by fuzz_scene_json: nlohmann throws out_of_range (406), not parse_error, for 1e400.
    const auto p = writeFile("huge.json", "{\"name\": \"x\", \"storeys\": [ {\"floor_z\": 1e400} ]}\n");
    const auto e = loadError(p);
    EXPECT_TRUE(has(e, p.string()) && has(e, "not valid JSON") && has(e, "overflow")) << e.message;
}

TEST(SceneFile, WrongTypeUnknownFieldAndMissingFieldNameTheField) {
    auto d = scenes::presetDescription("narrow").value();
    std::string text = scenes::sceneToJson(d);
    auto bad = [&](const std::string& from, const std::string& to) {
        std::string t = text;
        const auto at = t.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        return t.replace(at, from.size(), to);
    };
    auto e = loadError(writeFile("type.json", bad("\"thickness\": 0.3", "\"thickness\": \"thick\"")));
    EXPECT_TRUE(has(e, "walls[0].thickness") && has(e, "expected a number")) << e.message;
    e = loadError(writeFile("typo.json", bad("\"thickness\": 0.3", "\"thicknes\": 0.3")));
    EXPECT_TRUE(has(e, "unknown field 'thicknes'")) << e.message;
    e = loadError(writeFile("missing.json", bad("\"height\": 2.8,", "")));
    EXPECT_TRUE(has(e, "storeys[0]") && has(e, "missing field 'height'")) << e.message;
    e = loadError(writeFile("stations.json", bad("\"stations\": [", "\"stations\": [], \"x_stations\": [")));
    EXPECT_TRUE(has(e, "unknown field 'x_stations'")) << e.message;
}

TEST(SceneFile, StationInsideAWallIsAnError) {
    auto d = scenes::presetDescription("narrow").value();
    d.stations[1].position = {5.0, 1.0, 1.5}; // inside wall W1 (x = 5 ± 0.075)
    const auto p = writeFile("station-in-wall.json", scenes::sceneToJson(d));
    const auto e = loadError(p);
    EXPECT_TRUE(has(e, p.string()) && has(e, "stations[1]") && has(e, "inside wall 'W1 L | R'")) << e.message;
}

TEST(SceneFile, UnknownPresetListsTheKnownOnes) {
    host::Context ctx;
    auto r = scenes::loadScene(ctx, "ofice");
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(has(r.error(), "office-small")) << r.error().message;
}
