#pragma once
// The navigation graph of a test's model, or a test failure naming why it could not be built.

#include "navgraph/navgraph.h"

#include <gtest/gtest.h>

namespace testsupport {

inline host::NavGraph buildGraphOrFail(const host::EnvironmentModel& model, const host::NavGraphConfig& cfg = {}) {
    host::Context ctx;
    auto g = host::buildNavGraph(ctx, cfg, model);
    if (!g) {
        ADD_FAILURE() << g.error().message;
        return {};
    }
    return std::move(*g);
}

} // namespace testsupport
