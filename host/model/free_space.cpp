// Step 3 of stage "normals" for the voxels without a scanner position: the free-space rule (model_build.h). A ray
// along ±n from the voxel's centroid, sampled every half voxel from two voxels out up to freeSpaceReach, ends at the
// first sample whose voxel or one of its four neighbours across the ray's major axis is occupied (a ray five voxels
// thick, so that a one-voxel hole in a sparsely sampled surface does not let it through), or gives 0 where it leaves
// the grid's bounding box or reaches nothing.
//
// orientByFreeSpaceReference marches it as written: at every sample, five voxel lookups. That is about 1,600 lookups
// for a 10 m ray and made an occupancy-map export (no scanner positions) cost 20× more per voxel than a scan. The
// pipeline's orientByFreeSpace gives the same normals bit for bit from cross-dilated occupancy masks: per brick and
// major axis, 512 bits set where the voxel or one of its four cross neighbours is occupied, and a byte telling which
// of the brick's eight 4³ quarters holds any. A sample is then one bit test, and a quarter with nothing set is crossed
// at once: the samples well inside it are stepped over (sample k lies 2 + k / 2 voxels out, computed, not summed, so
// that stepping over them leaves every returned distance the reference's). An empty brick is crossed with the largest
// cube of empty bricks that has it at a corner and extends toward the ray's octant (per major axis and octant, in a
// dense array over the voxel box, which also replaces the hash lookup of the brick): a ray leaving a floor crosses the
// room to the ceiling in one or two steps instead of one per brick. No step goes past the voxel box, where the
// reference stops with 0. A sample's voxel is the floor of its coordinate times 1 / h unless that product lies within
// a rounding bound of an integer, where the quotient decides: the voxel SparseGrid::voxelOf gives, without its three
// divisions. After a bit test that found nothing, the voxels ahead of the sample's along the major axis that hold no
// set bit (within the brick) form an empty column: the ray crosses it in one step, as it crosses an empty quarter,
// until it leaves the column sideways or reaches its first set bit (a floor's or a wall's near-axial normal leaves its
// own surface's quarter in one step instead of a bit test per half voxel). Where the CPU has AVX2, a ray running beside
// a surface (a bit test found nothing, so the next samples are likely bit tests too) computes the voxels of its next
// four samples at once, each by the same float operations.
#include "model/model_build.h"

#include <tbb/parallel_for.h>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define WALKSCAN_FREE_SPACE_AVX2 1
#include <immintrin.h>
#else
#define WALKSCAN_FREE_SPACE_AVX2 0
#endif

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <glm/vector_relational.hpp>
#include <vector>

namespace host {

namespace {

struct RaySetup {
    glm::ivec3 self;
    int major;
    glm::ivec3 e1{0}, e2{0};
};

// self: the voxel of the ray's start (SparseGrid::voxelOf).
RaySetup raySetup(glm::ivec3 self, const glm::dvec3& dir) {
    RaySetup s;
    s.self = self;
    const glm::dvec3 a = glm::abs(dir);
    s.major = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
    s.e1[(s.major + 1) % 3] = 1;
    s.e2[(s.major + 2) % 3] = 1;
    return s;
}

void voxelBounds(const SparseGrid& grid, glm::ivec3& lo, glm::ivec3& hi) {
    lo = glm::ivec3(INT32_MAX);
    hi = glm::ivec3(INT32_MIN);
    for (const auto& v : grid.voxels) {
        lo = glm::min(lo, v);
        hi = glm::max(hi, v);
    }
}

bool outside(glm::ivec3 v, glm::ivec3 lo, glm::ivec3 hi) {
    return glm::any(glm::lessThan(v, lo - 1)) || glm::any(glm::greaterThan(v, hi + 1));
}

// The ray's sample k, metres from its start: two voxels out, then every half voxel.
double sampleAt(double h, int64_t k) {
    return 2 * h + 0.5 * h * double(k);
}

double freeDistanceReference(const SparseGrid& g, glm::ivec3 lo, glm::ivec3 hi, const glm::vec3& p, glm::dvec3 dir,
                             double reach) {
    const double h = g.voxelSize;
    const RaySetup s = raySetup(g.voxelOf(p), dir);
    for (int64_t k = 0;; ++k) {
        const double t = sampleAt(h, k);
        if (t > reach) break;
        const glm::ivec3 v = g.voxelOf(glm::vec3(glm::dvec3(p) + dir * t));
        if (outside(v, lo, hi)) return 0;
        if (v == s.self) continue;
        for (const glm::ivec3& d : {glm::ivec3(0), s.e1, -s.e1, s.e2, -s.e2})
            if (g.bricks.voxelAt(v + d) != EMPTY_SLOT) return t;
    }
    return 0;
}

// One brick's occupancy as eight words: word x, byte y, bit z (the slot order (x·8 + y)·8 + z).
using BrickBits = std::array<uint64_t, 8>;

BrickBits occupancy(const BrickTable& t, int32_t brick) {
    BrickBits out{};
    const int32_t* slots = t.brickSlots(brick);
    for (int s = 0; s < BRICK_VOXELS; ++s)
        if (slots[s] != EMPTY_SLOT) out[size_t(s >> 6)] |= uint64_t(1) << (s & 63);
    return out;
}

constexpr uint64_t LOW_BITS = 0x0101010101010101ull;  // z = 0 of every byte
constexpr uint64_t HIGH_BITS = 0x8080808080808080ull; // z = 7

// The occupancy of the neighbour voxel one step along +axis (toward = +1) or −axis (toward = −1), as seen from each
// voxel of brick `here`, with the next brick `next` (along that direction) supplying the face voxels.
BrickBits shifted(const BrickBits& here, const BrickBits& next, int axis, int toward) {
    BrickBits out{};
    for (size_t x = 0; x < 8; ++x) {
        const uint64_t w = here[x];
        if (axis == 0) {
            if (toward > 0)
                out[x] = x < 7 ? here[x + 1] : next[0];
            else
                out[x] = x > 0 ? here[x - 1] : next[7];
        } else if (axis == 1) {
            out[x] = toward > 0 ? (w >> 8) | (next[x] << 56) : (w << 8) | (next[x] >> 56);
        } else {
            out[x] = toward > 0 ? ((w >> 1) & ~HIGH_BITS) | ((next[x] & LOW_BITS) << 7)
                                : ((w << 1) & ~LOW_BITS) | ((next[x] & HIGH_BITS) >> 7);
        }
    }
    return out;
}

// Which 4³ quarter of a brick holds any set bit: bit (x / 4) · 4 + (y / 4) · 2 + z / 4.
uint8_t quarters(const BrickBits& m) {
    uint8_t out = 0;
    for (int qx = 0; qx < 2; ++qx) {
        const uint64_t w = m[size_t(4 * qx)] | m[size_t(4 * qx + 1)] | m[size_t(4 * qx + 2)] | m[size_t(4 * qx + 3)];
        for (int qy = 0; qy < 2; ++qy)
            for (int qz = 0; qz < 2; ++qz) {
                const uint64_t sel = (0xFFFFFFFFull << (32 * qy)) & (0x0F0F0F0F0F0F0F0Full << (4 * qz));
                if (w & sel) out |= uint8_t(1 << (qx * 4 + qy * 2 + qz));
            }
    }
    return out;
}

// Per major axis m, the bricks whose cross-dilated mask is not empty: for each, bit (x, y, z) is set where voxel
// (x, y, z) of the brick or one of its neighbours ±e1, ±e2 across m is occupied.
struct CrossMasks {
    BrickIndex index[3];
    std::vector<BrickBits> masks[3];
    std::vector<uint8_t> quarters[3];  ///< per mask: quarters(mask)
    std::vector<glm::ivec3> bricks[3]; ///< per mask: its brick
};

// BrickTable::packBrick's key back to the brick: three 21-bit two's complement fields.
glm::ivec3 brickOfKey(uint64_t key) {
    const uint64_t mask = (uint64_t(1) << 21) - 1;
    auto field = [&](int shift) {
        const auto u = int32_t(uint32_t((key >> shift) & mask) << 11);
        return u >> 11;
    };
    return {field(42), field(21), field(0)};
}

CrossMasks crossMasks(const SparseGrid& grid) {
    CrossMasks out;
    const BrickTable& table = grid.bricks;
    const size_t nb = table.origins.size();
    std::vector<BrickBits> own(nb);
    tbb::parallel_for(size_t(0), nb, [&](size_t b) { own[b] = occupancy(table, int32_t(b)); });
    auto bitsOf = [&](glm::ivec3 brick) {
        const int32_t idx = table.findBrick(brick);
        return idx < 0 ? BrickBits{} : own[size_t(idx)];
    };
    for (int m = 0; m < 3; ++m) {
        const int c1 = (m + 1) % 3, c2 = (m + 2) % 3;
        std::vector<uint64_t> keys;
        keys.reserve(nb * 5);
        for (const glm::ivec3& o : table.origins) {
            const glm::ivec3 b = o >> BRICK_LOG2;
            keys.push_back(BrickTable::packBrick(b));
            for (const int c : {c1, c2})
                for (const int s : {-1, 1}) {
                    glm::ivec3 n = b;
                    n[c] += s;
                    keys.push_back(BrickTable::packBrick(n));
                }
        }
        std::sort(keys.begin(), keys.end());
        keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
        std::vector<BrickBits> masks(keys.size());
        std::vector<char> nonEmpty(keys.size(), 0);
        tbb::parallel_for(size_t(0), keys.size(), [&](size_t k) {
            const glm::ivec3 b = brickOfKey(keys[k]);
            BrickBits d = bitsOf(b);
            for (const int c : {c1, c2})
                for (const int s : {-1, 1}) {
                    glm::ivec3 n = b;
                    n[c] += s;
                    const BrickBits sh = shifted(bitsOf(b), bitsOf(n), c, s);
                    for (size_t x = 0; x < 8; ++x) d[x] |= sh[x];
                }
            masks[k] = d;
            nonEmpty[k] = std::any_of(d.begin(), d.end(), [](uint64_t w) { return w != 0; });
        });
        size_t kept = 0;
        for (size_t k = 0; k < keys.size(); ++k) kept += nonEmpty[k] != 0;
        out.index[m].reset(kept);
        out.masks[m].reserve(kept);
        out.quarters[m].reserve(kept);
        for (size_t k = 0; k < keys.size(); ++k) {
            if (!nonEmpty[k]) continue;
            out.index[m].insert(keys[k], int32_t(out.masks[m].size()));
            out.masks[m].push_back(masks[k]);
            out.quarters[m].push_back(quarters(masks[k]));
            out.bricks[m].push_back(brickOfKey(keys[k]));
        }
    }
    return out;
}

// The largest empty cube BrickField records, in bricks along each axis.
constexpr int MAX_EMPTY_CUBE = 255;

// One major axis's masks over the bricks of the voxel box [lo − 1, hi + 1] (every voxel a sample can be looked up at),
// as a dense array: the mask's index (−1: empty) and, per octant of directions, the side in bricks of the largest
// cube of empty bricks that has this brick at its corner and extends toward that octant (0 where it has a mask). A
// ray in an empty brick steps over that cube at once whatever lies behind it. Where the box holds far more bricks than
// the scan (a sparse cloud over a wide area), the hash index answers instead and every empty cube is one brick.
struct BrickField {
    const CrossMasks* cm = nullptr;
    int axis = 0;
    bool dense = false;
    glm::ivec3 origin{0}, dim{0};
    std::vector<int32_t> slot;
    std::vector<std::array<uint8_t, 8>> cube; ///< octant (x < 0) · 4 + (y < 0) · 2 + (z < 0)

    size_t cell(glm::ivec3 b) const {
        const glm::ivec3 c = b - origin;
        return (size_t(c.x) * size_t(dim.y) + size_t(c.y)) * size_t(dim.z) + size_t(c.z);
    }
    // The mask index of brick b (inside the box) and the empty cube toward `octant` (0 where it has a mask).
    int32_t find(glm::ivec3 b, int octant, int& side) const {
        if (dense) {
            const size_t c = cell(b);
            side = cube[c][size_t(octant)];
            return slot[c];
        }
        const int32_t idx = cm->index[axis].find(BrickTable::packBrick(b));
        side = idx < 0 ? 1 : 0;
        return idx;
    }
};

BrickField brickField(const CrossMasks& cm, int axis, glm::ivec3 lo, glm::ivec3 hi) {
    BrickField f;
    f.cm = &cm;
    f.axis = axis;
    f.origin = (lo - 1) >> BRICK_LOG2;
    f.dim = ((hi + 1) >> BRICK_LOG2) - f.origin + 1;
    const double cells = double(f.dim.x) * double(f.dim.y) * double(f.dim.z);
    if (cells > 8 * double(cm.masks[axis].size()) + 65536) return f;
    f.dense = true;
    f.slot.assign(size_t(cells), -1);
    f.cube.assign(size_t(cells), {});
    for (size_t i = 0; i < cm.bricks[axis].size(); ++i) {
        const glm::ivec3 b = cm.bricks[axis][i];
        if (glm::any(glm::lessThan(b, f.origin)) || glm::any(glm::greaterThanEqual(b, f.origin + f.dim))) continue;
        f.slot[f.cell(b)] = int32_t(i);
    }
    // The largest empty cube at a corner: one more than the smallest of its seven neighbours' toward the octant
    // (outside the box nothing is set).
    const glm::ivec3 n = f.dim;
    tbb::parallel_for(0, 8, [&](int o) {
        const glm::ivec3 s(o & 4 ? -1 : 1, o & 2 ? -1 : 1, o & 1 ? -1 : 1);
        auto sideAt = [&](glm::ivec3 c) -> int {
            if (glm::any(glm::lessThan(c, glm::ivec3(0))) || glm::any(glm::greaterThanEqual(c, n)))
                return MAX_EMPTY_CUBE;
            return f.cube[(size_t(c.x) * size_t(n.y) + size_t(c.y)) * size_t(n.z) + size_t(c.z)][size_t(o)];
        };
        for (int i = 0; i < n.x; ++i)
            for (int j = 0; j < n.y; ++j)
                for (int k = 0; k < n.z; ++k) {
                    // visit the cells from the octant's far side back
                    const glm::ivec3 c(s.x > 0 ? n.x - 1 - i : i, s.y > 0 ? n.y - 1 - j : j, s.z > 0 ? n.z - 1 - k : k);
                    const size_t at = (size_t(c.x) * size_t(n.y) + size_t(c.y)) * size_t(n.z) + size_t(c.z);
                    if (f.slot[at] >= 0) continue; // 0
                    int m = MAX_EMPTY_CUBE - 1;
                    for (int d = 1; d < 8; ++d)
                        m = std::min(m, sideAt(c + glm::ivec3(d & 4 ? s.x : 0, d & 2 ? s.y : 0, d & 1 ? s.z : 0)));
                    f.cube[at][size_t(o)] = uint8_t(m + 1);
                }
    });
    return f;
}

// The ray parameter (metres) at which the ray q0 + dir · t / h (voxel units) leaves the box of `size` voxels at
// `origin`, shrunk by `eps` voxels on every side: the samples before it lie inside the box whatever the float
// rounding of their positions. hOverDir is h / dir per axis: its product rounds twice where a division rounded once,
// a relative 1e-16 of the parameter, some 1e-13 voxels at the largest box, far inside the eps margin (1e-3 voxels).
double boxExit(glm::ivec3 origin, glm::ivec3 size, const glm::dvec3& q0, const glm::dvec3& dir,
               const glm::dvec3& hOverDir, double eps) {
    double t = INFINITY;
    for (int i = 0; i < 3; ++i) {
        if (dir[i] == 0) continue;
        const double face = dir[i] > 0 ? double(origin[i] + size[i]) - eps : double(origin[i]) + eps;
        t = std::min(t, (face - q0[i]) * hOverDir[i]);
    }
    return t;
}

// The voxels after l (a voxel of the brick) along axis m, toward +m (up) or −m, that the brick's mask leaves unset
// before its first set bit or the brick's face.
int emptyRun(const BrickBits& mask, glm::ivec3 l, int m, bool up) {
    unsigned col = 0; // bit i: the voxel at i along m
    if (m == 2) {
        col = unsigned(mask[size_t(l.x)] >> (l.y * 8)) & 0xFFu;
    } else if (m == 1) {
        const uint64_t w = mask[size_t(l.x)] >> l.z;
        for (int i = 0; i < 8; ++i) col |= unsigned((w >> (8 * i)) & 1) << i;
    } else {
        const int bit = l.y * 8 + l.z;
        for (int i = 0; i < 8; ++i) col |= unsigned((mask[size_t(i)] >> bit) & 1) << i;
    }
    const int at = l[m];
    if (up) {
        const unsigned ahead = col >> (at + 1);
        return ahead ? std::countr_zero(ahead) : 7 - at;
    }
    const unsigned behind = (col << (8 - at)) & 0xFFu; // bit 7: the voxel at − 1
    return behind ? std::countl_zero(uint8_t(behind)) : at;
}

// The shortest empty column (voxels after the sample's) stepped over rather than bit-tested: any. A floor of 3 gave the
// same CPU time on the office lattice, so none is tuned.
constexpr int MIN_COLUMN_RUN = 1;

// What every ray of one orientation pass shares.
struct RayContext {
    const CrossMasks* cm;
    const BrickField* fields; ///< per major axis
    glm::ivec3 lo, hi;
    double eps;
    double tol; ///< a quotient within this of an integer is divided exactly (see cellOf)
};

// The samples whose voxels are computed at once (SAMPLE_BATCH where the CPU has AVX2, else one).
constexpr int SAMPLE_BATCH = 4;

#if WALKSCAN_FREE_SPACE_AVX2
bool batchedSamples() {
    static const bool avx2 = __builtin_cpu_supports("avx2");
    return avx2;
}

// The voxels of samples k … k + 3 of the ray p + dir · t (cell[j]: sample k + j), each axis the float operations of
// freeDistance's sample and cellOf in their order, four samples to a vector (no FMA: the scalar path rounds the product
// and the sum apart). Returns the lanes (bit j) whose quotient lies within tol of an integer or beyond 1e9, where
// cellOf divides instead: the caller computes those one by one.
__attribute__((target("avx2"))) unsigned sampleCellsAvx2(const glm::vec3& p, const glm::dvec3& dir,
                                                         const glm::dvec3& corner, double h, double invH, double tol,
                                                         int64_t k, glm::ivec3 cell[SAMPLE_BATCH]) {
    const __m256d kd = _mm256_add_pd(_mm256_set1_pd(double(k)), _mm256_set_pd(3, 2, 1, 0)); // exact below 2^53
    const __m256d t = _mm256_add_pd(_mm256_set1_pd(2 * h), _mm256_mul_pd(_mm256_set1_pd(0.5 * h), kd)); // sampleAt
    const __m256d sign = _mm256_set1_pd(-0.0), one = _mm256_set1_pd(1.0), tolv = _mm256_set1_pd(tol);
    __m256d bad = _mm256_setzero_pd();
    alignas(16) int32_t c[3][4];
    for (int i = 0; i < 3; ++i) {
        const __m256d x = _mm256_add_pd(_mm256_set1_pd(double(p[i])), _mm256_mul_pd(_mm256_set1_pd(dir[i]), t));
        const __m256d xf = _mm256_cvtps_pd(_mm256_cvtpd_ps(x)); // the position rounded to float, as voxelOf's
        const __m256d qa = _mm256_mul_pd(_mm256_add_pd(xf, _mm256_set1_pd(corner[i])), _mm256_set1_pd(invH));
        const __m256d f = _mm256_floor_pd(qa);
        const __m256d frac = _mm256_sub_pd(qa, f);
        bad = _mm256_or_pd(bad, _mm256_cmp_pd(_mm256_andnot_pd(sign, qa), _mm256_set1_pd(1e9), _CMP_NLT_UQ));
        bad = _mm256_or_pd(bad, _mm256_cmp_pd(frac, tolv, _CMP_LT_OQ));
        bad = _mm256_or_pd(bad, _mm256_cmp_pd(_mm256_sub_pd(one, frac), tolv, _CMP_LT_OQ));
        _mm_store_si128(reinterpret_cast<__m128i*>(c[i]), _mm256_cvttpd_epi32(f));
    }
    for (int j = 0; j < SAMPLE_BATCH; ++j) cell[j] = glm::ivec3(c[0][j], c[1][j], c[2][j]);
    return unsigned(_mm256_movemask_pd(bad));
}
#endif

double freeDistance(const RayContext& rc, const SparseGrid& g, const glm::vec3& p, glm::dvec3 dir, double reach) {
    const double h = g.voxelSize, invH = 1 / h, invHalfH = 2 / h;
    const glm::dvec3 corner = g.cornerOffset();
    const glm::dvec3 q0 = (glm::dvec3(p) + corner) / h;
    const RaySetup s = raySetup(glm::ivec3(glm::floor(q0)), dir); // voxelOf(p): the same quotient, not computed twice
    const BrickField& field = rc.fields[s.major];
    const std::vector<BrickBits>& masks = rc.cm->masks[s.major];
    const std::vector<uint8_t>& summary = rc.cm->quarters[s.major];
    const glm::ivec3 lo = rc.lo, hi = rc.hi;
    // Past this the ray has left the box [lo − 1, hi + 1], where the reference stops with 0: no step goes past it.
    // h / dir once per ray (boxExit): a step over a box multiplies where it divided three times.
    glm::dvec3 hOverDir(0.0);
    for (int i = 0; i < 3; ++i)
        if (dir[i] != 0) hOverDir[i] = h / dir[i];
    double boxEnd = reach + h;
    for (int i = 0; i < 3; ++i) {
        if (dir[i] == 0) continue;
        const double face = dir[i] > 0 ? double(hi[i] + 2) - rc.eps : double(lo[i] - 1) + rc.eps;
        boxEnd = std::min(boxEnd, (face - q0[i]) * hOverDir[i]);
    }
    // floor((x + corner) / h) as SparseGrid::voxelOf computes it: the product by 1 / h is within tol of the quotient,
    // so its floor is the quotient's unless it lies within tol of an integer, where the quotient itself decides.
    auto cellOf = [&](double x, int i) {
        const double sum = x + corner[i];
        const double qa = sum * invH;
        if (!(std::abs(qa) < 1e9)) return int(std::floor(sum / h));
        int f = int(qa); // toward zero, then down
        f -= qa < double(f) ? 1 : 0;
        const double frac = qa - double(f);
        if (frac < rc.tol || 1 - frac < rc.tol) return int(std::floor(sum / h));
        return f;
    };
    // outside(v, lo, hi) as one unsigned comparison per axis
    const glm::ivec3 boxLo = lo - 1;
    const glm::uvec3 boxSpan(hi - lo + 2);
    auto beyond = [&](glm::ivec3 v) {
        const glm::uvec3 d(v - boxLo);
        return (d.x > boxSpan.x) | (d.y > boxSpan.y) | (d.z > boxSpan.z);
    };
    const int octant = (dir.x < 0 ? 4 : 0) + (dir.y < 0 ? 2 : 0) + (dir.z < 0 ? 1 : 0);
    glm::ivec3 brick(INT32_MIN);
    int32_t idx = -1;
    int side = 0;
    // Steps over the samples before the ray leaves the box and goes on at the first one past it: the box holds no
    // set bit, and a sample past it lies outside it (the box is convex).
    auto skipBox = [&](int64_t& k, glm::ivec3 origin, glm::ivec3 size) {
        const double exit = std::min(boxExit(origin, size, q0, dir, hOverDir, rc.eps), boxEnd);
        const int64_t here = k;
        const double ahead = (exit - 2 * h) * invHalfH; // the last sample before the exit, or the next after it
        k = ahead > double(here) ? int64_t(ahead) : here;
        while (k > here && sampleAt(h, k) >= exit) --k; // the last sample before the exit, whatever the rounding
    };
    // SparseGrid::voxelOf of sample k, with the sample's position rounded to float as there
    auto sampleCell = [&](int64_t k) {
        const glm::dvec3 x(glm::vec3(glm::dvec3(p) + dir * sampleAt(h, k)));
        return glm::ivec3(cellOf(x.x, 0), cellOf(x.y, 1), cellOf(x.z, 2));
    };
    // The voxels of samples [batchAt, batchEnd): after a bit test that found nothing (the ray runs beside a surface,
    // where the next samples are bit tests too) four at a time, else one (a step over a box may follow).
    glm::ivec3 cells[SAMPLE_BATCH];
    int64_t batchAt = 0, batchEnd = 0;
    bool beside = false;
#if WALKSCAN_FREE_SPACE_AVX2
    const bool batched = batchedSamples();
#else
    const bool batched = false;
#endif
    for (int64_t k = 0;; ++k) {
        const double t = sampleAt(h, k);
        if (t > reach) break;
        if (k >= batchEnd) {
            batchAt = k;
#if WALKSCAN_FREE_SPACE_AVX2
            if (batched && beside) {
                batchEnd = k + SAMPLE_BATCH;
                for (unsigned near = sampleCellsAvx2(p, dir, corner, h, invH, rc.tol, k, cells); near;
                     near &= near - 1) {
                    const int j = __builtin_ctz(near);
                    cells[j] = sampleCell(k + j);
                }
            }
#endif
            if (!(batched && beside)) {
                batchEnd = k + 1;
                cells[0] = sampleCell(k);
            }
        }
        const glm::ivec3 v = cells[k - batchAt];
        if (beyond(v)) return 0;
        if (v == s.self) continue;
        const glm::ivec3 b = v >> BRICK_LOG2;
        if (b != brick) {
            brick = b;
            idx = field.find(b, octant, side);
        }
        if (idx < 0) { // nothing occupied within a voxel across the axis in the empty cube ahead
            glm::ivec3 corner0 = b;
            for (int i = 0; i < 3; ++i)
                if (dir[i] < 0) corner0[i] -= side - 1;
            skipBox(k, corner0 * BRICK_DIM, glm::ivec3(side * BRICK_DIM));
            beside = false;
            continue;
        }
        const glm::ivec3 l = v & (BRICK_DIM - 1);
        const glm::ivec3 qtr = l >> 2;
        if (!((summary[size_t(idx)] >> (qtr.x * 4 + qtr.y * 2 + qtr.z)) & 1)) {
            skipBox(k, b * BRICK_DIM + qtr * 4, glm::ivec3(4));
            beside = false;
            continue;
        }
        const BrickBits& mask = masks[size_t(idx)];
        if ((mask[size_t(l.x)] >> (l.y * 8 + l.z)) & 1) return t;
        // The voxels after v along the major axis, within the brick, that hold no set bit: the ray stays in that
        // column of one voxel's cross-section until it leaves it sideways or reaches the first set bit. A ray near the
        // axis (a floor's or a wall's normal) crosses it in one step instead of a bit test per half voxel.
        const int run = emptyRun(mask, l, s.major, dir[s.major] > 0);
        if (run >= MIN_COLUMN_RUN) {
            glm::ivec3 origin = v, size(1);
            size[s.major] = run + 1;
            if (dir[s.major] < 0) origin[s.major] -= run;
            skipBox(k, origin, size);
            beside = false;
            continue;
        }
        beside = true;
    }
    return 0;
}

} // namespace

void orientByFreeSpaceReference(const NormalsConfig& cfg, const SparseGrid& grid, const Downsampled& pts,
                                std::vector<glm::vec3>& normals) {
    glm::ivec3 lo, hi;
    voxelBounds(grid, lo, hi);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, normals.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t v = r.begin(); v < r.end(); ++v) {
            if (pts.station[v] != NO_STATION || normals[v] == glm::vec3(0.f)) continue;
            const glm::dvec3 n(normals[v]);
            const double up = freeDistanceReference(grid, lo, hi, pts.centroids[v], n, cfg.freeSpaceReach);
            const double down = freeDistanceReference(grid, lo, hi, pts.centroids[v], -n, cfg.freeSpaceReach);
            if (down > up || (down == up && n.z < 0)) normals[v] = -normals[v];
        }
    });
}

void orientByFreeSpace(const NormalsConfig& cfg, const SparseGrid& grid, const Downsampled& pts,
                       std::vector<glm::vec3>& normals) {
    bool any = false;
    for (size_t v = 0; v < normals.size() && !any; ++v)
        any = pts.station[v] == NO_STATION && normals[v] != glm::vec3(0.f);
    if (!any) return; // every voxel oriented toward its scanner: no masks to build
    glm::ivec3 lo, hi;
    voxelBounds(grid, lo, hi);
    const CrossMasks cm = crossMasks(grid);
    // A sample's position is rounded to float in local metres: at most half an ulp of the largest coordinate, taken
    // four times over (the corner offset is below a voxel), plus a thousandth of a voxel.
    double extent = 2;
    for (int i = 0; i < 3; ++i) extent = std::max({extent, std::abs(double(lo[i])) + 2, std::abs(double(hi[i])) + 2});
    const double eps = 1e-3 + 4 * extent * std::ldexp(1.0, -24);
    // A sample's quotient is at most the extent plus the reach in voxels; the product by 1 / h is within 3.4e-16 of
    // it relative (three roundings), so 1e-15 of that bound separates the two floors with room to spare.
    const double tol = 1e-15 * (extent + cfg.freeSpaceReach / grid.voxelSize + 8);
    const BrickField fields[3] = {brickField(cm, 0, lo, hi), brickField(cm, 1, lo, hi), brickField(cm, 2, lo, hi)};
    const RayContext rc{&cm, fields, lo, hi, eps, tol};
    tbb::parallel_for(tbb::blocked_range<size_t>(0, normals.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t v = r.begin(); v < r.end(); ++v) {
            if (pts.station[v] != NO_STATION || normals[v] == glm::vec3(0.f)) continue;
            const glm::dvec3 n(normals[v]);
            const double up = freeDistance(rc, grid, pts.centroids[v], n, cfg.freeSpaceReach);
            const double down = freeDistance(rc, grid, pts.centroids[v], -n, cfg.freeSpaceReach);
            if (down > up || (down == up && n.z < 0)) normals[v] = -normals[v];
        }
    });
}

} // namespace host
