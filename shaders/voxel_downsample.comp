#version 450
// One centroid per voxel: the mean of its points, summed relative to the voxel's corner so that float sums keep
// ~1e-9 m precision (the CPU reference sums in double), and the lowest station index among its points.
#extension GL_GOOGLE_include_directive : require
#include "shaders/shared/voxel_model.h"

layout(local_size_x_id = 0) in;

layout(std430, binding = DOWNSAMPLE_BINDING_POSITIONS) readonly buffer Positions { float positions[]; };
layout(std430, binding = DOWNSAMPLE_BINDING_START) readonly buffer Start { uint start[]; };
layout(std430, binding = DOWNSAMPLE_BINDING_COORDS) readonly buffer Coords { int coords[]; };
layout(std430, binding = DOWNSAMPLE_BINDING_STATIONS) readonly buffer Stations { uint stations[]; };
layout(std430, binding = DOWNSAMPLE_BINDING_CENTROIDS) writeonly buffer Centroids { float centroids[]; };
layout(std430, binding = DOWNSAMPLE_BINDING_STATION) writeonly buffer Station { uint station[]; };
layout(push_constant, std430) uniform Push { VoxelDownsamplePush pc; };

void main() {
    const uint v = (pc.first_group + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
    if (v >= pc.voxel_count) return;
    const vec3 corner = vec3(coords[3u * v], coords[3u * v + 1u], coords[3u * v + 2u]) * pc.voxel_size;
    const uint b = start[v], e = start[v + 1u];
    vec3 sum = vec3(0.0);
    uint st = VOXEL_NO_STATION;
    for (uint k = b; k < e; ++k) {
        sum += vec3(positions[3u * k], positions[3u * k + 1u], positions[3u * k + 2u]) - corner;
        st = min(st, stations[k]);
    }
    const vec3 c = corner + sum * (1.0 / float(e - b)); // as host/model/downsample.cpp, step for step
    centroids[3u * v] = c.x;
    centroids[3u * v + 1u] = c.y;
    centroids[3u * v + 2u] = c.z;
    station[v] = st;
}
