#version 450
// Edge repair and orientation (the CPU reference's steps 2–3 toward a scanner): the voxel's normal becomes the mean
// of the raw normals of the neighbours (itself included) whose plane passes within tau of its centroid, weighted by
// 1 / (variation + eps)², then flips toward its station's scanner. Voxels without a station keep the repaired normal
// unoriented; the host applies the free-space rule to them.
#extension GL_GOOGLE_include_directive : require
#include "shaders/shared/voxel_model.h"

layout(local_size_x_id = 0) in;

layout(std430, binding = NORMALS_BINDING_CENTROIDS) readonly buffer Centroids { float centroids[]; };
layout(std430, binding = NORMALS_BINDING_MASKS) readonly buffer Masks { uint masks[]; };
layout(std430, binding = NORMALS_BINDING_WORD_BASE) readonly buffer WordBase { uint word_base[]; };
layout(std430, binding = NORMALS_BINDING_NEIGHBOURS) readonly buffer Neighbours { int neighbours[]; };
layout(std430, binding = NORMALS_BINDING_BRICK_SLOT) readonly buffer BrickSlot { uint brick_slot[]; };
layout(std430, binding = NORMALS_BINDING_RAW) readonly buffer Raw { float raw[]; };
layout(std430, binding = NORMALS_BINDING_VARIATION) readonly buffer Variation { float variation[]; };
layout(std430, binding = NORMALS_BINDING_STATION) readonly buffer Station { uint station[]; };
layout(std430, binding = NORMALS_BINDING_SCANNERS) readonly buffer Scanners { vec4 scanners[]; };
layout(std430, binding = NORMALS_BINDING_NORMALS) writeonly buffer Normals { float normals[]; };
layout(std430, binding = NORMALS_ORIENT_BINDING_OFFSETS) readonly buffer Offsets { ivec4 offsets[]; };
layout(push_constant, std430) uniform Push { VoxelNormalsPush pc; };

#include "brick_lookup.glsl"

vec3 raw3(uint i) { return vec3(raw[3u * i], raw[3u * i + 1u], raw[3u * i + 2u]); }

void main() {
    const uint v = (pc.first_group + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
    if (v >= pc.voxel_count) return;
    vec3 n = vec3(0.0);
    if (variation[v] < 1.0) {
        const uint bs = brick_slot[v];
        const uint brick = bs >> 9u;
        const ivec3 local = local_of_slot(bs & 511u);
        const vec3 c = load3(v);
        const vec3 ref = raw3(v);
        vec3 acc = vec3(0.0);
        for (uint k = 0u; k < pc.offset_count; ++k) {
            const int ui = voxel_at(brick, local, offsets[k].xyz);
            if (ui < 0) continue;
            const uint u = uint(ui);
            const float su = variation[u];
            if (su >= 1.0) continue;
            const vec3 nu = raw3(u);
            if (abs(dot(c - load3(u), nu)) > pc.tau) continue;
            const float w = 1.0 / ((su + VOXEL_REPAIR_EPS) * (su + VOXEL_REPAIR_EPS));
            acc += (dot(nu, ref) < 0.0 ? -w : w) * nu;
        }
        n = normalize(acc);
        const uint st = station[v];
        if (st != VOXEL_NO_STATION && st < pc.scanner_count && dot(n, scanners[st].xyz - c) < 0.0) n = -n;
    }
    normals[3u * v] = n.x;
    normals[3u * v + 1u] = n.y;
    normals[3u * v + 2u] = n.z;
}
