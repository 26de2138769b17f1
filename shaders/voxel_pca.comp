#version 450
// PCA of the neighbour centroids in two spheres of voxel offsets (the CPU reference's neighbourhoods, same order),
// and a wide third where neither fits a plane:
// unoriented normal = the eigenvectors of the smallest eigenvalue (closed form, as host/model/pca.h) of both fits,
// weighted by flatness, and the lower surface variation λmin / trace; variation 1 marks "no normal" (too few neighbours, a line, an isotropic blob).
#extension GL_GOOGLE_include_directive : require
#include "shaders/shared/voxel_model.h"

layout(local_size_x_id = 0) in;

layout(std430, binding = NORMALS_BINDING_CENTROIDS) readonly buffer Centroids { float centroids[]; };
layout(std430, binding = NORMALS_BINDING_MASKS) readonly buffer Masks { uint masks[]; };
layout(std430, binding = NORMALS_BINDING_WORD_BASE) readonly buffer WordBase { uint word_base[]; };
layout(std430, binding = NORMALS_BINDING_NEIGHBOURS) readonly buffer Neighbours { int neighbours[]; };
layout(std430, binding = NORMALS_BINDING_BRICK_SLOT) readonly buffer BrickSlot { uint brick_slot[]; };
layout(std430, binding = NORMALS_BINDING_RAW) writeonly buffer Raw { float raw[]; };
layout(std430, binding = NORMALS_BINDING_VARIATION) writeonly buffer Variation { float variation[]; };
layout(std430, binding = NORMALS_PCA_BINDING_OFFSETS) readonly buffer Offsets { ivec4 offsets[]; };
layout(push_constant, std430) uniform Push { VoxelNormalsPush pc; };

#include "brick_lookup.glsl"

bool smallest_eigenvector(float c00, float c01, float c02, float c11, float c12, float c22, out vec3 n, out float sigma) {
    n = vec3(0.0);
    sigma = 1.0;
    const float trace = c00 + c11 + c22;
    if (!(trace > 0.0)) return false;
    const float a00 = c00 / trace, a01 = c01 / trace, a02 = c02 / trace, a11 = c11 / trace, a12 = c12 / trace,
                a22 = c22 / trace;
    const float p1 = a01 * a01 + a02 * a02 + a12 * a12;
    const float q = 1.0 / 3.0;
    const float p2 = (a00 - q) * (a00 - q) + (a11 - q) * (a11 - q) + (a22 - q) * (a22 - q) + 2.0 * p1;
    if (p2 < 1e-12) return false;
    const float p = sqrt(p2 / 6.0);
    const float b00 = (a00 - q) / p, b11 = (a11 - q) / p, b22 = (a22 - q) / p, b01 = a01 / p, b02 = a02 / p,
                b12 = a12 / p;
    float r = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02));
    r = clamp(r, -1.0, 1.0);
    const float phi = acos(r) / 3.0;
    const float l_max = q + 2.0 * p * cos(phi);
    const float l_min = q + 2.0 * p * cos(phi + 2.0943951023931957);
    const float l_mid = 1.0 - l_max - l_min;
    if (l_mid - l_min < VOXEL_MIN_SEPARATION || l_mid < pc.min_spread) return false; // host/model/pca.h
    // The eigenvector, then twice the Rayleigh quotient and again (host/model/pca.h): acos's error is gone after it.
    float lambda = l_min;
    for (int step = 0; step < 3; ++step) {
        const vec3 r0 = vec3(a00 - lambda, a01, a02), r1 = vec3(a01, a11 - lambda, a12),
                   r2 = vec3(a02, a12, a22 - lambda);
        const vec3 x0 = cross(r0, r1), x1 = cross(r0, r2), x2 = cross(r1, r2);
        const float d0 = dot(x0, x0), d1 = dot(x1, x1), d2 = dot(x2, x2);
        const vec3 best = d0 >= d1 && d0 >= d2 ? x0 : (d1 >= d2 ? x1 : x2);
        const float len2 = max(d0, max(d1, d2));
        if (!(len2 > 1e-24)) return false;
        n = best / sqrt(len2);
        const vec3 an = vec3(a00 * n.x + a01 * n.y + a02 * n.z, a01 * n.x + a11 * n.y + a12 * n.z,
                             a02 * n.x + a12 * n.y + a22 * n.z);
        lambda = dot(n, an);
    }
    sigma = max(lambda, 0.0);
    return true;
}

// Adds a fit's normal to acc with weight 1 / (sigma + eps)², its sign aligned to acc (host/model/normals.cpp).
void fit(vec3 sum, float m00, float m01, float m02, float m11, float m12, float m22, uint count, inout vec3 acc,
         inout float best_sigma) {
    if (count < pc.min_neighbours) return;
    const float inv = 1.0 / float(count);
    const vec3 mean = sum * inv;
    vec3 n;
    float sigma;
    if (!smallest_eigenvector(m00 * inv - mean.x * mean.x, m01 * inv - mean.x * mean.y, m02 * inv - mean.x * mean.z,
                              m11 * inv - mean.y * mean.y, m12 * inv - mean.y * mean.z, m22 * inv - mean.z * mean.z,
                              n, sigma))
        return;
    const float w = 1.0 / ((sigma + VOXEL_REPAIR_EPS) * (sigma + VOXEL_REPAIR_EPS));
    acc += (dot(acc, n) < 0.0 ? -w : w) * n;
    best_sigma = min(best_sigma, sigma);
}

void main() {
    const uint v = chunk_voxel();
    if (v == 0xFFFFFFFFu) return;
    const uint o = v - pc.own_voxel;
    const uint bs = brick_slot[o];
    const uint brick = bs >> 9u;
    const ivec3 local = local_of_slot(bs & 511u);
    load_near_bricks(brick);
    const vec3 c = load3(v);
    // Moments relative to the voxel's centroid; the inner sphere (refined edges) is the first inner_count offsets,
    // fitted between the two loops so that only its normal, not its moments, stays live (lavapipe spills registers).
    vec3 sum = vec3(0.0);
    float m00 = 0.0, m01 = 0.0, m02 = 0.0, m11 = 0.0, m12 = 0.0, m22 = 0.0;
    uint count = 0u;
    for (uint k = 0u; k < pc.inner_count; ++k) {
        const int u = voxel_at(local, offsets[k].xyz);
        if (u < 0) continue;
        const vec3 e = load3(uint(u)) - c;
        sum += e;
        m00 += e.x * e.x; m01 += e.x * e.y; m02 += e.x * e.z;
        m11 += e.y * e.y; m12 += e.y * e.z; m22 += e.z * e.z;
        ++count;
    }
    vec3 n = vec3(0.0);
    float sigma = 1.0;
    if (pc.inner_count < pc.offset_count) fit(sum, m00, m01, m02, m11, m12, m22, count, n, sigma);
    for (uint k = pc.inner_count; k < pc.offset_count; ++k) {
        const int u = voxel_at(local, offsets[k].xyz);
        if (u < 0) continue;
        const vec3 e = load3(uint(u)) - c;
        sum += e;
        m00 += e.x * e.x; m01 += e.x * e.y; m02 += e.x * e.z;
        m11 += e.y * e.y; m12 += e.y * e.z; m22 += e.z * e.z;
        ++count;
    }
    fit(sum, m00, m01, m02, m11, m12, m22, count, n, sigma);
    // Neither fits a plane (one scan ring, too few neighbours): the wide sphere continues the moments.
    if (sigma >= 1.0 && pc.offset_count < pc.wide_count) {
        for (uint k = pc.offset_count; k < pc.wide_count; ++k) {
            const int u = voxel_at(local, offsets[k].xyz);
            if (u < 0) continue;
            const vec3 e = load3(uint(u)) - c;
            sum += e;
            m00 += e.x * e.x; m01 += e.x * e.y; m02 += e.x * e.z;
            m11 += e.y * e.y; m12 += e.y * e.z; m22 += e.z * e.z;
            ++count;
        }
        fit(sum, m00, m01, m02, m11, m12, m22, count, n, sigma);
    }
    n = sigma < 1.0 ? normalize(n) : vec3(0.0);
    raw[3u * o] = n.x;
    raw[3u * o + 1u] = n.y;
    raw[3u * o + 2u] = n.z;
    variation[o] = sigma;
}
