#pragma once
// The device report shared by `walkscan info` and `walkscan demo`: devices found, the chosen one and why, limits.
#include "gpu/context.h"
#include "gpu/self_check.h"

#include <nlohmann/json.hpp>

#include <string>

namespace cli {

/// Options for gpu::Context::create from a `--device auto|gpu|cpu|discrete|integrated|NAME` value (absent: the
/// WALKSCAN_DEVICE environment variable, then auto). Validation messages, when enabled, go to stderr.
gpu::ContextOptions contextOptions(const std::optional<std::string>& device);

nlohmann::json deviceReportJson(const gpu::Context& ctx);
std::string deviceReportText(const gpu::Context& ctx);

nlohmann::json selfCheckJson(const gpu::SelfCheck& check);
std::string selfCheckText(const gpu::SelfCheck& check);

} // namespace cli
