// Stage "icp" of the registration: point-to-plane ICP of a scan's samples against a target's samples and normals.
// Each step linearises the rotation about the matched source points' centroid (so a scan 10^3 m from its frame's
// origin is as well conditioned as one at 0) and weights the pairs by Huber's rule at a quarter of the match distance,
// so the walls a scan sees beyond the overlap, matched to the wrong side of a door, pull little.
#include "register/register.h"

#include "register/linalg.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace host {

namespace {

constexpr double DEG = M_PI / 180.0;
constexpr size_t BLOCK = 2048;      ///< source samples per parallel block (blocks are summed in order: deterministic)
constexpr double SHRINK = 0.7;      ///< the match distance shrinks by this factor per step down to endDistance
constexpr size_t MIN_PAIRS = 6;     ///< fewer pairs fix no pose
constexpr size_t SETTLE = 5;        ///< steps at the end distance over which a pose that goes nowhere has settled
constexpr float WALL_MAX_NZ = 0.3f; ///< a source sample with |n.z| below this is on a wall (IcpResult::wallOverlap)

struct Sums {
    std::array<double, 36> a{};
    std::array<double, 6> b{};
    double r2 = 0;
    size_t pairs = 0, wallPairs = 0;
    size_t paired = 0; ///< source samples with at least one pair (of several targets)
    glm::dvec3 sum{0.0};
};

} // namespace

IcpTarget::IcpTarget(std::vector<glm::dvec3> points, std::vector<glm::vec3> normals)
    : m_points(std::move(points)), m_normals(std::move(normals)) {
    const size_t n = m_points.size();
    std::vector<uint32_t> order(n);
    for (size_t i = 0; i < n; ++i) order[i] = uint32_t(i);
    m_axis.assign(n, 0);
    if (n > 0) m_lo = m_hi = m_points[0];
    for (const auto& q : m_points) m_lo = glm::min(m_lo, q), m_hi = glm::max(m_hi, q);
    build(order, 0, n);
    // The points and normals in tree order: a query walks memory in order.
    std::vector<glm::dvec3> p(n);
    std::vector<glm::vec3> nn(n);
    for (size_t i = 0; i < n; ++i) p[i] = m_points[order[i]], nn[i] = m_normals[order[i]];
    m_points = std::move(p);
    m_normals = std::move(nn);
}

void IcpTarget::build(std::vector<uint32_t>& order, size_t b, size_t e) {
    if (e - b <= LEAF) return;
    glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
    for (size_t i = b; i < e; ++i) lo = glm::min(lo, m_points[order[i]]), hi = glm::max(hi, m_points[order[i]]);
    const glm::dvec3 ext = hi - lo;
    const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
    const size_t m = (b + e) / 2;
    std::nth_element(order.begin() + long(b), order.begin() + long(m), order.begin() + long(e),
                     [&](uint32_t a, uint32_t c) { return m_points[a][axis] < m_points[c][axis]; });
    m_axis[m] = uint8_t(axis);
    build(order, b, m);
    build(order, m + 1, e);
}

void IcpTarget::search(size_t b, size_t e, const glm::dvec3& p, double& best2, int64_t& found) const {
    if (e - b <= LEAF) {
        for (size_t i = b; i < e; ++i) {
            const glm::dvec3 d = m_points[i] - p;
            const double d2 = glm::dot(d, d);
            if (d2 < best2) best2 = d2, found = int64_t(i);
        }
        return;
    }
    const size_t m = (b + e) / 2;
    const glm::dvec3 dm = m_points[m] - p;
    const double dm2 = glm::dot(dm, dm);
    if (dm2 < best2) best2 = dm2, found = int64_t(m);
    const double d = p[m_axis[m]] - m_points[m][m_axis[m]];
    if (d < 0) {
        search(b, m, p, best2, found);
        if (d * d < best2) search(m + 1, e, p, best2, found);
    } else {
        search(m + 1, e, p, best2, found);
        if (d * d < best2) search(b, m, p, best2, found);
    }
}

int64_t IcpTarget::nearest(const glm::dvec3& p, double maxDistance) const {
    double best2 = maxDistance * maxDistance;
    int64_t found = -1;
    // A query farther from the points' box than maxDistance finds nothing: no walk down the tree (in the joint steps
    // and the yaws' ICP against every other station, most samples lie beyond most stations' boxes).
    const glm::dvec3 out = glm::max(glm::dvec3(0.0), glm::max(m_lo - p, p - m_hi));
    if (glm::dot(out, out) >= best2) return -1;
    search(0, m_points.size(), p, best2, found);
    return found;
}

void IcpTarget::gather(size_t b, size_t e, const glm::dvec3& p, double r2, std::vector<uint32_t>& out) const {
    if (e - b <= LEAF) {
        for (size_t i = b; i < e; ++i) {
            const glm::dvec3 d = m_points[i] - p;
            if (glm::dot(d, d) <= r2) out.push_back(uint32_t(i));
        }
        return;
    }
    const size_t m = (b + e) / 2;
    const glm::dvec3 dm = m_points[m] - p;
    if (glm::dot(dm, dm) <= r2) out.push_back(uint32_t(m));
    const double d = p[m_axis[m]] - m_points[m][m_axis[m]];
    if (d < 0 || d * d <= r2) gather(b, m, p, r2, out);
    if (d >= 0 || d * d <= r2) gather(m + 1, e, p, r2, out);
}

void IcpTarget::within(const glm::dvec3& p, double radius, std::vector<uint32_t>& out) const {
    gather(0, m_points.size(), p, radius * radius, out);
}

IcpResult icpPointToPlane(const IcpConfig& cfg, const IcpTarget& target, const std::vector<glm::dvec3>& sourcePoints,
                          const std::vector<glm::vec3>& sourceNormals, const glm::dmat4& initial) {
    return icpPointToPlane(cfg, std::vector<PosedTarget>{{&target, glm::dmat4(1.0)}}, sourcePoints, sourceNormals,
                           initial);
}

IcpResult icpPointToPlane(const IcpConfig& cfg, const std::vector<PosedTarget>& targets,
                          const std::vector<glm::dvec3>& sourcePoints, const std::vector<glm::vec3>& sourceNormals,
                          const glm::dmat4& initial) {
    std::vector<glm::dmat4> inverse;
    for (const auto& t : targets) inverse.push_back(glm::inverse(t.pose));
    const double cosMax = std::cos(cfg.maxNormalAngleDeg * DEG);
    const size_t n = sourcePoints.size(), blocks = (n + BLOCK - 1) / BLOCK;
    IcpResult out;
    out.transform = initial;
    double dist = std::max(cfg.startDistance, cfg.endDistance);

    // One pass over the pairs at distance d: the normal equations about `centre` (target frame), or only the residual
    // statistics when `centre` is null.
    auto accumulate = [&](double d, const glm::dvec3* centre, double reach) {
        std::vector<Sums> parts(blocks);
        const glm::dmat3 rot(out.transform);
        const double huber = d / 4;
        tbb::parallel_for(size_t(0), blocks, [&](size_t blk) {
            Sums& s = parts[blk];
            for (size_t i = blk * BLOCK; i < std::min(n, (blk + 1) * BLOCK); ++i) {
                const glm::dvec3 q = reg::apply(out.transform, sourcePoints[i]);
                bool paired = false;
                for (size_t k = 0; k < targets.size(); ++k) {
                    const IcpTarget& target = *targets[k].target;
                    const int64_t j = target.nearest(reg::apply(inverse[k], q), d + reach);
                    if (j < 0) continue;
                    const glm::dvec3 nt = glm::dmat3(targets[k].pose) * glm::dvec3(target.normals()[size_t(j)]);
                    // Oriented normals: the two faces of a wall, seen from its two rooms, never pair.
                    if (glm::dot(rot * glm::dvec3(sourceNormals[i]), nt) < cosMax) continue;
                    const glm::dvec3 off = q - reg::apply(targets[k].pose, target.points()[size_t(j)]);
                    const double r = glm::dot(off, nt);
                    // Beyond the match distance (within planeReach more) only on the target's plane.
                    if (glm::dot(off, off) > d * d && std::fabs(r) > d / 2) continue;
                    s.r2 += r * r;
                    ++s.pairs;
                    if (!paired) {
                        paired = true;
                        ++s.paired;
                        if (std::fabs(sourceNormals[i].z) < WALL_MAX_NZ) ++s.wallPairs;
                    }
                    s.sum += q;
                    if (!centre) continue;
                    const double w = std::fabs(r) <= huber ? 1.0 : huber / std::fabs(r);
                    const glm::dvec3 u = glm::cross(q - *centre, nt);
                    const double jac[6] = {u.x, u.y, u.z, nt.x, nt.y, nt.z};
                    for (int a = 0; a < 6; ++a) {
                        s.b[size_t(a)] -= w * jac[a] * r;
                        for (int b = 0; b <= a; ++b) s.a[size_t(6 * a + b)] += w * jac[a] * jac[b];
                    }
                }
            }
        });
        Sums total;
        for (const auto& p : parts) {
            for (size_t k = 0; k < 36; ++k) total.a[k] += p.a[k];
            for (size_t k = 0; k < 6; ++k) total.b[k] += p.b[k];
            total.r2 += p.r2;
            total.pairs += p.pairs;
            total.paired += p.paired;
            total.wallPairs += p.wallPairs;
            total.sum += p.sum;
        }
        for (int a = 0; a < 6; ++a)
            for (int b = a + 1; b < 6; ++b) total.a[size_t(6 * a + b)] = total.a[size_t(6 * b + a)];
        return total;
    };

    glm::dvec3 centre(0.0);
    for (const auto& p : sourcePoints) centre += p;
    centre = reg::apply(out.transform, n ? centre / double(n) : centre);
    std::vector<glm::dmat4> settled; // the poses after each step at the end distance
    for (int it = 0; it < cfg.maxIterations; ++it) {
        out.iterations = it + 1;
        const Sums s = accumulate(dist, &centre, 0.0);
        if (s.pairs < MIN_PAIRS) break;
        std::array<double, 6> x{};
        std::array<double, 36> a = s.a;
        std::array<double, 6> b = s.b;
        // Locked rotation axes: their rows and columns replaced by the identity, their steps 0.
        for (int k = 0; k < 3; ++k) {
            if (!(k < 2 ? cfg.lockTilt || cfg.lockYaw : cfg.lockYaw)) continue;
            for (int c = 0; c < 6; ++c) a[size_t(6 * k + c)] = a[size_t(6 * c + k)] = 0;
            a[size_t(7 * k)] = 1, b[size_t(k)] = 0;
        }
        for (int k = 3; k < 6; ++k) {
            if (!(k < 5 ? cfg.lockPlan : cfg.lockHeight)) continue;
            for (int c = 0; c < 6; ++c) a[size_t(6 * k + c)] = a[size_t(6 * c + k)] = 0;
            a[size_t(7 * k)] = 1, b[size_t(k)] = 0;
        }
        if (!reg::solve6(a, b, x)) break;
        const glm::dvec3 w(x[0], x[1], x[2]), t(x[3], x[4], x[5]);
        const glm::dmat3 r = reg::rotationOf(w);
        // q ↦ centre + r (q − centre) + t, applied after the current transform.
        out.transform = reg::rigid(r, centre - r * centre + t) * out.transform;
        centre = s.sum / double(s.pairs);
        const bool small = glm::length(w) < cfg.convergedRotationDeg * DEG && glm::length(t) < cfg.convergedTranslation;
        if (small && dist <= cfg.endDistance) {
            out.converged = true;
            break;
        }
        // Settled: at the end distance the pairs on its edge may come and go with each step (a sparse scan's samples
        // lie about one match distance apart), so the steps need not shrink, but the pose no longer goes anywhere:
        // over the last SETTLE steps it moved less than ten times the limits of one step.
        if (dist <= cfg.endDistance) {
            settled.push_back(out.transform);
            if (settled.size() > SETTLE) {
                const glm::dmat4 net = out.transform * glm::inverse(settled[settled.size() - 1 - SETTLE]);
                if (glm::length(reg::apply(net, centre) - centre) < 10 * cfg.convergedTranslation &&
                    reg::rotationAngleDeg(glm::dmat3(net)) < 10 * cfg.convergedRotationDeg) {
                    out.converged = true;
                    break;
                }
            }
        }
        // Shrink when the step no longer moves much at this distance (a tenth of it), or every step once close.
        if (glm::length(t) < 0.1 * dist || glm::length(w) < 0.1 * DEG) dist = std::max(cfg.endDistance, dist * SHRINK);
    }
    // The figures at the scans' own spacing (planeReach); the steps above without it, whose pairs on the far side of
    // the match distance come and go with each step and would keep the ICP from settling.
    const Sums fin = accumulate(cfg.endDistance, &centre, cfg.planeReach);
    // How well the pairs pin the translation: the smallest eigenvalue of Σ w n nᵀ per pair (1/3 for normals spread
    // evenly over three axes, 0 along a corridor whose walls all run one way).
    if (fin.pairs > 0) {
        std::array<double, 9> att{};
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) att[size_t(3 * r + c)] = fin.a[size_t(6 * (3 + r) + 3 + c)];
        const glm::dvec3 v = reg::smallestEigenvector(att);
        double q = 0;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) q += v[r] * att[size_t(3 * r + c)] * v[c];
        out.constraint = q / double(fin.pairs);
    }
    out.pairs = fin.pairs;
    out.overlap = n ? double(fin.paired) / double(n) : 0.0;
    size_t walls = 0;
    for (const auto& nn : sourceNormals) walls += std::fabs(nn.z) < WALL_MAX_NZ;
    out.wallOverlap = walls ? double(fin.wallPairs) / double(walls) : 0.0;
    out.rms = fin.pairs ? std::sqrt(fin.r2 / double(fin.pairs)) : 0.0;
    return out;
}

} // namespace host
