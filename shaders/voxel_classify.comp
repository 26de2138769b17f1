#version 450
// Walk flag per voxel: the oriented normal lies within the slope limit of +Z (n.z > cos ε); (0,0,0) is never walk.
#extension GL_GOOGLE_include_directive : require
#include "shaders/shared/voxel_model.h"

layout(local_size_x_id = 0) in;

layout(std430, binding = CLASSIFY_BINDING_NORMALS) readonly buffer Normals { float normals[]; };
layout(std430, binding = CLASSIFY_BINDING_WALK) writeonly buffer Walk { uint walk[]; };
layout(push_constant, std430) uniform Push { VoxelClassifyPush pc; };

void main() {
    const uint v = (pc.first_group + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
    if (v >= pc.voxel_count) return;
    walk[v] = normals[3u * v + 2u] > pc.cos_max_slope ? 1u : 0u;
}
