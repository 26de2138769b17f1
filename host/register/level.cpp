// Stage "register: level": gravity from the dominant floor normal. A histogram of the near-vertical normals finds the
// peak; the samples within a band of it are grouped by height (one group per floor, ceiling or tabletop), each group
// centred on its own mean, and one PCA of all of them gives the common normal. The mean of the normals alone would
// carry the PCA noise of every voxel (about 1° each); the planes' point positions pin the normal far better.
#include "register/register.h"

#include "register/linalg.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

namespace host {

namespace {

constexpr double DEG = M_PI / 180.0;
constexpr double PLANE_SLAB = 0.1; ///< metres: samples of one horizontal plane group within this height bin
constexpr size_t MIN_GROUP = 20;   ///< samples for a height group to count as a plane

/// The up-pointing copy of n.
glm::dvec3 up(const glm::vec3& n) {
    return n.z < 0 ? -glm::dvec3(n) : glm::dvec3(n);
}

} // namespace

Result<Levelling> levelScan(const LevelConfig& cfg, const ScanSample& scan) {
    if (!(cfg.maxTiltDeg > 0 && cfg.maxTiltDeg <= 45) || !(cfg.bandDeg > 0 && cfg.bandDeg <= 10) || cfg.minSupport < 10)
        return Error::badInput("register: level config out of range (maxTiltDeg (0, 45], bandDeg (0, 10], "
                               "minSupport >= 10)");
    const std::string name = scan.source.empty() ? std::string("a scan") : scan.source;
    const double cosMax = std::cos(cfg.maxTiltDeg * DEG), cosBand = std::cos(cfg.bandDeg * DEG);
    // 1. The peak of the near-vertical normals in a 2D histogram of (n.x, n.y), bins of a third of the band.
    const double bin = std::sin(cfg.bandDeg * DEG) / 3;
    std::map<std::pair<int, int>, size_t> hist;
    for (const auto& n : scan.normals) {
        const glm::dvec3 u = up(n);
        if (u.z < cosMax) continue;
        ++hist[{int(std::floor(u.x / bin)), int(std::floor(u.y / bin))}];
    }
    size_t best = 0;
    std::pair<int, int> peak{0, 0};
    for (const auto& [key, count] : hist) {
        size_t sum = 0; // 3×3 box: a peak split over bin borders still wins
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy) {
                auto it = hist.find({key.first + dx, key.second + dy});
                if (it != hist.end()) sum += it->second;
            }
        if (sum > best) best = sum, peak = key;
    }
    if (best < cfg.minSupport)
        return Error::badInput(name + ": no floor to level on (" + std::to_string(best) +
                               " samples with a normal within " + std::to_string(int(cfg.maxTiltDeg)) +
                               " deg of vertical, " + std::to_string(cfg.minSupport) + " needed)");
    const double px = (peak.first + 0.5) * bin, py = (peak.second + 0.5) * bin;
    glm::dvec3 normal(px, py, std::sqrt(std::max(0.0, 1 - px * px - py * py)));

    // 2. Three times: the samples within the band, grouped by height along the normal; one PCA of the centred groups.
    size_t support = 0;
    for (int round = 0; round < 3; ++round) {
        std::map<long, std::vector<size_t>> groups;
        for (size_t i = 0; i < scan.points.size(); ++i) {
            if (glm::dot(up(scan.normals[i]), normal) < cosBand) continue;
            groups[long(std::floor(glm::dot(scan.points[i] - scan.centroid, normal) / PLANE_SLAB))].push_back(i);
        }
        std::array<double, 9> cov{};
        support = 0;
        for (const auto& [slab, members] : groups) {
            if (members.size() < MIN_GROUP) continue;
            glm::dvec3 mean(0.0);
            for (size_t i : members) mean += scan.points[i];
            mean /= double(members.size());
            for (size_t i : members) {
                const glm::dvec3 d = scan.points[i] - mean;
                for (int r = 0; r < 3; ++r)
                    for (int c = 0; c < 3; ++c) cov[3 * r + c] += d[r] * d[c];
            }
            support += members.size();
        }
        if (support < cfg.minSupport)
            return Error::badInput(name + ": no floor to level on (" + std::to_string(support) +
                                   " samples on horizontal planes, " + std::to_string(cfg.minSupport) + " needed)");
        glm::dvec3 n = reg::smallestEigenvector(cov);
        if (n.z < 0) n = -n;
        normal = n;
    }
    Levelling out;
    out.floorNormal = normal;
    out.tiltDeg = std::acos(std::clamp(normal.z, -1.0, 1.0)) / DEG;
    out.rotation = reg::rotationBetween(normal, {0, 0, 1});
    out.support = support;
    return out;
}

} // namespace host
