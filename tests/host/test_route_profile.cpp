#include "route/profile.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <fstream>

using namespace host;

TEST(Profile, BuiltinsDifferWhereTheyShould) {
    auto adult = loadProfile("adult");
    auto wheelchair = loadProfile("wheelchair");
    auto elderly = loadProfile("elderly");
    ASSERT_TRUE(adult.ok() && wheelchair.ok() && elderly.ok());
    EXPECT_TRUE(adult->mayUseStairs);
    EXPECT_FALSE(wheelchair->mayUseStairs);
    EXPECT_GE(wheelchair->minPassageWidth, 0.8);
    EXPECT_LT(elderly->walkingSpeed, adult->walkingSpeed);
}

TEST(Profile, FileFieldsAreValidated) {
    auto dir = testsupport::scratchDir("profile");
    std::ofstream(dir / "walker.json") << R"({"max_step_up": 0.1, "may_use_stairs": false, "walking_speed": 0.6})";
    auto p = loadProfile((dir / "walker.json").string());
    ASSERT_TRUE(p.ok()) << p.error().message;
    EXPECT_DOUBLE_EQ(p->maxStepUp, 0.1);
    EXPECT_FALSE(p->mayUseStairs);
    std::ofstream(dir / "bad.json") << R"({"max_step_up": 3})";
    auto bad = loadProfile((dir / "bad.json").string());
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.error().message.find("max_step_up"), std::string::npos);
    std::ofstream(dir / "broken.json") << "{";
    EXPECT_FALSE(loadProfile((dir / "broken.json").string()).ok());
    auto unknown = loadProfile("astronaut");
    ASSERT_FALSE(unknown.ok());
    EXPECT_EQ(unknown.error().code, ErrorCode::BadInput);
}

TEST(Preference, NamesAndExplicitWeights) {
    EXPECT_GT(parsePreference("avoid-stairs")->stairs, 0);
    EXPECT_GT(parsePreference("fewest-turns")->turns, 0);
    auto w = parsePreference("length=1,turns=0.5,stairs=3");
    ASSERT_TRUE(w.ok());
    EXPECT_DOUBLE_EQ(w->turns, 0.5);
    EXPECT_FALSE(parsePreference("scenic").ok());
    EXPECT_FALSE(parsePreference("length=-1").ok());
    EXPECT_FALSE(parsePreference("length=0").ok());
    EXPECT_FALSE(parsePreference("colour=1").ok());
}
