#pragma once
// The SPIR-V of the viewer's shaders (ui/shaders/*.vert, *.frag), compiled at build time and embedded.

#include <cstdint>
#include <span>
#include <string_view>

namespace ui {

/// The SPIR-V words of the named shader file (e.g. "colour.vert"), or an empty span when none was embedded.
std::span<const std::uint32_t> findShader(std::string_view name);

} // namespace ui
