#pragma once
// The project's built-in reference gait (no external data), analysed once per test binary.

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

} // namespace testsupport
