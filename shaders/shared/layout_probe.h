// Layout probe: a struct that exercises every std430 rule the shared headers rely on (scalars, 8- and 16-byte
// aligned vectors, explicit padding). shaders/layout_probe.comp reads it from a storage buffer and from push
// constants and writes every field back, in declaration order, as 32-bit words; the test compares them with what
// the host wrote. When a field moves on either side, the words come back in the wrong places.
#ifndef WS_SHADERS_SHARED_LAYOUT_PROBE_H
#define WS_SHADERS_SHARED_LAYOUT_PROBE_H

#include "shaders/shared/types.h"

WS_BEGIN_NAMESPACE

struct LayoutProbe {
    uint a_uint;   // offset 0
    int b_int;     // 4
    float c_float; // 8
    uint pad0;     // 12: explicit, so that d_vec4 starts at 16 on both sides
    vec4 d_vec4;   // 16
    uvec2 e_uvec2; // 32
    vec2 f_vec2;   // 40
    ivec4 g_ivec4; // 48
    float h_float; // 64
    uint i_uint;   // 68
    ivec2 j_ivec2; // 72
};                 // 80 bytes, 16-byte aligned

WS_CHECK_LAYOUT(LayoutProbe, 80, 16)
WS_CHECK_OFFSET(LayoutProbe, a_uint, 0)
WS_CHECK_OFFSET(LayoutProbe, b_int, 4)
WS_CHECK_OFFSET(LayoutProbe, c_float, 8)
WS_CHECK_OFFSET(LayoutProbe, pad0, 12)
WS_CHECK_OFFSET(LayoutProbe, d_vec4, 16)
WS_CHECK_OFFSET(LayoutProbe, e_uvec2, 32)
WS_CHECK_OFFSET(LayoutProbe, f_vec2, 40)
WS_CHECK_OFFSET(LayoutProbe, g_ivec4, 48)
WS_CHECK_OFFSET(LayoutProbe, h_float, 64)
WS_CHECK_OFFSET(LayoutProbe, i_uint, 68)
WS_CHECK_OFFSET(LayoutProbe, j_ivec2, 72)

/// Number of 32-bit words the probe kernel writes per struct: every field, in declaration order.
WS_CONST uint LAYOUT_PROBE_WORDS = 20u;

WS_CONST uint LAYOUT_PROBE_BINDING_INPUT = 0u;  ///< LayoutProbe[] read by the kernel
WS_CONST uint LAYOUT_PROBE_BINDING_OUTPUT = 1u; ///< uint[2 * LAYOUT_PROBE_WORDS]: buffer copy, then push copy

WS_END_NAMESPACE

#endif
