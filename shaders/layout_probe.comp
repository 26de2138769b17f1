#version 450
// Echoes a LayoutProbe, read from a storage buffer and from push constants, as 32-bit words in declaration order.
#extension GL_GOOGLE_include_directive : require
#include "shaders/shared/layout_probe.h"

layout(local_size_x = 1) in;

layout(std430, binding = LAYOUT_PROBE_BINDING_INPUT) readonly buffer ProbeInput { LayoutProbe probe; };
layout(std430, binding = LAYOUT_PROBE_BINDING_OUTPUT) writeonly buffer ProbeOutput { uint words[]; };
layout(push_constant, std430) uniform Push { LayoutProbe push_probe; };

void write_probe(uint base, LayoutProbe p) {
    uint i = base;
    words[i++] = p.a_uint;
    words[i++] = uint(p.b_int);
    words[i++] = floatBitsToUint(p.c_float);
    words[i++] = p.pad0;
    words[i++] = floatBitsToUint(p.d_vec4.x);
    words[i++] = floatBitsToUint(p.d_vec4.y);
    words[i++] = floatBitsToUint(p.d_vec4.z);
    words[i++] = floatBitsToUint(p.d_vec4.w);
    words[i++] = p.e_uvec2.x;
    words[i++] = p.e_uvec2.y;
    words[i++] = floatBitsToUint(p.f_vec2.x);
    words[i++] = floatBitsToUint(p.f_vec2.y);
    words[i++] = uint(p.g_ivec4.x);
    words[i++] = uint(p.g_ivec4.y);
    words[i++] = uint(p.g_ivec4.z);
    words[i++] = uint(p.g_ivec4.w);
    words[i++] = floatBitsToUint(p.h_float);
    words[i++] = p.i_uint;
    words[i++] = uint(p.j_ivec2.x);
    words[i++] = uint(p.j_ivec2.y);
}

void main() {
    write_probe(0u, probe);
    write_probe(LAYOUT_PROBE_WORDS, push_probe);
}
