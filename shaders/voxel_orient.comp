#version 450
// Edge repair and orientation (the CPU reference's steps 2–3 toward a scanner): among the neighbours (itself
// included) whose plane passes within tau of its centroid, the lowest d / tau + variation · VOXEL_REPAIR_FLATNESS picks
// the plane; the voxel's normal becomes the mean of those neighbours' raw normals within 25° of it, weighted by
// 1 / (variation + eps)², then flips toward its station's scanner. A voxel without a fit of its own takes the plane
// of its candidates. Voxels without a station keep the repaired normal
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

// Raw normal and surface variation of global voxel i (inside the window).
vec3 raw3(uint i) {
    const uint j = 3u * (i - pc.window_voxel);
    return vec3(raw[j], raw[j + 1u], raw[j + 2u]);
}
float variation_of(uint i) { return variation[i - pc.window_voxel]; }

// Neighbours with a normal listed per invocation: enough for the default 3-voxel sphere (123 offsets).
const uint ORIENT_LIST = 128u;
uint list[ORIENT_LIST];

void main() {
    const uint v = chunk_voxel();
    if (v == 0xFFFFFFFFu) return;
    const uint o = v - pc.own_voxel;
    vec3 n = vec3(0.0);
    const uint bs = brick_slot[o];
    const uint brick = bs >> 9u;
    const ivec3 local = local_of_slot(bs & 511u);
    load_near_bricks(brick);
    const vec3 c = load3(v);
    const float sv = variation_of(v);
    const bool own = sv < 1.0;
    if (!own && pc.fill_undefined == 0u) {
        normals[3u * o] = 0.0;
        normals[3u * o + 1u] = 0.0;
        normals[3u * o + 2u] = 0.0;
        return;
    }
    int best = own ? int(v) : -1;
    float best_score = own ? sv * VOXEL_REPAIR_FLATNESS : 1e30;
    // The neighbours with a normal, in offset order, for the averaging below (it then needs no lookups); where the
    // sphere has more offsets than the list holds, the averaging looks them up again.
    const bool listed = pc.offset_count <= ORIENT_LIST;
    uint count = 0u;
    for (uint k = 0u; k < pc.offset_count; ++k) {
        const int ui = voxel_at(local, offsets[k].xyz);
        if (ui < 0) continue;
        const uint u = uint(ui);
        const float su = variation_of(u);
        if (su >= 1.0) continue;
        if (listed) list[count++] = u;
        if (u == v) continue;
        // The flatness part bounds the score from below: skip the loads when it cannot win (as the CPU reference).
        const float flatness = su * VOXEL_REPAIR_FLATNESS;
        if (flatness > best_score || (flatness == best_score && ui > best)) continue;
        const float dist = abs(dot(c - load3(u), raw3(u)));
        if (dist > pc.tau) continue;
        const float score = dist * pc.distance_weight + flatness;
        if (score > best_score || (score == best_score && ui > best)) continue;
        best = ui;
        best_score = score;
    }
    if (best >= 0) {
        const vec3 ref = raw3(uint(best));
        vec3 acc = vec3(0.0);
        const uint n_iter = listed ? count : pc.offset_count;
        for (uint k = 0u; k < n_iter; ++k) {
            uint u;
            if (listed) {
                u = list[k];
            } else {
                const int ui = voxel_at(local, offsets[k].xyz);
                if (ui < 0) continue;
                u = uint(ui);
            }
            const float su = variation_of(u);
            if (su >= 1.0) continue;
            const vec3 nu = raw3(u);
            if (abs(dot(c - load3(u), nu)) > pc.tau) continue;
            const float align = dot(nu, ref);
            if (abs(align) < VOXEL_REPAIR_COS) continue;
            const float w = 1.0 / ((su + VOXEL_REPAIR_EPS) * (su + VOXEL_REPAIR_EPS));
            acc += (align < 0.0 ? -w : w) * nu;
        }
        if (acc == vec3(0.0)) acc = ref;
        n = normalize(acc);
        const uint st = station[o];
        if (st != VOXEL_NO_STATION && st < pc.scanner_count && dot(n, scanners[st].xyz - c) < 0.0) n = -n;
    }
    normals[3u * o] = n.x;
    normals[3u * o + 1u] = n.y;
    normals[3u * o + 2u] = n.z;
}
