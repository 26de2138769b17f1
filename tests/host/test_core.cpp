#include "core/context.h"
#include "core/parse.h"

#include <gtest/gtest.h>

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
