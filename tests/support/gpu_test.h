#pragma once
// Fixture for tests with the label `gpu`: one Vulkan context per test suite, created the way walkscan creates it
// (so the test environment's pins apply: the lavapipe ICD and WALKSCAN_VALIDATION=1), and a check after every test
// that the validation layer reported nothing.

#include "gpu/context.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>

namespace testsupport {

class GpuTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        auto ctx = gpu::Context::create();
        if (ctx) {
            s_ctx = std::move(ctx).value();
        } else {
            s_error = ctx.error().message;
        }
    }
    static void TearDownTestSuite() { s_ctx.reset(); }

    void SetUp() override {
        ASSERT_TRUE(s_ctx) << "no Vulkan context: " << s_error;
        s_ctx->resetValidationMessages();
    }
    void TearDown() override {
        if (!s_ctx) return;
        std::string all;
        for (const std::string& m : s_ctx->validationMessages()) all += m + "\n";
        EXPECT_EQ(s_ctx->validationMessageCount(), 0u) << all;
    }

    gpu::Context& ctx() { return *s_ctx; }

    static inline std::unique_ptr<gpu::Context> s_ctx;
    static inline std::string s_error;
};

} // namespace testsupport
