#pragma once
// The project's built-in reference gait (no external data), analysed once per test binary, with its steps headed
// as by default and over their strides.

#include "gait/database.h"

#include <gtest/gtest.h>

namespace testsupport {

inline const host::GaitReference& builtinGait() {
    static const host::GaitReference ref = [] {
        host::Context ctx;
        auto r = host::defaultReferenceGait(ctx);
        EXPECT_TRUE(r) << r.error().message;
        return r ? std::move(r).value() : host::GaitReference{};
    }();
    return ref;
}

/// The built-in gait with its steps' headings over their strides (GaitConfig::strideHeading).
inline const host::GaitReference& builtinGaitOverStrides() {
    static const host::GaitReference ref = [] {
        host::Context ctx;
        host::GaitConfig cfg;
        cfg.strideHeading = true;
        auto r = host::analyseGait(ctx, cfg, host::defaultGaitMotion(), 0.0);
        EXPECT_TRUE(r) << r.error().message;
        return r ? std::move(r).value() : host::GaitReference{};
    }();
    return ref;
}

} // namespace testsupport
