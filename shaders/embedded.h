#pragma once
// The SPIR-V of every shaders/*.comp, compiled at build time and embedded in the binary, looked up by the file's
// base name (e.g. "prefix_sum_blocks" for shaders/prefix_sum_blocks.comp).

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace shaders {

/// The SPIR-V words of the named kernel, or an empty span when no such kernel was embedded.
std::span<const std::uint32_t> findSpirv(std::string_view name);

/// Names of all embedded kernels, sorted.
std::vector<std::string_view> embeddedNames();

} // namespace shaders
