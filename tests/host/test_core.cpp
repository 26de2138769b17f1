#include "core/context.h"
#include "core/json_file.h"
#include "core/parse.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

TEST(Parse, DoubleRejectsGarbageNanAndInfinity) {
    EXPECT_DOUBLE_EQ(*host::parseDouble("0.05", "--voxel"), 0.05);
    EXPECT_DOUBLE_EQ(*host::parseDouble(" -1e3 ", "--voxel"), -1000.0);
    for (const char* bad : {"", "abc", "1.5m", "nan", "inf", "1e999"}) {
        auto r = host::parseDouble(bad, "--voxel");
        ASSERT_FALSE(r.ok()) << bad;
        EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
        EXPECT_NE(r.error().message.find("--voxel"), std::string::npos) << "the error names the option";
    }
}

TEST(Parse, Vec3NeedsExactlyThreeFiniteNumbers) {
    auto v = host::parseVec3("1,2.5,-3", "--start");
    ASSERT_TRUE(v.ok());
    EXPECT_DOUBLE_EQ(v->y, 2.5);
    EXPECT_FALSE(host::parseVec3("1,2", "--start").ok());
    EXPECT_FALSE(host::parseVec3("1,2,3,4", "--start").ok());
    EXPECT_FALSE(host::parseVec3("1,nan,3", "--start").ok());
}

TEST(Parse, IntegerRange) {
    EXPECT_EQ(*host::parseInteger("42", "--seed", 0, 100), 42);
    EXPECT_FALSE(host::parseInteger("101", "--seed", 0, 100).ok());
    EXPECT_FALSE(host::parseInteger("4.2", "--seed", 0, 100).ok());
}

TEST(Context, TimersRecordStagesInOrder) {
    host::Context ctx;
    { host::ScopedTimer t(ctx, "read"); }
    { host::ScopedTimer t(ctx, "grid"); }
    auto timings = ctx.timings();
    ASSERT_EQ(timings.size(), 2u);
    EXPECT_EQ(timings[0].stage, "read");
    EXPECT_EQ(timings[1].stage, "grid");
    EXPECT_GE(ctx.totalSeconds(), 0.0);
}

TEST(Context, ProgressIsClampedAndCancelIsSeen) {
    double last = -1;
    host::Context ctx(nullptr, [&](std::string_view, double f) { last = f; });
    ctx.progress("x", 1.7);
    EXPECT_DOUBLE_EQ(last, 1.0);
    EXPECT_FALSE(ctx.isCancelled());
    ctx.cancel();
    EXPECT_TRUE(ctx.isCancelled());
}

// The JSON files users hand in (standards, profiles, scene truth) are read by one function: what it refuses names the
// file and says why.
TEST(JsonFile, ReadsAnObjectAndNamesTheFileWhenItCannot) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::path(::testing::TempDir()) / "walkscan-json-file";
    fs::create_directories(dir);
    auto write = [&](const char* name, const std::string& text) {
        std::ofstream(dir / name) << text;
        return dir / name;
    };
    auto good = host::readJsonFile(write("good.json", R"({"max_step_m": 0.02, "name": "mine"})"));
    ASSERT_TRUE(good.ok()) << good.error().message;
    EXPECT_DOUBLE_EQ((*good)["max_step_m"].get<double>(), 0.02);

    struct Case {
        fs::path path;
        const char* why;
    };
    for (const Case& c : {Case{dir / "missing.json", "cannot open it"}, Case{dir, "cannot open it"},
                          Case{write("syntax.json", "{ \"a\": 1,"), "not valid JSON"},
                          Case{write("huge.json", "[1e999]"), "not valid JSON"}}) {
        auto r = host::readJsonFile(c.path);
        ASSERT_FALSE(r.ok()) << c.path;
        EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
        EXPECT_NE(r.error().message.find(c.path.string() + ": "), std::string::npos) << r.error().message;
        EXPECT_NE(r.error().message.find(c.why), std::string::npos) << r.error().message;
    }
}
