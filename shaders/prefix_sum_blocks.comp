#version 450
// Block-local exclusive scan: workgroup w scans values [block * B, block * B + B) with B = items * workgroup size,
// block = first_block + w, and writes the block's total to sums[block]. See shaders/shared/prefix_sum.h.
#extension GL_GOOGLE_include_directive : require
#include "shaders/shared/prefix_sum.h"

layout(local_size_x_id = 0) in;

layout(std430, binding = PREFIX_SUM_BINDING_INPUT) readonly buffer Input { uint values[]; };
layout(std430, binding = PREFIX_SUM_BINDING_OUTPUT) writeonly buffer Output { uint scanned[]; };
layout(std430, binding = PREFIX_SUM_BINDING_SUMS) writeonly buffer Sums { uint block_sums[]; };
layout(push_constant, std430) uniform Push { PrefixSumPush pc; };

shared uint partial[2][PREFIX_SUM_MAX_WORKGROUP];

void main() {
    const uint lane = gl_LocalInvocationID.x;
    const uint lanes = gl_WorkGroupSize.x;
    const uint block = pc.first_block + gl_WorkGroupID.x;
    const uint base = block * lanes * PREFIX_SUM_ITEMS_PER_THREAD + lane * PREFIX_SUM_ITEMS_PER_THREAD;

    // Each lane scans its own consecutive items serially.
    uint items[PREFIX_SUM_ITEMS_PER_THREAD];
    uint total = 0u;
    for (uint k = 0u; k < PREFIX_SUM_ITEMS_PER_THREAD; ++k) {
        const uint i = base + k;
        items[k] = total;
        total += (i < pc.count) ? values[i] : 0u;
    }

    // Inclusive Hillis-Steele scan of the lane totals in shared memory (double-buffered, log2(lanes) steps).
    uint src = 0u;
    partial[src][lane] = total;
    barrier();
    for (uint stride = 1u; stride < lanes; stride <<= 1u) {
        uint v = partial[src][lane];
        if (lane >= stride) v += partial[src][lane - stride];
        partial[1u - src][lane] = v;
        src = 1u - src;
        barrier();
    }
    const uint lane_offset = partial[src][lane] - total;  // exclusive

    for (uint k = 0u; k < PREFIX_SUM_ITEMS_PER_THREAD; ++k) {
        const uint i = base + k;
        if (i < pc.count) scanned[i] = lane_offset + items[k];
    }
    if (lane == lanes - 1u) block_sums[block] = partial[src][lane];
}
