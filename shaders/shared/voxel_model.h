// The environment-model kernels over the leaf-brick layout of the sparse grid (host::BrickLayout):
//   voxel_downsample.comp: one centroid per voxel (mean of its points, summed relative to the voxel corner) and the
//                          lowest station index of its points;
//   voxel_pca.comp:        PCA of the centroids in a sphere of voxel offsets → unoriented normal and surface variation;
//   voxel_orient.comp:     edge repair (weighted mean of the flat neighbours' normals whose planes hold the voxel)
//                          and orientation toward the voxel's scanner;
//   voxel_classify.comp:   walk flag = normal within the slope limit of +Z.
// One invocation per voxel; the workgroup size is specialization constant 0. Arrays of 3-vectors are float[3·n].
#ifndef WS_SHADERS_SHARED_VOXEL_MODEL_H
#define WS_SHADERS_SHARED_VOXEL_MODEL_H

#include "shaders/shared/types.h"

WS_BEGIN_NAMESPACE

WS_CONST uint VOXEL_NO_STATION = 0xFFFFu; ///< host::NO_STATION
WS_CONST uint VOXEL_WORKGROUP = 64u;
// Constants of both paths: the kernels and the CPU reference (host/model/normals.cpp, host/model/pca.h) use these.
/// cos 25°: the edge repair averages the candidates' normals within 25° of the chosen plane (wider blends stair
/// nosings).
WS_CONST float VOXEL_REPAIR_COS = 0.906f;
/// ε of the edge-repair weights 1 / (σ + ε)²: about σ of a plane with millimetre noise.
WS_CONST float VOXEL_REPAIR_EPS = 1e-3f;
/// Least λmid − λmin of the unit trace for a defined normal (an isotropic blob or a thick line has no plane).
WS_CONST float VOXEL_MIN_SEPARATION = 0.01f;
/// σ weight of the plane choice, 1 / 0.2: σ = 0.2 is worth a plane distance τ (planes: σ < 10⁻³).
WS_CONST float VOXEL_REPAIR_FLATNESS = 5.0f;

struct VoxelDownsamplePush {
    uint voxel_count; ///< voxels in this chunk
    uint first_group; ///< dispatch splitting
    float voxel_size; ///< metres
    uint pad0;
};
WS_CHECK_LAYOUT(VoxelDownsamplePush, 16, 4)
WS_CHECK_OFFSET(VoxelDownsamplePush, voxel_count, 0)
WS_CHECK_OFFSET(VoxelDownsamplePush, first_group, 4)
WS_CHECK_OFFSET(VoxelDownsamplePush, voxel_size, 8)
WS_CHECK_OFFSET(VoxelDownsamplePush, pad0, 12)
WS_CONST uint DOWNSAMPLE_BINDING_POSITIONS = 0u; ///< float[3·points], local metres, grouped by voxel
WS_CONST uint DOWNSAMPLE_BINDING_START = 1u;     ///< uint[voxels + 1], first point of each voxel (chunk-relative)
WS_CONST uint DOWNSAMPLE_BINDING_COORDS = 2u;    ///< int[3·voxels], voxel coordinates
WS_CONST uint DOWNSAMPLE_BINDING_STATIONS = 3u;  ///< uint[points], station of each point (VOXEL_NO_STATION: none)
WS_CONST uint DOWNSAMPLE_BINDING_CENTROIDS = 4u; ///< out float[3·voxels]
WS_CONST uint DOWNSAMPLE_BINDING_STATION = 5u;   ///< out uint[voxels]

// The normal kernels run over chunks of whole bricks when the arrays exceed one storage-buffer binding: every
// index in the data is global (voxel v, brick b), and each binding holds a window of its array, starting at the
// global index named here (gpu/kernels/voxel_model.cpp plans the chunks; all bases are 0 for one chunk).
struct VoxelNormalsPush {
    uint voxel_count;      ///< end (global, exclusive) of this chunk's voxels
    uint first_group;      ///< dispatch splitting, relative to first_voxel
    uint offset_count;     ///< the radius sphere: the first offset_count offsets (host::normalOffsets)
    uint inner_count;      ///< pca: the first inner_count offsets are the inner sphere (host::innerOffsetCount)
    uint min_neighbours;   ///< pca: fewer occupied neighbours leave the normal undefined
    float min_spread;      ///< pca: middle eigenvalue / trace below this is a line
    float tau;             ///< orient: plane distance (metres) for the edge repair, half a voxel
    uint scanner_count;    ///< orient: entries in the scanner buffer
    uint first_voxel;      ///< first voxel (global) of this chunk
    uint own_voxel;        ///< global voxel at element 0 of brick_slot, station and the outputs
    uint own_brick;        ///< global brick at element 0 of neighbours
    uint window_voxel;     ///< global voxel at element 0 of centroids (and of raw, variation as orient inputs)
    uint window_brick;     ///< global brick at element 0 of masks and word_base
    float distance_weight; ///< orient: weight of the plane distance in the plane choice (1 / tau, or 0: flatness only)
    uint fill_undefined;   ///< orient: 1 = a voxel without a fit of its own takes its candidates' plane
    uint wide_count;       ///< pca: offsets up to here are the wide fallback sphere (host::normalOffsets)
};
WS_CHECK_LAYOUT(VoxelNormalsPush, 64, 4)
WS_CHECK_OFFSET(VoxelNormalsPush, voxel_count, 0)
WS_CHECK_OFFSET(VoxelNormalsPush, first_group, 4)
WS_CHECK_OFFSET(VoxelNormalsPush, offset_count, 8)
WS_CHECK_OFFSET(VoxelNormalsPush, inner_count, 12)
WS_CHECK_OFFSET(VoxelNormalsPush, min_neighbours, 16)
WS_CHECK_OFFSET(VoxelNormalsPush, min_spread, 20)
WS_CHECK_OFFSET(VoxelNormalsPush, tau, 24)
WS_CHECK_OFFSET(VoxelNormalsPush, scanner_count, 28)
WS_CHECK_OFFSET(VoxelNormalsPush, first_voxel, 32)
WS_CHECK_OFFSET(VoxelNormalsPush, own_voxel, 36)
WS_CHECK_OFFSET(VoxelNormalsPush, own_brick, 40)
WS_CHECK_OFFSET(VoxelNormalsPush, window_voxel, 44)
WS_CHECK_OFFSET(VoxelNormalsPush, window_brick, 48)
WS_CHECK_OFFSET(VoxelNormalsPush, distance_weight, 52)
WS_CHECK_OFFSET(VoxelNormalsPush, fill_undefined, 56)
WS_CHECK_OFFSET(VoxelNormalsPush, wide_count, 60)
WS_CONST uint NORMALS_BINDING_CENTROIDS = 0u;       ///< float[3·voxels]
WS_CONST uint NORMALS_BINDING_MASKS = 1u;           ///< uint[16·bricks]
WS_CONST uint NORMALS_BINDING_WORD_BASE = 2u;       ///< uint[16·bricks]
WS_CONST uint NORMALS_BINDING_NEIGHBOURS = 3u;      ///< int[27·bricks]
WS_CONST uint NORMALS_BINDING_BRICK_SLOT = 4u;      ///< uint[voxels]: brick << 9 | slot
WS_CONST uint NORMALS_BINDING_RAW = 5u;             ///< pca out (own) / orient in (window): float[3·voxels]
WS_CONST uint NORMALS_BINDING_VARIATION = 6u;       ///< pca out (own) / orient in (window): float[voxels], 1 = none
WS_CONST uint NORMALS_BINDING_STATION = 7u;         ///< orient: uint[voxels]
WS_CONST uint NORMALS_BINDING_SCANNERS = 8u;        ///< orient: vec4[scanners], local metres
WS_CONST uint NORMALS_BINDING_NORMALS = 9u;         ///< orient out: float[3·voxels]
WS_CONST uint NORMALS_PCA_BINDING_OFFSETS = 7u;     ///< pca: ivec4[offset_count], the sphere of voxel offsets
WS_CONST uint NORMALS_ORIENT_BINDING_OFFSETS = 10u; ///< orient: the same offsets (host::sphereOffsets order)

struct VoxelClassifyPush { // bindings hold this chunk's voxels only
    uint voxel_count;
    uint first_group;
    float cos_max_slope;
    uint pad0;
};
WS_CHECK_LAYOUT(VoxelClassifyPush, 16, 4)
WS_CHECK_OFFSET(VoxelClassifyPush, voxel_count, 0)
WS_CHECK_OFFSET(VoxelClassifyPush, first_group, 4)
WS_CHECK_OFFSET(VoxelClassifyPush, cos_max_slope, 8)
WS_CHECK_OFFSET(VoxelClassifyPush, pad0, 12)
WS_CONST uint CLASSIFY_BINDING_NORMALS = 0u; ///< float[3·voxels]
WS_CONST uint CLASSIFY_BINDING_WALK = 1u;    ///< out uint[voxels], 1 = walk

WS_END_NAMESPACE

#endif
