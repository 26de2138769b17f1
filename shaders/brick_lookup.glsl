// Neighbour lookup in the leaf-brick layout (host::BrickLayout); included by voxel_pca.comp and voxel_orient.comp,
// which declare the buffers masks[], word_base[], neighbours[], brick_slot[] and centroids[] and the push constants
// pc (VoxelNormalsPush: the global index at element 0 of each binding's window).

// The 27 bricks around this invocation's brick (global ids, -1 where absent), read once by load_near_bricks: the
// lookups below then read them from the invocation's own memory, not the buffer.
int near_bricks[27];
void load_near_bricks(uint brick) {
    for (uint i = 0u; i < 27u; ++i) near_bricks[i] = neighbours[(brick - pc.own_brick) * 27u + i];
}

// The voxel (global index) at in-brick coordinate `local` of the brick load_near_bricks was given, plus offset d
// (|d| ≤ 8 per axis), or -1.
int voxel_at(ivec3 local, ivec3 d) {
    const ivec3 q = local + d + ivec3(8);
    const ivec3 bq = q >> 3;
    const int nb = near_bricks[(bq.x * 3 + bq.y) * 3 + bq.z];
    if (nb < 0) return -1;
    const ivec3 l = q & ivec3(7);
    const uint slot = uint((l.x * 8 + l.y) * 8 + l.z);
    const uint word = (uint(nb) - pc.window_brick) * 16u + (slot >> 5u);
    const uint bit = slot & 31u;
    const uint m = masks[word];
    if ((m & (1u << bit)) == 0u) return -1;
    return int(word_base[word] + uint(bitCount(m & ((1u << bit) - 1u))));
}

ivec3 local_of_slot(uint slot) { return ivec3(int(slot >> 6u), int((slot >> 3u) & 7u), int(slot & 7u)); }

// Centroid of global voxel i (inside the window).
vec3 load3(uint i) {
    const uint j = 3u * (i - pc.window_voxel);
    return vec3(centroids[j], centroids[j + 1u], centroids[j + 2u]);
}

// This invocation's voxel (global), or 0xFFFFFFFF past the chunk's end.
uint chunk_voxel() {
    const uint v = pc.first_voxel + (pc.first_group + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
    return v < pc.voxel_count ? v : 0xFFFFFFFFu;
}
