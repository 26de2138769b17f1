// OBJ mesh scenes: labels from the triangles' geometry (walkable, stairs as stacked small treads, risers, walls,
// ceilings seen from below), walk surfaces as connected components, and stations placed on the floors.
#include "det_math.h"
#include "obj_reader.h"
#include "scenes.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <sstream>
#include <unordered_map>

namespace scenes {
namespace {

using SC = SurfaceClass;

constexpr double FLAT_DEG = 3.0;                     // within this of +Z a face is flat (floor, tread, landing)
constexpr double WALL_MIN_DEG = 60.0;                // beyond this from +Z a face is a wall or a riser
constexpr double TREAD_MAX_AREA = 8.0;               // m²: bigger flat pieces are floors, not treads
constexpr double RISER_MIN = 0.10, RISER_MAX = 0.25; // m: rise between stacked treads
constexpr double TOUCH = 0.06;                       // m: plan gap below which two pieces touch
constexpr int MIN_STAIR_TREADS = 3;

struct Box2 {
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    void add(glm::dvec2 p) {
        x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    }
    bool touches(const Box2& o, double gap) const {
        return x0 <= o.x1 + gap && o.x0 <= x1 + gap && y0 <= o.y1 + gap && o.y0 <= y1 + gap;
    }
};

struct Component {
    std::vector<uint32_t> tris;
    bool flat = true;
    double area = 0, zMin = 1e300, zMax = -1e300, zSum = 0;
    Box2 box;
    SC cls = SC::Floor;
    int id = 0;
    double z() const { return zSum / std::max(area, 1e-12); }
};

struct Dsu {
    std::vector<uint32_t> p;
    explicit Dsu(size_t n) : p(n) { std::iota(p.begin(), p.end(), 0u); }
    uint32_t find(uint32_t x) {
        while (p[x] != x) x = p[x] = p[p[x]];
        return x;
    }
    void join(uint32_t a, uint32_t b) { p[find(a)] = find(b); }
};

std::string fmt(glm::dvec3 v) {
    std::ostringstream s;
    s.setf(std::ios::fixed);
    s.precision(2);
    s << v.x << "," << v.y << "," << v.z;
    return s.str();
}

/// What the stages learn about the mesh's triangles and walk pieces.
struct MeshAnalysis {
    const ObjMesh& obj;
    std::vector<uint32_t> weld; ///< vertex → the first vertex within 1 mm of it
    std::vector<glm::dvec3> nrm;
    std::vector<double> area;
    std::vector<char> kind; ///< 'f' flat, 'r' ramp, 'w' wall, 's' steep
    std::vector<Component> comps;
    std::vector<std::vector<size_t>> stairs; ///< the treads (indices into comps) of each stair, bottom up
};

/// 1. Weld vertices at 1 mm so faces that share a corner in space share it in the index too.
void weldVertices(MeshAnalysis& m) {
    const auto& vertices = m.obj.vertices;
    m.weld.resize(vertices.size());
    std::unordered_map<uint64_t, uint32_t> seen;
    for (size_t i = 0; i < vertices.size(); ++i) {
        const glm::dvec3 q = glm::round(vertices[i] * 1000.0);
        const uint64_t key = detail::mix64(uint64_t(int64_t(q.x)) * 73856093ULL ^ uint64_t(int64_t(q.y)) * 19349663ULL ^
                                           uint64_t(int64_t(q.z)) * 83492791ULL);
        m.weld[i] = seen.emplace(key, uint32_t(i)).first->second;
    }
}

/// 2. Per-triangle geometry: flat, ramp, steep or wall, from the angle between the normal and ±Z (the winding of game
///    meshes is not trusted; the scanner decides floor or ceiling from the side a ray comes from).
void classifyTriangles(MeshAnalysis& m, double maxWalkSlopeDeg) {
    const size_t nt = m.obj.triangles.size();
    m.nrm.resize(nt);
    m.area.resize(nt);
    m.kind.resize(nt);
    const double cosFlat = std::cos(FLAT_DEG * M_PI / 180), cosWalk = std::cos(maxWalkSlopeDeg * M_PI / 180);
    const double cosWall = std::cos(WALL_MIN_DEG * M_PI / 180);
    for (size_t t = 0; t < nt; ++t) {
        const auto& tr = m.obj.triangles[t];
        const auto& v = m.obj.vertices;
        const glm::dvec3 c = glm::cross(v[tr.y] - v[tr.x], v[tr.z] - v[tr.x]);
        m.area[t] = glm::length(c) / 2;
        m.nrm[t] = c / (2 * m.area[t]);
        const double az = std::abs(m.nrm[t].z);
        m.kind[t] = az >= cosFlat ? 'f' : az >= cosWalk ? 'r' : az <= cosWall ? 'w' : 's';
    }
}

/// 3. Walk pieces: flat triangles at one height, or ramp triangles, joined through shared (welded) vertices.
void findWalkPieces(MeshAnalysis& m) {
    const auto& obj = m.obj;
    const auto& kind = m.kind;
    const size_t nt = obj.triangles.size();
    Dsu dsu(nt);
    {
        std::unordered_map<uint32_t, std::vector<uint32_t>> byVertex;
        for (size_t t = 0; t < nt; ++t)
            if (kind[t] == 'f' || kind[t] == 'r')
                for (uint32_t v : {obj.triangles[t].x, obj.triangles[t].y, obj.triangles[t].z})
                    byVertex[m.weld[v]].push_back(uint32_t(t));
        for (auto& [v, ts] : byVertex)
            for (size_t i = 1; i < ts.size(); ++i) {
                const uint32_t a = ts[0], b = ts[i];
                if (kind[a] != kind[b]) continue;
                if (kind[a] == 'f') {
                    const double za = obj.vertices[obj.triangles[a].x].z, zb = obj.vertices[obj.triangles[b].x].z;
                    if (std::abs(za - zb) > 0.02) continue;
                }
                dsu.join(a, b);
            }
    }
    std::map<uint32_t, size_t> compOf;
    for (size_t t = 0; t < nt; ++t) {
        if (kind[t] != 'f' && kind[t] != 'r') continue;
        const uint32_t r = dsu.find(uint32_t(t));
        auto [it, isNew] = compOf.emplace(r, m.comps.size());
        if (isNew) m.comps.emplace_back();
        auto& c = m.comps[it->second];
        c.tris.push_back(uint32_t(t));
        c.flat = kind[t] == 'f';
        c.cls = c.flat ? SC::Floor : SC::Ramp;
        c.area += m.area[t];
        for (uint32_t v : {obj.triangles[t].x, obj.triangles[t].y, obj.triangles[t].z}) {
            const auto& p = obj.vertices[v];
            c.box.add({p.x, p.y});
            c.zMin = std::min(c.zMin, p.z), c.zMax = std::max(c.zMax, p.z);
        }
        const auto& tr = obj.triangles[t];
        c.zSum += m.area[t] * (obj.vertices[tr.x].z + obj.vertices[tr.y].z + obj.vertices[tr.z].z) / 3;
    }
}

/// 4. Stairs: chains of at least three small flat pieces that touch in plan and rise by a riser height.
void findStairs(MeshAnalysis& m) {
    auto& comps = m.comps;
    std::vector<size_t> cand;
    for (size_t i = 0; i < comps.size(); ++i)
        if (comps[i].flat && comps[i].area < TREAD_MAX_AREA) cand.push_back(i);
    Dsu chains(cand.size());
    for (size_t a = 0; a < cand.size(); ++a)
        for (size_t b = a + 1; b < cand.size(); ++b) {
            const auto &ca = comps[cand[a]], &cb = comps[cand[b]];
            const double dz = std::abs(ca.z() - cb.z());
            if (dz >= RISER_MIN && dz <= RISER_MAX && ca.box.touches(cb.box, TOUCH))
                chains.join(uint32_t(a), uint32_t(b));
        }
    std::map<uint32_t, std::vector<size_t>> chainMembers;
    for (size_t a = 0; a < cand.size(); ++a) chainMembers[chains.find(uint32_t(a))].push_back(cand[a]);
    for (auto& [r, members] : chainMembers)
        if (int(members.size()) >= MIN_STAIR_TREADS) {
            for (size_t i : members) comps[i].cls = SC::StairTread;
            std::sort(members.begin(), members.end(), [&](size_t x, size_t y) { return comps[x].z() < comps[y].z(); });
            m.stairs.push_back(members);
        }
}

/// 5. Ids (walk surfaces by decreasing area, 1..999; the rest of the tiny pieces get none) and the triangles'
///    labels, risers among the walls included.
void labelTriangles(MeshAnalysis& m, TriangleMesh& mesh) {
    auto& comps = m.comps;
    const auto& obj = m.obj;
    const size_t nt = obj.triangles.size();
    std::vector<size_t> order(comps.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return comps[a].area > comps[b].area; });
    for (size_t k = 0; k < order.size() && k + 1 < size_t(OBJECT_ID_BASE); ++k) comps[order[k]].id = int(k + 1);

    mesh.triClass.assign(nt, SC::Other);
    mesh.triInstance.assign(nt, 0);
    mesh.triTwoSided.assign(nt, 0);
    for (const auto& c : comps)
        for (uint32_t t : c.tris) {
            mesh.triClass[t] = c.cls;
            mesh.triInstance[t] = c.id;
            mesh.triTwoSided[t] = 1;
        }
    // Risers: wall faces no taller than a riser that sit between the treads of a stair.
    std::vector<Box2> treadBoxes;
    std::vector<std::pair<double, double>> treadZ;
    for (const auto& c : comps)
        if (c.cls == SC::StairTread) treadBoxes.push_back(c.box), treadZ.push_back({c.zMin, c.zMax});
    for (size_t t = 0; t < nt; ++t) {
        if (m.kind[t] == 'f' || m.kind[t] == 'r') continue;
        mesh.triClass[t] = m.kind[t] == 'w' ? SC::Wall : SC::Other;
        if (m.kind[t] != 'w') continue;
        const auto& tr = obj.triangles[t];
        Box2 b;
        double z0 = 1e300, z1 = -1e300;
        for (uint32_t v : {tr.x, tr.y, tr.z}) {
            b.add({obj.vertices[v].x, obj.vertices[v].y});
            z0 = std::min(z0, obj.vertices[v].z), z1 = std::max(z1, obj.vertices[v].z);
        }
        if (z1 - z0 > RISER_MAX + 0.01) continue;
        for (size_t k = 0; k < treadBoxes.size(); ++k)
            if (treadBoxes[k].touches(b, TOUCH) && std::abs(z1 - treadZ[k].second) < 0.02) {
                mesh.triClass[t] = SC::StairRiser;
                break;
            }
    }
}

/// 6. Truth: surfaces (plan bounding boxes; exact triangles are in the PLY labels), stairs.
void addTruth(const MeshAnalysis& m, SceneTruth& truth) {
    const auto& comps = m.comps;
    for (const auto& c : comps) {
        if (c.id == 0) continue;
        TruthSurface s;
        s.id = c.id;
        s.kind = c.cls == SC::StairTread ? "stair_tread" : c.cls == SC::Ramp ? "mesh_ramp" : "mesh_floor";
        s.name = s.kind + " " + std::to_string(c.id);
        s.area = c.area;
        s.zMin = c.zMin, s.zMax = c.zMax;
        s.patches.push_back(
            {{c.box.x0, c.box.y0, c.box.x1, c.box.y1}, c.flat ? c.z() : c.zMin, c.flat ? c.z() : c.zMax, Dir::PosX});
        truth.surfaces.push_back(s);
    }
    for (size_t k = 0; k < m.stairs.size(); ++k) {
        const auto& stair = m.stairs[k];
        TruthStair ts;
        ts.name = "stairs " + std::to_string(k + 1);
        for (size_t i : stair) ts.treadIds.push_back(comps[i].id);
        ts.risers = int(stair.size()) + 1;
        ts.baseZ = comps[stair.front()].z();
        ts.topZ = comps[stair.back()].z();
        ts.riser = stair.size() > 1 ? (ts.topZ - ts.baseZ) / double(stair.size() - 1) : 0;
        double depth = 0;
        for (size_t i : stair) depth += std::min(comps[i].box.x1 - comps[i].box.x0, comps[i].box.y1 - comps[i].box.y0);
        ts.tread = depth / double(stair.size());
        truth.stairs.push_back(ts);
    }
}

/// The directions a station's rays are cast in: the six axes, then four diagonals.
const glm::dvec3 STATION_RAYS[] = {{1, 0, 0},
                                   {-1, 0, 0},
                                   {0, 1, 0},
                                   {0, -1, 0},
                                   {0, 0, 1},
                                   {0, 0, -1},
                                   glm::normalize(glm::dvec3(1, 1, 1)),
                                   glm::normalize(glm::dvec3(-1, 1, -1)),
                                   glm::normalize(glm::dvec3(1, -1, -1)),
                                   glm::normalize(glm::dvec3(-1, -1, 1))};

/// 7a. Given stations: each at least 5 cm from any surface and not inside the geometry.
host::Status checkStations(const RayQuery& rq, const MeshSceneConfig& cfg, const std::filesystem::path& path,
                           std::vector<StationSpec>& stations) {
    for (size_t i = 0; i < cfg.stations.size(); ++i) {
        const glm::dvec3 p = cfg.stations[i];
        int hits = 0, back = 0;
        for (auto d : STATION_RAYS)
            if (auto h = rq.cast(p, d, 1e4)) {
                ++hits;
                back += h->backFace;
                if (h->t < 0.05)
                    return host::Error::badInput(path.string() + ": station " + fmt(p) + " is " +
                                                 "closer than 5 cm to a surface");
            }
        // From inside a closed solid every ray meets the back of a face.
        if (hits >= 8 && back * 10 >= hits * 7)
            return host::Error::badInput(path.string() + ": station " + fmt(p) +
                                         " is inside the mesh's geometry (inside a wall or solid)");
        stations.push_back({"S" + std::to_string(i + 1), p, 0});
    }
    return host::Ok{};
}

/// 7b. Stations spread over the large floors by farthest-point sampling, each with headroom above and its own floor
///     right below, and one on the treads of each stair.
host::Status placeStations(const MeshAnalysis& m, const RayQuery& rq, const MeshSceneConfig& cfg,
                           const std::filesystem::path& path, std::vector<StationSpec>& stations) {
    const auto& comps = m.comps;
    const auto& obj = m.obj;
    detail::Rng rng(12345);
    std::vector<std::pair<glm::dvec3, double>> cands; // position, area weight of its floor
    // Only floors whose winding faces up: the top of a ceiling slab is a roof, not a floor to set up on.
    auto facesUp = [&](const Component& c) {
        double up = 0;
        for (uint32_t t : c.tris) up += m.nrm[t].z > 0 ? m.area[t] : -m.area[t];
        return up > 0;
    };
    // Stations on the treads of each stair (a quarter and three quarters up long ones, else the middle), so every
    // staircase, spiral ones included, is scanned from inside.
    std::vector<size_t> stairTread;
    for (const auto& st : m.stairs) {
        if (st.size() >= 8) {
            stairTread.push_back(st[st.size() / 4]);
            stairTread.push_back(st[3 * st.size() / 4]);
        } else {
            stairTread.push_back(st[st.size() / 2]);
        }
    }
    for (size_t ci = 0; ci < comps.size(); ++ci) {
        const auto& c = comps[ci];
        const bool isStairStation = std::find(stairTread.begin(), stairTread.end(), ci) != stairTread.end();
        if (!isStairStation && (!c.flat || c.cls == SC::StairTread || c.area < 4.0 || !facesUp(c))) continue;
        const int samples = isStairStation ? 16 : std::clamp(int(c.area / 10.0), 4, 200);
        std::vector<double> cum;
        double acc = 0;
        for (uint32_t t : c.tris) cum.push_back(acc += m.area[t]);
        for (int s = 0; s < samples; ++s) {
            const double pick = rng.uniform() * acc;
            const uint32_t t = c.tris[size_t(std::lower_bound(cum.begin(), cum.end(), pick) - cum.begin())];
            double u = rng.uniform(), v = rng.uniform();
            if (u + v > 1) u = 1 - u, v = 1 - v;
            const auto& tr = obj.triangles[t];
            const glm::dvec3 fp = obj.vertices[tr.x] + u * (obj.vertices[tr.y] - obj.vertices[tr.x]) +
                                  v * (obj.vertices[tr.z] - obj.vertices[tr.x]);
            // On stairs the scanner stands lower: headroom over a flight is often barely 2 m.
            const double h = isStairStation ? std::min(1.2, cfg.stationHeight) : cfg.stationHeight;
            const glm::dvec3 st = fp + glm::dvec3(0, 0, h);
            auto up = rq.cast(fp + glm::dvec3(0, 0, 0.02), {0, 0, 1}, h + 0.4);
            if (up) continue; // no headroom
            auto down = rq.cast(st, {0, 0, -1}, h + 0.1);
            if (!down || std::abs(down->t - h) > 0.03) continue;
            bool clear = true; // keep 0.3 m from walls so the scanner does not stand in one
            for (int k = 0; k < 4 && clear; ++k)
                if (rq.cast(st, STATION_RAYS[k], 0.3)) clear = false;
            if (clear) {
                cands.push_back({st, isStairStation ? -1.0 : c.area});
                if (isStairStation) break; // one station per chosen tread
            }
        }
    }
    if (cands.empty())
        return host::Error::badInput(path.string() + ": found no floor with room for a scanner station "
                                                     "(give --station X,Y,Z)");
    // The first valid candidate of each stair, then start on the biggest floor and always take the candidate
    // farthest from those chosen.
    std::vector<double> dist(cands.size(), 1e300);
    auto choose = [&](size_t pick) {
        stations.push_back({"S" + std::to_string(stations.size() + 1), cands[pick].first, 0});
        for (size_t i = 0; i < cands.size(); ++i)
            dist[i] = std::min(dist[i], glm::length(cands[i].first - cands[pick].first));
    };
    for (size_t i = 0; i < cands.size(); ++i)
        if (cands[i].second < 0) choose(i);
    size_t first = 0;
    for (size_t i = 1; i < cands.size(); ++i)
        if (cands[i].second > cands[first].second) first = i;
    size_t pick = first;
    while (int(stations.size()) < cfg.maxStations + int(stairTread.size())) {
        if (dist[pick] < 3.0) break;
        choose(pick);
        pick = size_t(std::max_element(dist.begin(), dist.end()) - dist.begin());
    }
    return host::Ok{};
}

} // namespace

host::Result<BuiltScene> loadMeshScene(host::Context& ctx, const MeshSceneConfig& cfg,
                                       const std::filesystem::path& path) {
    host::ScopedTimer timer(ctx, "mesh scene");
    auto obj = readObj(path, cfg.yUp);
    if (!obj) return obj.error();
    BuiltScene out;
    out.name = path.stem().string();
    out.scanner = cfg.scanner;
    out.truth.scene = out.name;
    auto& mesh = out.mesh;
    const size_t nt = obj->triangles.size();

    // 1.–6. Welding, triangle kinds, walk pieces, stairs, labels and truth.
    MeshAnalysis m{*obj, {}, {}, {}, {}, {}, {}};
    weldVertices(m);
    for (const auto& v : obj->vertices) mesh.vertices.emplace_back(v);
    mesh.triangles = obj->triangles;
    classifyTriangles(m, cfg.maxWalkSlopeDeg);
    findWalkPieces(m);
    findStairs(m);
    labelTriangles(m, mesh);
    addTruth(m, out.truth);

    // 7. Stations: given ones are checked; otherwise placed on the floors and stairs.
    auto rq = RayQuery::create(mesh);
    if (!rq) return rq.error();
    if (!cfg.stations.empty())
        WS_TRY(checkStations(*rq, cfg, path, out.stations));
    else
        WS_TRY(placeStations(m, *rq, cfg, path, out.stations));
    out.truth.stations = out.stations;
    ctx.info(out.name + ": " + std::to_string(nt) + " triangles, " + std::to_string(m.comps.size()) + " walk pieces, " +
             std::to_string(m.stairs.size()) + " stairs, " + std::to_string(out.stations.size()) + " stations");
    return out;
}

} // namespace scenes
