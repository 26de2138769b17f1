#version 450
// Completes the scan: adds offsets[block] (the exclusive scan of the block totals) to every value of the block.
#extension GL_GOOGLE_include_directive : require
#include "shaders/shared/prefix_sum.h"

layout(local_size_x_id = 0) in;

layout(std430, binding = PREFIX_SUM_BINDING_DATA) buffer Data { uint data[]; };
layout(std430, binding = PREFIX_SUM_BINDING_OFFSETS) readonly buffer Offsets { uint offsets[]; };
layout(push_constant, std430) uniform Push { PrefixSumPush pc; };

void main() {
    const uint lanes = gl_WorkGroupSize.x;
    const uint block = pc.first_block + gl_WorkGroupID.x;
    const uint add = offsets[block];
    const uint base = block * lanes * PREFIX_SUM_ITEMS_PER_THREAD;
    // Strided so that neighbouring lanes touch neighbouring words.
    for (uint k = 0u; k < PREFIX_SUM_ITEMS_PER_THREAD; ++k) {
        const uint i = base + k * lanes + gl_LocalInvocationID.x;
        if (i < pc.count) data[i] += add;
    }
}
