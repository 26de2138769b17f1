// Dual-mode prelude for the headers in shaders/shared/: they compile both as GLSL (Vulkan, #version 450) and as
// C++20, so a struct or binding number is written once and the host and the shader cannot disagree about it.
//
// Rules for shared structs (std430 in storage buffers and push constants):
//   - use only uint, int, float, uvec2/ivec2/vec2 (8-byte aligned) and uvec4/ivec4/vec4 (16-byte aligned);
//   - no vec3/uvec3: std430 aligns them to 16 bytes, a classic source of drift (the C++ side does not define them);
//   - pad explicitly so that sizeof is a multiple of the largest member's alignment, and add a WS_CHECK_LAYOUT and
//     one WS_CHECK_OFFSET per field next to the struct (checked by the C++ compiler; written without a trailing
//     semicolon);
//   - binding numbers and workgroup sizes are WS_CONST values, usable in GLSL layout qualifiers and in C++.
// tests/gpu/test_shader_layout.cpp compares every kernel's push-constant struct in its SPIR-V with the C++ struct
// field by field (add a new struct and kernel to its tables), and runs a kernel that echoes a host-written struct.
#ifndef WS_SHADERS_SHARED_TYPES_H
#define WS_SHADERS_SHARED_TYPES_H

#ifdef GL_core_profile
// ---- GLSL ----
#define WS_CONST const
#define WS_BEGIN_NAMESPACE
#define WS_END_NAMESPACE
#define WS_CHECK_LAYOUT(type, size, align)
#define WS_CHECK_OFFSET(type, field, offset)
#else
// ---- C++ ----
#include <cstddef>
#include <cstdint>

#define WS_CONST inline constexpr
#define WS_BEGIN_NAMESPACE namespace shaders {
#define WS_END_NAMESPACE }
#define WS_CHECK_LAYOUT(type, size, align)                                                                             \
    static_assert(sizeof(type) == (size), #type ": size differs from the std430 layout");                              \
    static_assert(alignof(type) == (align), #type ": alignment differs from the std430 layout");
#define WS_CHECK_OFFSET(type, field, offset)                                                                           \
    static_assert(offsetof(type, field) == (offset), #type "::" #field ": offset differs from the std430 layout");

namespace shaders {
using uint = std::uint32_t;
static_assert(sizeof(int) == 4 && sizeof(float) == 4, "GLSL int and float are 32-bit");

struct alignas(8) uvec2 {
    uint x, y;
};
struct alignas(8) ivec2 {
    int x, y;
};
struct alignas(8) vec2 {
    float x, y;
};
struct alignas(16) uvec4 {
    uint x, y, z, w;
};
struct alignas(16) ivec4 {
    int x, y, z, w;
};
struct alignas(16) vec4 {
    float x, y, z, w;
};
} // namespace shaders
#endif

#endif // WS_SHADERS_SHARED_TYPES_H
