// The simulated scanner on the built-in scenes: counts, noise, labels against the truth, occlusion, determinism.
#include "scenes/scenes.h"

#include "io/ply_writer.h"

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>

namespace {

using scenes::SurfaceClass;

struct Fixture {
    host::Context ctx;
    scenes::BuiltScene scene;
    scenes::ScanResult scan;
};

/// office-small scanned once with the default config (seed 1, sigma 3 mm), shared by the tests that only read it.
const Fixture& officeSmall() {
    static Fixture* f = [] {
        auto* x = new Fixture;
        auto s = scenes::loadPreset(x->ctx, "office-small");
        EXPECT_TRUE(s.ok()) << s.error().message;
        x->scene = std::move(s.value());
        auto r = scenes::scanScene(x->ctx, {}, x->scene);
        EXPECT_TRUE(r.ok()) << r.error().message;
        x->scan = std::move(r.value());
        return x;
    }();
    return *f;
}

std::map<SurfaceClass, size_t> classCounts(const host::PointCloud& c) {
    std::map<SurfaceClass, size_t> m;
    for (auto l : c.label) m[SurfaceClass(l)]++;
    return m;
}

} // namespace

TEST(Scan, SmallPresetsStayUnder200kPointsAndCarryEveryLabel) {
    const auto& f = officeSmall();
    const auto& c = f.scan.cloud;
    EXPECT_GT(c.size(), 50000u);
    EXPECT_LE(c.size(), 200000u);
    ASSERT_EQ(c.label.size(), c.size());
    ASSERT_EQ(c.labelId.size(), c.size());
    ASSERT_EQ(c.station.size(), c.size());
    ASSERT_EQ(c.normals.size(), c.size());
    ASSERT_EQ(c.intensity.size(), c.size());
    EXPECT_EQ(c.scannerOrigins.size(), f.scene.stations.size());
    const auto counts = classCounts(c);
    for (auto cls : {SurfaceClass::Floor, SurfaceClass::StairTread, SurfaceClass::StairRiser, SurfaceClass::Wall,
                     SurfaceClass::Ceiling, SurfaceClass::FurnitureTop, SurfaceClass::FurnitureSide,
                     SurfaceClass::Barrier, SurfaceClass::Column, SurfaceClass::Landing})
        EXPECT_GT(counts.count(cls) ? counts.at(cls) : 0u, 10u) << scenes::className(cls);
    for (const char* name : {"ramps", "narrow"}) {
        host::Context ctx;
        auto s = scenes::loadPreset(ctx, name);
        ASSERT_TRUE(s.ok()) << s.error().message;
        auto r = scenes::scanScene(ctx, {}, *s);
        ASSERT_TRUE(r.ok());
        EXPECT_LE(r->cloud.size(), 200000u) << name;
        EXPECT_GT(r->cloud.size(), 20000u) << name;
    }
}

TEST(Scan, EveryRayOfAClosedBuildingReturnsAndStationsFollowInOrder) {
    const auto& f = officeSmall();
    // The office is closed on all sides and every station stands > 0.4 m (min range) from all surfaces.
    EXPECT_EQ(f.scan.stats.points, f.scan.stats.rays);
    ASSERT_EQ(f.scan.stationBegin.size(), f.scan.stations.size() + 1);
    for (size_t s = 0; s < f.scan.stations.size(); ++s)
        for (size_t i = f.scan.stationBegin[s]; i < f.scan.stationBegin[s + 1]; i += 97)
            EXPECT_EQ(f.scan.cloud.station[i], s);
}

TEST(Scan, TargetPointCountIsMetWithinTenPercent) {
    host::Context ctx;
    auto s = scenes::loadPreset(ctx, "office-small");
    ASSERT_TRUE(s.ok());
    for (size_t target : {30000u, 120000u}) {
        scenes::ScanConfig cfg;
        cfg.targetPoints = target;
        auto r = scenes::scanScene(ctx, cfg, *s);
        ASSERT_TRUE(r.ok());
        // Rounding the azimuth and elevation counts to whole numbers moves the count by a few percent.
        EXPECT_NEAR(double(r->cloud.size()), double(target), 0.1 * double(target));
    }
}

TEST(Scan, RangeNoiseIsGaussianWithTheConfiguredSigma) {
    host::Context ctx;
    auto s = scenes::loadPreset(ctx, "narrow");
    ASSERT_TRUE(s.ok());
    for (double sigma : {0.003, 0.01}) {
        scenes::ScanConfig exact, noisy;
        exact.noiseSigma = 0;
        noisy.noiseSigma = sigma;
        auto a = scenes::scanScene(ctx, exact, *s);
        auto b = scenes::scanScene(ctx, noisy, *s);
        ASSERT_TRUE(a.ok() && b.ok());
        ASSERT_EQ(a->cloud.size(), b->cloud.size()) << "noise must not change which rays return";
        double sum = 0, sum2 = 0, sum4 = 0;
        const size_t n = a->cloud.size();
        for (size_t i = 0; i < n; ++i) {
            const glm::dvec3 o = s->stations[a->cloud.station[i]].position;
            const double e =
                glm::length(glm::dvec3(b->cloud.positions[i]) - o) - glm::length(glm::dvec3(a->cloud.positions[i]) - o);
            sum += e, sum2 += e * e, sum4 += e * e * e * e;
        }
        const double mean = sum / double(n), var = sum2 / double(n) - mean * mean;
        // n ≈ 50k: the mean's standard error is sigma/sqrt(n) ≈ 0.0045 sigma; float positions add < 2 µm.
        EXPECT_LT(std::abs(mean), 5 * sigma / std::sqrt(double(n)) + 2e-6);
        EXPECT_NEAR(std::sqrt(var), sigma, 0.02 * sigma);
        // Gaussian kurtosis is 3 (uniform would give 1.8, Laplace 6).
        EXPECT_NEAR(sum4 / double(n) / (var * var), 3.0, 0.15);
    }
}

TEST(Scan, WalkLabelledPointsLieOnTheirTrueSurfaceWithin4Sigma) {
    const auto& f = officeSmall();
    const auto& c = f.scan.cloud;
    const double sigma = 0.003;
    size_t checked = 0, outside4 = 0;
    for (size_t i = 0; i < c.size(); ++i) {
        const auto cls = SurfaceClass(c.label[i]);
        if (!scenes::isWalkClass(cls)) continue;
        const glm::dvec3 p(c.positions[i]);
        // Noise moves a point along its ray, so up to 4 sigma sideways too.
        auto h = f.scene.truth.heightAt(c.labelId[i], {p.x, p.y}, 4 * sigma);
        ASSERT_TRUE(h.has_value()) << "point " << i << " labelled " << scenes::className(cls) << " id " << c.labelId[i]
                                   << " is not over its surface";
        const double dz = std::abs(p.z - *h);
        EXPECT_LT(dz, 6 * sigma);
        outside4 += dz > 4 * sigma;
        ++checked;
    }
    EXPECT_GT(checked, 20000u);
    // The vertical error is at most the range error (|sin el| ≤ 1): beyond 4 sigma for < 0.0063 % of points.
    EXPECT_LE(double(outside4), 1e-3 * double(checked) + 1);
}

TEST(Scan, LabelsAgreeWithGeometry) {
    const auto& f = officeSmall();
    const auto& c = f.scan.cloud;
    const auto& t = f.scene.truth;
    size_t walls = 0;
    for (size_t i = 0; i < c.size(); ++i) {
        const auto cls = SurfaceClass(c.label[i]);
        const glm::vec3 n = c.normals[i];
        const glm::dvec3 p(c.positions[i]);
        switch (cls) {
        case SurfaceClass::Floor:
        case SurfaceClass::StairTread:
        case SurfaceClass::Landing:
        case SurfaceClass::FurnitureTop:
            EXPECT_GT(n.z, 0.999f) << scenes::className(cls) << " faces up";
            break;
        case SurfaceClass::Ceiling:
            EXPECT_LT(n.z, -0.999f);
            break;
        case SurfaceClass::StairRiser:
        case SurfaceClass::Column:
            EXPECT_LT(std::abs(n.z), 1e-3f);
            break;
        case SurfaceClass::Wall:
            // On (within noise of) a wall solid: doors, windows and slab edges included.
            if (i % 5 == 0) {
                // Noise may carry a point on a wall's top or a lintel's underside 4 sigma past it in z.
                bool near = false;
                for (double dz : {0.0, -0.012, 0.012}) near |= t.distanceToNearestWall(p + glm::dvec3(0, 0, dz)) < 0.02;
                if (!near) {
                    // Slab edges and the top riser sliver are walls too; they sit on floor or stair solids.
                    near =
                        t.surfaceAt(p, 0.25) != nullptr || t.segmentHitsSolid(p - glm::dvec3(n) * 0.03, p) != nullptr;
                }
                EXPECT_TRUE(near) << "wall point " << p.x << "," << p.y << "," << p.z;
                ++walls;
            }
            break;
        default:
            break;
        }
        if (scenes::isWalkClass(cls)) {
            const auto* s = t.surface(c.labelId[i]);
            ASSERT_NE(s, nullptr);
            EXPECT_TRUE(s->walkable);
            if (cls == SurfaceClass::StairTread) {
                EXPECT_EQ(s->kind, "stair_tread");
            }
        }
        if (cls == SurfaceClass::FurnitureTop) {
            const auto* s = t.surface(c.labelId[i]);
            ASSERT_NE(s, nullptr);
            EXPECT_EQ(s->kind, "furniture_top");
        }
    }
    EXPECT_GT(walls, 1000u);
}

TEST(Scan, NoPointIsBehindASolidAsSeenFromItsStation) {
    const auto& f = officeSmall();
    const auto& c = f.scan.cloud;
    size_t checked = 0;
    for (size_t i = 0; i < c.size(); i += 3) {
        const glm::dvec3 o = f.scene.stations[c.station[i]].position;
        const glm::dvec3 p(c.positions[i]);
        // Spare 2 cm at the point (> 4 sigma of noise) so that the surface the point lies on does not count.
        const auto* s = f.scene.truth.segmentHitsSolid(o, p, 0.02);
        if (s && s->cls != SurfaceClass::Other) {
            ADD_FAILURE() << "point " << i << " at " << p.x << "," << p.y << "," << p.z << " seen from station "
                          << c.station[i] << " lies behind " << s->name;
            break;
        }
        ++checked;
    }
    EXPECT_GT(checked, 40000u);
}

TEST(Scan, SameSeedGivesTheSameBytesWhateverTheThreadsOrPacketWidth) {
    host::Context ctx;
    auto s = scenes::loadPreset(ctx, "narrow");
    ASSERT_TRUE(s.ok());
    auto bytes = [&](uint64_t seed, int threads, int packet) {
        scenes::ScanConfig cfg;
        cfg.seed = seed;
        cfg.threads = threads;
        cfg.packetWidth = packet;
        auto r = scenes::scanScene(ctx, cfg, *s);
        EXPECT_TRUE(r.ok());
        return host::encodePly(r->cloud).value();
    };
    const std::string a = bytes(7, 0, 16);
    EXPECT_EQ(a, bytes(7, 0, 16));
    EXPECT_EQ(a, bytes(7, 1, 16));
    EXPECT_EQ(a, bytes(7, 2, 8));
    EXPECT_EQ(a, bytes(7, 1, 1));
    EXPECT_NE(a, bytes(8, 0, 16));
}

TEST(Scan, OffsetGivesDoubleWorldCoordinatesAndStationPosesMapBack) {
    host::Context ctx;
    auto s = scenes::loadPreset(ctx, "narrow");
    ASSERT_TRUE(s.ok());
    scenes::ScanConfig cfg;
    cfg.offset = {500000, 5000000, 100};
    auto r = scenes::scanScene(ctx, cfg, *s);
    ASSERT_TRUE(r.ok());
    const auto bytes = host::encodePly(r->cloud).value();
    EXPECT_NE(bytes.find("property double x\nproperty double y\nproperty double z\n"), std::string::npos);
    const size_t body = bytes.find("end_header\n") + 11;
    double x0;
    std::memcpy(&x0, bytes.data() + body, 8);
    EXPECT_NEAR(x0, 500000.0 + double(r->cloud.positions[0].x), 1e-9);
    EXPECT_NEAR(r->cloud.scannerOrigins[1].y, 5000000.0 + s->stations[1].position.y, 1e-9);
    for (size_t st = 0; st < r->stations.size(); ++st) {
        const auto sc = scenes::stationCloud(*r, st);
        ASSERT_EQ(sc.cloud.size(), r->stationBegin[st + 1] - r->stationBegin[st]);
        for (size_t k = 0; k < sc.cloud.size(); k += 101) {
            const glm::dvec3 q(sc.cloud.positions[k]);
            const double* m = sc.pose;
            const glm::dvec3 w(m[0] * q.x + m[1] * q.y + m[2] * q.z + m[3], m[4] * q.x + m[5] * q.y + m[6] * q.z + m[7],
                               m[8] * q.x + m[9] * q.y + m[10] * q.z + m[11]);
            const glm::dvec3 expect = cfg.offset + glm::dvec3(r->cloud.positions[r->stationBegin[st] + k]);
            // Float positions in the scanner frame: < 10 µm at 15 m.
            EXPECT_LT(glm::length(w - expect), 1e-5);
        }
    }
}

TEST(Scan, DensityFallsOffWithRange) {
    const auto& f = officeSmall();
    // Angular sampling: points per m² of floor ∝ cos(incidence) / r². Count floor points of station 5 (corridor)
    // near to and far from it on the corridor floor.
    const auto& c = f.scan.cloud;
    const glm::dvec3 o = f.scene.stations[4].position;
    size_t near = 0, far = 0;
    for (size_t i = f.scan.stationBegin[4]; i < f.scan.stationBegin[5]; ++i) {
        if (c.labelId[i] != 1) continue;
        const double d = glm::length(glm::dvec2(c.positions[i]) - glm::dvec2(o));
        if (d > 1 && d < 3) near++;
        if (d > 7 && d < 9) far++;
    }
    EXPECT_GT(near, 3 * far);
}
