#version 450
// voxel_pca.comp with the neighbour lookups through NanoVDB (PNanoVDB.h read accessor on an int32 grid whose values
// are voxel indices, background -1) instead of the leaf-brick table: one tree lookup per neighbour voxel. Used only by
// tools/bench_grid_layout.cpp to measure the layout choice recorded in docs/design/grid-layout.md.
#extension GL_GOOGLE_include_directive : require
#include "shaders/shared/voxel_model.h"

layout(local_size_x_id = 0) in;

layout(std430, binding = NORMALS_BINDING_CENTROIDS) readonly buffer Centroids { float centroids[]; };
layout(std430, binding = 1) readonly buffer NanoGrid { uint pnanovdb_buf_data[]; };
layout(std430, binding = 2) readonly buffer Coords { int coords[]; };  // int[3·voxels]
layout(std430, binding = 3) readonly buffer Unused { uint unused[]; };
layout(std430, binding = 4) readonly buffer Unused2 { uint unused2[]; };
layout(std430, binding = NORMALS_BINDING_RAW) writeonly buffer Raw { float raw[]; };
layout(std430, binding = NORMALS_BINDING_VARIATION) writeonly buffer Variation { float variation[]; };
layout(std430, binding = NORMALS_PCA_BINDING_OFFSETS) readonly buffer Offsets { ivec4 offsets[]; };
layout(push_constant, std430) uniform Push { VoxelNormalsPush pc; };

#define PNANOVDB_GLSL
#include "nanovdb/PNanoVDB.h"

vec3 load3(uint i) { return vec3(centroids[3u * i], centroids[3u * i + 1u], centroids[3u * i + 2u]); }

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
    if (l_mid - l_min < 1e-6 || l_mid < pc.min_spread) return false;
    const vec3 r0 = vec3(a00 - l_min, a01, a02), r1 = vec3(a01, a11 - l_min, a12), r2 = vec3(a02, a12, a22 - l_min);
    const vec3 x0 = cross(r0, r1), x1 = cross(r0, r2), x2 = cross(r1, r2);
    const float d0 = dot(x0, x0), d1 = dot(x1, x1), d2 = dot(x2, x2);
    const vec3 best = d0 >= d1 && d0 >= d2 ? x0 : (d1 >= d2 ? x1 : x2);
    const float len2 = max(d0, max(d1, d2));
    if (!(len2 > 1e-24)) return false;
    n = best / sqrt(len2);
    sigma = max(l_min, 0.0);
    return true;
}

void main() {
    const uint v = (pc.first_group + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
    if (v >= pc.voxel_count) return;
    pnanovdb_buf_t buf;
    pnanovdb_grid_handle_t grid;
    grid.address.byte_offset = 0u;
    pnanovdb_readaccessor_t acc;
    pnanovdb_readaccessor_init(acc, pnanovdb_tree_get_root(buf, pnanovdb_grid_get_tree(buf, grid)));
    const ivec3 ijk = ivec3(coords[3u * v], coords[3u * v + 1u], coords[3u * v + 2u]);
    const vec3 c = load3(v);
    vec3 sum = vec3(0.0);
    float m00 = 0.0, m01 = 0.0, m02 = 0.0, m11 = 0.0, m12 = 0.0, m22 = 0.0;
    uint count = 0u;
    for (uint k = 0u; k < pc.offset_count; ++k) {
        const ivec3 q = ijk + offsets[k].xyz;
        const int u = pnanovdb_read_int32(buf, pnanovdb_readaccessor_get_value_address(PNANOVDB_GRID_TYPE_INT32, buf, acc, q));
        if (u < 0) continue;
        const vec3 e = load3(uint(u)) - c;
        sum += e;
        m00 += e.x * e.x; m01 += e.x * e.y; m02 += e.x * e.z;
        m11 += e.y * e.y; m12 += e.y * e.z; m22 += e.z * e.z;
        ++count;
    }
    vec3 n = vec3(0.0);
    float sigma = 1.0;
    if (count >= pc.min_neighbours) {
        const float inv = 1.0 / float(count);
        const vec3 mean = sum * inv;
        smallest_eigenvector(m00 * inv - mean.x * mean.x, m01 * inv - mean.x * mean.y, m02 * inv - mean.x * mean.z,
                             m11 * inv - mean.y * mean.y, m12 * inv - mean.y * mean.z, m22 * inv - mean.z * mean.z,
                             n, sigma);
    }
    raw[3u * v] = n.x;
    raw[3u * v + 1u] = n.y;
    raw[3u * v + 2u] = n.z;
    variation[v] = sigma;
}
