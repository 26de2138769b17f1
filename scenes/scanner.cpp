#include "scanner.h"

#include "det_math.h"

#include <embree3/rtcore.h>
#include <glm/geometric.hpp>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <utility>

namespace scenes {
namespace {

constexpr double DEG = M_PI / 180.0;

/// RAII for the Embree device and scene.
struct EmbreeScene {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    EmbreeScene() = default;
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;
    ~EmbreeScene() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }
};

host::Status buildEmbree(EmbreeScene& es, const TriangleMesh& mesh, int threads) {
    const std::string config = threads > 0 ? "threads=" + std::to_string(threads) : std::string();
    es.device = rtcNewDevice(config.empty() ? nullptr : config.c_str());
    if (!es.device)
        return host::Error::runtime("Embree: cannot create a device (error " +
                                    std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
    es.scene = rtcNewScene(es.device);
    // Robust traversal: no ray slips through the shared edge of two triangles, so walls never leak.
    rtcSetSceneFlags(es.scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(es.scene, RTC_BUILD_QUALITY_HIGH);
    RTCGeometry g = rtcNewGeometry(es.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), mesh.vertices.size()));
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                               3 * sizeof(unsigned), mesh.triangles.size()));
    if (!v || !idx) {
        rtcReleaseGeometry(g);
        return host::Error::runtime("Embree: out of memory for " + std::to_string(mesh.triangles.size()) +
                                    " triangles");
    }
    for (size_t i = 0; i < mesh.vertices.size(); ++i)
        v[3 * i] = mesh.vertices[i].x, v[3 * i + 1] = mesh.vertices[i].y, v[3 * i + 2] = mesh.vertices[i].z;
    for (size_t i = 0; i < mesh.triangles.size(); ++i)
        idx[3 * i] = mesh.triangles[i].x, idx[3 * i + 1] = mesh.triangles[i].y, idx[3 * i + 2] = mesh.triangles[i].z;
    rtcCommitGeometry(g);
    rtcAttachGeometry(es.scene, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(es.scene);
    if (rtcGetDeviceError(es.device) != RTC_ERROR_NONE) return host::Error::runtime("Embree: scene build failed");
    return host::Ok{};
}

/// The angular grid of one station.
struct Grid {
    int nAz = 0, nEl = 0;
    double azStep = 0, elStep = 0, elMin = 0; // radians
};

Grid makeGrid(const ScannerSpec& s, double scale) {
    Grid g;
    g.nAz = std::max(4, int(std::lround(360.0 / (s.azStepDeg * scale))));
    g.azStep = 2 * M_PI / g.nAz;
    const double span = (s.elMaxDeg - s.elMinDeg) * DEG;
    g.nEl = std::max(1, int(std::lround(span / (s.elStepDeg * scale * DEG))));
    g.elStep = span / g.nEl;
    g.elMin = s.elMinDeg * DEG;
    return g;
}

struct Column {
    std::vector<glm::vec3> pos, nrm;
    std::vector<float> intensity;
    std::vector<uint16_t> cls;
    std::vector<int32_t> inst;
    size_t size() const { return pos.size(); }
};

float albedo(SurfaceClass c) {
    switch (c) {
    case SurfaceClass::Floor:
    case SurfaceClass::Landing:
    case SurfaceClass::StairTread:
        return 0.45f;
    case SurfaceClass::Wall:
        return 0.75f;
    case SurfaceClass::Ceiling:
        return 0.85f;
    case SurfaceClass::FurnitureTop:
    case SurfaceClass::FurnitureSide:
        return 0.35f;
    case SurfaceClass::Barrier:
        return 0.2f;
    case SurfaceClass::Column:
        return 0.6f;
    case SurfaceClass::Ramp:
        return 0.4f;
    default:
        return 0.5f;
    }
}

SurfaceClass seenFromBelow(SurfaceClass c) {
    switch (c) {
    case SurfaceClass::Floor:
    case SurfaceClass::StairTread:
    case SurfaceClass::Landing:
    case SurfaceClass::Ramp:
    case SurfaceClass::FurnitureTop:
        return SurfaceClass::Ceiling;
    default:
        return c;
    }
}

struct Caster {
    const TriangleMesh& mesh;
    RTCScene scene;
    ScannerSpec spec;
    double sigma;
    bool wantIntensity, wantNormals, countOnly;
    int packet;
    uint64_t seed;

    /// Casts one azimuth column of one station and appends its returns in elevation order.
    void column(size_t stationIndex, glm::dvec3 o, const Grid& g, int ia, Column& out, uint64_t& hits) const {
        double sa, ca;
        detail::detSinCos(ia * g.azStep, sa, ca);
        detail::Rng rng(detail::mix64(seed ^ detail::mix64((uint64_t(stationIndex) << 32) + uint64_t(ia) + 1)));
        RTCIntersectContext ictx;
        rtcInitIntersectContext(&ictx);
        ictx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        if (!countOnly) {
            out.pos.reserve(size_t(g.nEl));
            out.cls.reserve(size_t(g.nEl));
            out.inst.reserve(size_t(g.nEl));
            if (wantNormals) out.nrm.reserve(size_t(g.nEl));
            if (wantIntensity) out.intensity.reserve(size_t(g.nEl));
        }
        const float tfar = float(spec.maxRange * 1.001);
        for (int j0 = 0; j0 < g.nEl; j0 += packet) {
            const int n = std::min(packet, g.nEl - j0);
            glm::dvec3 dirs[16];
            for (int k = 0; k < n; ++k) {
                double se, ce;
                detail::detSinCos(g.elMin + (j0 + k + 0.5) * g.elStep, se, ce);
                dirs[k] = {ce * ca, ce * sa, se};
            }
            unsigned prim[16];
            unsigned geom[16];
            float tHit[16];
            if (packet == 1) {
                RTCRayHit rh{};
                rh.ray.org_x = float(o.x), rh.ray.org_y = float(o.y), rh.ray.org_z = float(o.z);
                rh.ray.dir_x = float(dirs[0].x), rh.ray.dir_y = float(dirs[0].y), rh.ray.dir_z = float(dirs[0].z);
                rh.ray.tnear = 0, rh.ray.tfar = tfar, rh.ray.mask = 0xFFFFFFFF;
                rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                rtcIntersect1(scene, &ictx, &rh);
                geom[0] = rh.hit.geomID, prim[0] = rh.hit.primID, tHit[0] = rh.ray.tfar;
            } else if (packet == 8) {
                alignas(32) RTCRayHit8 rh;
                alignas(32) int valid[8];
                fillPacket(rh, valid, o, dirs, n, tfar);
                rtcIntersect8(valid, scene, &ictx, &rh);
                for (int k = 0; k < n; ++k)
                    geom[k] = rh.hit.geomID[k], prim[k] = rh.hit.primID[k], tHit[k] = rh.ray.tfar[k];
            } else {
                alignas(64) RTCRayHit16 rh;
                alignas(64) int valid[16];
                fillPacket(rh, valid, o, dirs, n, tfar);
                rtcIntersect16(valid, scene, &ictx, &rh);
                for (int k = 0; k < n; ++k)
                    geom[k] = rh.hit.geomID[k], prim[k] = rh.hit.primID[k], tHit[k] = rh.ray.tfar[k];
            }
            for (int k = 0; k < n; ++k) {
                if (geom[k] == RTC_INVALID_GEOMETRY_ID) continue;
                const glm::dvec3 d = dirs[k];
                const auto& tri = mesh.triangles[prim[k]];
                const glm::dvec3 v0(mesh.vertices[tri.x]), v1(mesh.vertices[tri.y]), v2(mesh.vertices[tri.z]);
                glm::dvec3 nrm = glm::cross(v1 - v0, v2 - v0);
                const double den = glm::dot(nrm, d);
                // The distance again in double from the hit plane: identical on every CPU whatever ISA Embree picked.
                const double t = std::abs(den) > 1e-300 ? glm::dot(nrm, v0 - o) / den : double(tHit[k]);
                if (!(t >= spec.minRange && t <= spec.maxRange)) continue;
                ++hits;
                if (countOnly) continue;
                const double tn = sigma > 0 ? t + sigma * rng.normal() : t;
                out.pos.emplace_back(o + d * tn);
                nrm = glm::normalize(nrm);
                const bool fromBack = den > 0;
                if (fromBack) nrm = -nrm;
                SurfaceClass cls = mesh.triClass[prim[k]];
                if (!mesh.triTwoSided.empty() && mesh.triTwoSided[prim[k]] && d.z > 0) cls = seenFromBelow(cls);
                out.cls.push_back(uint16_t(cls));
                out.inst.push_back(mesh.triInstance[prim[k]]);
                if (wantNormals) out.nrm.emplace_back(nrm);
                if (wantIntensity) {
                    const double cosi = std::abs(glm::dot(nrm, d));
                    const double r = t / 25.0;
                    out.intensity.push_back(float(double(albedo(cls)) * (0.2 + 0.8 * cosi) / (1.0 + r * r)));
                }
            }
        }
    }

    template <class P>
    static void fillPacket(P& rh, int* valid, glm::dvec3 o, const glm::dvec3* dirs, int n, float tfar) {
        constexpr int W = sizeof(rh.ray.org_x) / sizeof(float);
        for (int k = 0; k < W; ++k) {
            const bool on = k < n;
            valid[k] = on ? -1 : 0;
            const glm::dvec3 d = on ? dirs[k] : glm::dvec3(0, 0, 1);
            rh.ray.org_x[k] = float(o.x), rh.ray.org_y[k] = float(o.y), rh.ray.org_z[k] = float(o.z);
            rh.ray.dir_x[k] = float(d.x), rh.ray.dir_y[k] = float(d.y), rh.ray.dir_z[k] = float(d.z);
            rh.ray.tnear[k] = 0, rh.ray.tfar[k] = tfar, rh.ray.mask[k] = 0xFFFFFFFF, rh.ray.time[k] = 0;
            rh.ray.flags[k] = 0;
            rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
        }
    }
};

} // namespace

host::Result<ScanResult> scanMesh(host::Context& ctx, const ScanConfig& cfg, const TriangleMesh& mesh,
                                  const ScannerSpec& scanner, const std::vector<StationSpec>& stations) {
    if (stations.empty()) return host::Error::badInput("scan: no scanner stations");
    if (mesh.triangles.empty()) return host::Error::badInput("scan: the scene has no triangles");
    if (cfg.packetWidth != 1 && cfg.packetWidth != 8 && cfg.packetWidth != 16)
        return host::Error::badInput("scan: packet width must be 1, 8 or 16");
    if (cfg.noiseSigma >= 1 || !std::isfinite(cfg.noiseSigma))
        return host::Error::badInput("scan: --noise must be a finite sigma below 1 m");

    std::unique_ptr<tbb::global_control> limit;
    if (cfg.threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, cfg.threads);

    ScanResult res;
    EmbreeScene es;
    {
        const double t0 = host::nowSeconds();
        host::ScopedTimer timer(ctx, "scan: build BVH");
        WS_TRY(buildEmbree(es, mesh, cfg.threads));
        res.stats.buildSeconds = host::nowSeconds() - t0;
    }
    const double t0 = host::nowSeconds();
    host::ScopedTimer timer(ctx, "scan: cast rays");
    Caster caster{mesh,          es.scene,    scanner, cfg.noiseSigma >= 0 ? cfg.noiseSigma : scanner.noiseSigma,
                  cfg.intensity, cfg.normals, false,   cfg.packetWidth,
                  cfg.seed};

    // 1. Angular steps: the scene's, or scaled by one factor to reach about targetPoints.
    double scale = 1.0;
    if (cfg.targetPoints > 0) {
        uint64_t baseRays = 0;
        for (size_t s = 0; s < stations.size(); ++s) {
            const Grid g = makeGrid(scanner, 1.0);
            baseRays += uint64_t(g.nAz) * uint64_t(g.nEl);
        }
        // A coarse pilot scan measures the share of rays that return (open sky, out of range, too close).
        const double pilotScale = std::max(1.0, std::sqrt(double(baseRays) / 2e5));
        Caster pilot = caster;
        pilot.countOnly = true;
        uint64_t pilotHits = 0, pilotRays = 0;
        for (size_t s = 0; s < stations.size(); ++s) {
            const Grid g = makeGrid(scanner, pilotScale);
            Column none;
            for (int ia = 0; ia < g.nAz; ++ia) pilot.column(s, stations[s].position, g, ia, none, pilotHits);
            pilotRays += uint64_t(g.nAz) * uint64_t(g.nEl);
        }
        const double returnShare = std::max(1e-3, double(pilotHits) / double(std::max<uint64_t>(pilotRays, 1)));
        scale = std::sqrt(double(baseRays) * returnShare / double(cfg.targetPoints));
        scale = std::clamp(scale, 0.005 / std::min(scanner.azStepDeg, scanner.elStepDeg),
                           45.0 / std::max(scanner.azStepDeg, scanner.elStepDeg));
    }

    // 2. Cast every station's columns in parallel; each column is independent, so the result does not depend on
    //    the schedule.
    struct Job {
        size_t station;
        int ia;
    };
    std::vector<Job> jobs;
    std::vector<Grid> grids;
    for (size_t s = 0; s < stations.size(); ++s) {
        grids.push_back(makeGrid(scanner, scale));
        for (int ia = 0; ia < grids.back().nAz; ++ia) jobs.push_back({s, ia});
        res.stats.rays += uint64_t(grids.back().nAz) * uint64_t(grids.back().nEl);
    }
    res.stats.azStepDeg = grids.front().azStep / DEG;
    res.stats.elStepDeg = grids.front().elStep / DEG;
    std::vector<Column> cols(jobs.size());
    std::atomic<size_t> done{0};
    std::atomic<uint64_t> hitsTotal{0};
    tbb::parallel_for(tbb::blocked_range<size_t>(0, jobs.size(), 8), [&](const tbb::blocked_range<size_t>& r) {
        if (ctx.isCancelled()) return;
        uint64_t hits = 0;
        for (size_t i = r.begin(); i != r.end(); ++i)
            caster.column(jobs[i].station, stations[jobs[i].station].position, grids[jobs[i].station], jobs[i].ia,
                          cols[i], hits);
        hitsTotal += hits;
        const size_t d = done += r.size();
        if ((d & 255) < r.size()) ctx.progress("scan", double(d) / double(jobs.size()));
    });
    if (ctx.isCancelled()) return host::Error::cancelled();

    // 3. Merge in (station, azimuth, elevation) order.
    std::vector<size_t> offsets(jobs.size() + 1, 0);
    for (size_t i = 0; i < jobs.size(); ++i) offsets[i + 1] = offsets[i] + cols[i].size();
    const size_t n = offsets.back();
    auto& c = res.cloud;
    c.origin = cfg.offset;
    c.positions.resize(n);
    c.label.resize(n);
    c.labelId.resize(n);
    c.station.resize(n);
    if (cfg.normals) c.normals.resize(n);
    if (cfg.intensity) c.intensity.resize(n);
    tbb::parallel_for(size_t(0), jobs.size(), [&](size_t i) {
        const size_t o = offsets[i];
        const auto& col = cols[i];
        std::copy(col.pos.begin(), col.pos.end(), c.positions.begin() + long(o));
        std::copy(col.cls.begin(), col.cls.end(), c.label.begin() + long(o));
        std::copy(col.inst.begin(), col.inst.end(), c.labelId.begin() + long(o));
        std::fill_n(c.station.begin() + long(o), col.size(), uint16_t(jobs[i].station));
        if (cfg.normals) std::copy(col.nrm.begin(), col.nrm.end(), c.normals.begin() + long(o));
        if (cfg.intensity) std::copy(col.intensity.begin(), col.intensity.end(), c.intensity.begin() + long(o));
        cols[i] = Column{};
    });
    res.stationBegin.assign(stations.size() + 1, n);
    for (size_t i = jobs.size(); i-- > 0;) res.stationBegin[jobs[i].station] = offsets[i];
    res.stations = stations;
    for (const auto& s : stations) c.scannerOrigins.push_back(cfg.offset + s.position);
    c.source = "simulated scan";
    res.stats.points = n;
    res.stats.seconds = host::nowSeconds() - t0;
    ctx.progress("scan", 1.0);
    return res;
}

struct RayQuery::Impl {
    EmbreeScene es;
    const TriangleMesh* mesh = nullptr;
};

host::Result<RayQuery> RayQuery::create(const TriangleMesh& mesh) {
    RayQuery q;
    q.m_impl = new Impl;
    q.m_impl->mesh = &mesh;
    WS_TRY(buildEmbree(q.m_impl->es, mesh, 0));
    return q;
}
RayQuery::RayQuery(RayQuery&& o) noexcept : m_impl(std::exchange(o.m_impl, nullptr)) {}
RayQuery& RayQuery::operator=(RayQuery&& o) noexcept {
    if (this != &o) {
        delete m_impl;
        m_impl = std::exchange(o.m_impl, nullptr);
    }
    return *this;
}
RayQuery::~RayQuery() {
    delete m_impl;
}

std::optional<RayQuery::Hit> RayQuery::cast(glm::dvec3 o, glm::dvec3 d, double maxRange) const {
    RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    RTCRayHit rh{};
    rh.ray.org_x = float(o.x), rh.ray.org_y = float(o.y), rh.ray.org_z = float(o.z);
    rh.ray.dir_x = float(d.x), rh.ray.dir_y = float(d.y), rh.ray.dir_z = float(d.z);
    rh.ray.tnear = 0, rh.ray.tfar = float(maxRange), rh.ray.mask = 0xFFFFFFFF;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(m_impl->es.scene, &ictx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
    const auto& tri = m_impl->mesh->triangles[rh.hit.primID];
    const auto& v = m_impl->mesh->vertices;
    const glm::dvec3 n =
        glm::cross(glm::dvec3(v[tri.y]) - glm::dvec3(v[tri.x]), glm::dvec3(v[tri.z]) - glm::dvec3(v[tri.x]));
    return Hit{double(rh.ray.tfar), rh.hit.primID, glm::dot(n, d) > 0};
}

StationCloud stationCloud(const ScanResult& scan, size_t s) {
    StationCloud out;
    const auto& st = scan.stations[s];
    double sy, cy;
    detail::detSinCos(st.yawDeg * DEG, sy, cy);
    const size_t b = scan.stationBegin[s], e = scan.stationBegin[s + 1];
    const auto& c = scan.cloud;
    auto& o = out.cloud;
    auto slice = [&](const auto& v, auto& dst) {
        if (!v.empty()) dst.assign(v.begin() + long(b), v.begin() + long(e));
    };
    o.positions.reserve(e - b);
    for (size_t i = b; i < e; ++i) {
        const glm::dvec3 p = glm::dvec3(c.positions[i]) - st.position;
        // Into the scanner frame: rotate by -yaw about +Z.
        o.positions.emplace_back(cy * p.x + sy * p.y, -sy * p.x + cy * p.y, p.z);
    }
    if (!c.normals.empty())
        for (size_t i = b; i < e; ++i) {
            const glm::dvec3 n(c.normals[i]);
            o.normals.emplace_back(cy * n.x + sy * n.y, -sy * n.x + cy * n.y, n.z);
        }
    slice(c.intensity, o.intensity);
    slice(c.label, o.label);
    slice(c.labelId, o.labelId);
    o.scannerOrigins = {glm::dvec3(0.0)};
    o.source = st.name;
    const glm::dvec3 t = c.origin + st.position;
    const double pose[16] = {cy, -sy, 0, t.x, sy, cy, 0, t.y, 0, 0, 1, t.z, 0, 0, 0, 1};
    std::copy(pose, pose + 16, out.pose);
    return out;
}

} // namespace scenes
