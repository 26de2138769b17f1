#include "cli.h"

#include <gtest/gtest.h>

namespace {
const cli::CommandSpec SPEC{"model",
                            "SCAN... -o MODEL",
                            "test",
                            "",
                            {{"voxel", "M", "voxel size"},
                             {"json", "", "json"},
                             {"output", "DIR", "out", false, 'o'},
                             {"transform", "SCAN=FILE", "t", true}},
                            1,
                            SIZE_MAX};

std::vector<std::string> v(std::initializer_list<const char*> l) {
    return {l.begin(), l.end()};
}
} // namespace

TEST(CliArgs, ParsesLongShortInlineAndRepeatable) {
    auto a =
        v({"a.ply", "--voxel", "0.05", "-o", "m", "--json", "b.ply", "--transform=a.ply=t.txt", "--transform", "x=y"});
    auto r = cli::parseArgs(SPEC, a);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->positional.size(), 2u);
    EXPECT_EQ(*r->get("output"), "m");
    EXPECT_TRUE(r->has("json"));
    EXPECT_EQ(r->all("transform").size(), 2u);
    EXPECT_DOUBLE_EQ(*r->number("voxel", 1.0), 0.05);
}

TEST(CliArgs, NegativeNumbersArePositionalOrValues) {
    auto r = cli::parseArgs(SPEC, v({"-1.5", "--voxel", "-2"}));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->positional[0], "-1.5");
}

TEST(CliArgs, ErrorsNameTheOption) {
    auto unknown = cli::parseArgs(SPEC, v({"a", "--voxle", "1"}));
    ASSERT_FALSE(unknown.ok());
    EXPECT_NE(unknown.error().message.find("--voxle"), std::string::npos);
    auto missing = cli::parseArgs(SPEC, v({"a", "--voxel"}));
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("--voxel"), std::string::npos);
    EXPECT_FALSE(cli::parseArgs(SPEC, v({"a", "--json=1"})).ok());
    EXPECT_FALSE(cli::parseArgs(SPEC, v({"a", "--voxel", "1", "--voxel", "2"})).ok());
    EXPECT_FALSE(cli::parseArgs(SPEC, v({})).ok()) << "a SCAN is required";
    auto badNumber = cli::parseArgs(SPEC, v({"a", "--voxel", "fine"}));
    ASSERT_TRUE(badNumber.ok());
    EXPECT_FALSE(badNumber->number("voxel", 1).ok());
}

TEST(CliArgs, HelpNeedsNoPositional) {
    auto r = cli::parseArgs(SPEC, v({"--help"}));
    ASSERT_TRUE(r.ok());
    EXPECT_TRUE(r->has("help"));
    EXPECT_NE(cli::helpText(SPEC).find("--voxel M"), std::string::npos);
}

TEST(CliTiming, TableHasTotal) {
    auto t = cli::timingTable({{"read", 1.0}, {"grid", 3.0}});
    EXPECT_NE(t.find("total"), std::string::npos);
    EXPECT_NE(t.find("75.0%"), std::string::npos);
}
