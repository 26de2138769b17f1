// graph.bin and graph.json: writing, reading with checks, and the CLI summary.
#include "navgraph/graph_io.h"

#include "model/model_io.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

namespace host {
namespace {

constexpr char MAGIC[8] = {'W', 'S', 'N', 'A', 'V', 'G', 'R', '\0'};
constexpr uint32_t ENDIAN_MARK = 0x01020304u;
constexpr char END_MARK[4] = {'E', 'N', 'D', '!'};
constexpr const char* FORMAT_NAME = "walkscan-navgraph";

// Every number of the configuration, in a fixed order (the binary file's header and the JSON's "config").
struct ConfigField {
    const char* json;
    double NavGraphConfig::*member;
};
const ConfigField CONFIG_FIELDS[] = {
    {"step_height_m", &NavGraphConfig::stepHeight},
    {"body_height_m", &NavGraphConfig::bodyHeight},
    {"cell_size_m", &NavGraphConfig::cellSize},
    {"min_node_radius_m", &NavGraphConfig::minNodeRadius},
    {"barrier_min_height_m", &NavGraphConfig::barrierMinHeight},
    {"stair_riser_min_m", &NavGraphConfig::stairRiserMin},
    {"high_step_max_m", &NavGraphConfig::highStepMax},
    {"slope_limit_rad", &NavGraphConfig::slopeLimit},
    {"slope_min_area_m2", &NavGraphConfig::slopeMinArea},
    {"min_passage_width_m", &NavGraphConfig::minPassageWidth},
    {"min_region_area_m2", &NavGraphConfig::minRegionArea},
    {"max_hole_width_m", &NavGraphConfig::maxHoleWidth},
};

class Writer {
  public:
    template <class T> void put(const T& v) {
        const char* p = reinterpret_cast<const char*>(&v);
        m_buf.append(p, sizeof(T));
    }
    void putIds(const std::vector<uint32_t>& ids) {
        put(uint32_t(ids.size()));
        for (uint32_t i : ids) put(i);
    }
    void raw(const char* p, size_t n) { m_buf.append(p, n); }
    const std::string& bytes() const { return m_buf; }

  private:
    std::string m_buf;
};

class Reader {
  public:
    explicit Reader(std::string bytes) : m_buf(std::move(bytes)) {}
    template <class T> bool get(T& v) {
        if (m_pos + sizeof(T) > m_buf.size()) return false;
        std::memcpy(&v, m_buf.data() + m_pos, sizeof(T));
        m_pos += sizeof(T);
        return true;
    }
    bool raw(char* p, size_t n) {
        if (m_pos + n > m_buf.size()) return false;
        std::memcpy(p, m_buf.data() + m_pos, n);
        m_pos += n;
        return true;
    }
    /// A count of items of `itemBytes` each that must fit in what is left of the file.
    bool count(uint32_t& n, size_t itemBytes) { return get(n) && size_t(n) * itemBytes <= m_buf.size() - m_pos; }
    bool ids(std::vector<uint32_t>& out) {
        uint32_t n;
        if (!count(n, 4)) return false;
        out.resize(n);
        for (auto& i : out)
            if (!get(i)) return false;
        return true;
    }
    size_t pos() const { return m_pos; }
    size_t size() const { return m_buf.size(); }

  private:
    std::string m_buf;
    size_t m_pos = 0;
};

std::string versionMismatch(uint32_t found) {
    return "format version " + std::to_string(found) + ", but this walkscan reads version " +
           std::to_string(NavGraph::FORMAT_VERSION) + "; rebuild the graph (walkscan model) with this version";
}

/// Indices and values a loaded graph must satisfy; errors name `what` and the value. Local coordinates stay within
/// the 100 km the readers accept for a cloud; radii and heights within a building's.
Status checkGraph(const NavGraph& g, const std::string& what) {
    auto bad = [&](const std::string& m) { return Error::badInput(what + ": " + m); };
    auto num = [](double v) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.9g", v);
        return std::string(buf);
    };
    constexpr double MAX_LOCAL = 1e5, MAX_SIZE = 1e4;
    if (!(g.cellSize > 0 && g.cellSize <= 1.0)) return bad("cell size " + num(g.cellSize) + " m is outside (0, 1]");
    for (int a = 0; a < 3; ++a)
        if (!(std::abs(g.origin[a]) <= 1e9)) return bad("origin " + num(g.origin[a]) + " m is outside ±1e9 m");
    for (const auto& f : CONFIG_FIELDS)
        if (!std::isfinite(g.config.*f.member)) return bad(std::string("config ") + f.json + " is not finite");
    if (!(g.freeArea >= 0 && g.freeArea <= 1e10) || !(g.coveredArea >= 0 && g.coveredArea <= 1e10))
        return bad("free or covered area " + num(g.freeArea) + " / " + num(g.coveredArea) + " m² is out of range");
    const uint32_t nn = uint32_t(g.nodes.size()), ne = uint32_t(g.edges.size()), nb = uint32_t(g.barriers.size());
    for (uint32_t i = 0; i < nn; ++i) {
        const auto& n = g.nodes[i];
        const std::string node = "node " + std::to_string(i);
        for (int a = 0; a < 3; ++a) {
            if (!std::isfinite(n.position[a])) return bad(node + " has a position that is not finite");
            if (double(std::abs(n.position[a])) > MAX_LOCAL)
                return bad(node + " has " + "xyz"[a] + " = " + num(n.position[a]) + " m, outside ±100 km");
        }
        if (!std::isfinite(n.radius)) return bad(node + " has a radius that is not finite");
        if (n.radius < 0) return bad(node + " has a negative radius (" + num(n.radius) + " m)");
        if (double(n.radius) > MAX_SIZE) return bad(node + " has a radius of " + num(n.radius) + " m (above 10 km)");
        if (!(n.height >= 0 && double(n.height) <= MAX_SIZE))
            return bad(node + " has a height of " + num(n.height) + " m (not finite, negative or above 10 km)");
    }
    for (uint32_t k = 0; k < ne; ++k) {
        const auto& e = g.edges[k];
        if (e.a >= e.b || e.b >= nn)
            return bad("edge " + std::to_string(k) + " joins nodes " + std::to_string(e.a) + " and " +
                       std::to_string(e.b) + " (of " + std::to_string(nn) + ")");
        for (float v : {e.length, e.minClearance, e.stepUp, e.stepDown, e.slope})
            if (!(double(std::abs(v)) <= 2 * MAX_LOCAL))
                return bad("edge " + std::to_string(k) + " has a value " + num(v) + " that is not finite or too large");
        for (uint32_t b : e.barriers)
            if (b >= nb) return bad("edge " + std::to_string(k) + " names barrier " + std::to_string(b));
    }
    for (uint32_t k = 0; k < nb; ++k) {
        const auto& b = g.barriers[k];
        if (uint8_t(b.kind) > uint8_t(BarrierKind::NarrowPassage))
            return bad("barrier " + std::to_string(k) + " has an unknown kind " + std::to_string(int(b.kind)));
        for (float v : {b.position.x, b.position.y, b.position.z, b.value, b.extent})
            if (!(double(std::abs(v)) <= MAX_LOCAL))
                return bad("barrier " + std::to_string(k) + " has a value " + num(v) +
                           " that is not finite or beyond 100 km");
        for (uint32_t e : b.edges)
            if (e >= ne) return bad("barrier " + std::to_string(k) + " names edge " + std::to_string(e));
        for (uint32_t i : b.nodes)
            if (i >= nn) return bad("barrier " + std::to_string(k) + " names node " + std::to_string(i));
    }
    return Ok{};
}

/// A graph read from a model folder must belong to the model beside it: the content ids agree, and its nodes lie
/// within the model's bounds (so that the grids the route builds over them stay the model's size).
Status checkAgainstModel(const NavGraph& g, const std::filesystem::path& dir, const std::string& what) {
    std::error_code ec;
    if (!std::filesystem::exists(dir / "model.json", ec)) return Ok{}; // a graph on its own (tests, tools)
    auto mj = loadModelJson(dir);
    if (!mj) return mj.error();
    const nlohmann::json& j = *mj;
    if (j.contains("content_id") && j["content_id"].is_string()) {
        const std::string id = j["content_id"].get<std::string>();
        if (g.modelId != id)
            return Error::badInput(what + ": built on another model (model id " +
                                   (g.modelId.empty() ? std::string("none") : g.modelId) + ", model.json has " + id +
                                   "); rebuild the graph with 'walkscan graph " + dir.string() + " --rebuild'");
    }
    if (j.contains("bounds_m")) {
        try {
            const auto& lo = j["bounds_m"].at("min");
            const auto& hi = j["bounds_m"].at("max");
            const glm::dvec3 l(lo.at(0).get<double>(), lo.at(1).get<double>(), lo.at(2).get<double>());
            const glm::dvec3 h(hi.at(0).get<double>(), hi.at(1).get<double>(), hi.at(2).get<double>());
            const double margin = 1.0 + g.config.bodyHeight; // nodes stand on the points, cylinders rise above
            const double reach = glm::length(glm::dvec2(h - l)) + margin;
            for (size_t i = 0; i < g.nodes.size(); ++i) {
                const auto& n = g.nodes[i];
                const glm::dvec3 p(n.position);
                if (glm::any(glm::lessThan(p, l - margin)) || glm::any(glm::greaterThan(p, h + margin)) ||
                    double(n.radius) > reach)
                    return Error::badInput(what + ": node " + std::to_string(i) +
                                           " lies outside the model's bounds (model.json bounds_m)");
            }
        } catch (const nlohmann::json::exception& e) {
            return Error::badInput((dir / "model.json").string() + ": bounds_m: " + e.what());
        }
    }
    return Ok{};
}

Result<std::string> readFile(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) return Error::badInput(file.string() + ": cannot open (no navigation graph in this model folder?)");
    std::ostringstream os;
    os << in.rdbuf();
    if (in.bad()) return Error::runtime(file.string() + ": read failed");
    return os.str();
}

Status writeFile(const std::filesystem::path& file, const std::string& bytes) {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    if (!out) return Error::runtime(file.string() + ": cannot open for writing");
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.close();
    if (!out) return Error::runtime(file.string() + ": write failed");
    return Ok{};
}

} // namespace

nlohmann::json navGraphToJson(const NavGraph& g) {
    using nlohmann::json;
    json j;
    j["format"] = FORMAT_NAME;
    j["version"] = NavGraph::FORMAT_VERSION;
    j["model_id"] = g.modelId;
    j["cell_size_m"] = g.cellSize;
    j["origin"] = {g.origin.x, g.origin.y, g.origin.z};
    j["free_area_m2"] = g.freeArea;
    j["covered_area_m2"] = g.coveredArea;
    json cfg = json::object();
    for (const auto& f : CONFIG_FIELDS) cfg[f.json] = g.config.*f.member;
    j["config"] = cfg;
    json nodes = json::array();
    for (const auto& n : g.nodes)
        nodes.push_back({{"p", {n.position.x, n.position.y, n.position.z}},
                         {"r", n.radius},
                         {"h", n.height},
                         {"surface", n.surfaceId},
                         {"layer", n.layer}});
    j["nodes"] = std::move(nodes);
    json edges = json::array();
    for (const auto& e : g.edges)
        edges.push_back({{"a", e.a},
                         {"b", e.b},
                         {"length_m", e.length},
                         {"min_clearance_m", e.minClearance},
                         {"step_up_m", e.stepUp},
                         {"step_down_m", e.stepDown},
                         {"slope_rad", e.slope},
                         {"stair", e.isStair},
                         {"barriers", e.barriers}});
    j["edges"] = std::move(edges);
    json bars = json::array();
    for (const auto& b : g.barriers)
        bars.push_back({{"kind", barrierKindName(b.kind)},
                        {"p", {b.position.x, b.position.y, b.position.z}},
                        {"value", b.value},
                        {"extent_m", b.extent},
                        {"edges", b.edges},
                        {"nodes", b.nodes}});
    j["barriers"] = std::move(bars);
    return j;
}

Result<NavGraph> navGraphFromJson(const nlohmann::json& j, const std::string& what) {
    if (!j.is_object() || j.value("format", "") != FORMAT_NAME)
        return Error::badInput(what + ": not a walkscan navigation graph (\"format\" is not \"" + FORMAT_NAME + "\")");
    if (!j.contains("version") || !j["version"].is_number_unsigned())
        return Error::badInput(what + ": no \"version\" field");
    if (uint32_t v = j["version"].get<uint32_t>(); v != NavGraph::FORMAT_VERSION)
        return Error::badInput(what + ": " + versionMismatch(v));
    NavGraph g;
    std::string field = "header";
    try {
        g.modelId = j.at("model_id").get<std::string>();
        g.cellSize = j.at("cell_size_m").get<double>();
        const auto& o = j.at("origin");
        g.origin = {o.at(0).get<double>(), o.at(1).get<double>(), o.at(2).get<double>()};
        g.freeArea = j.at("free_area_m2").get<double>();
        g.coveredArea = j.at("covered_area_m2").get<double>();
        for (const auto& f : CONFIG_FIELDS) {
            field = std::string("config.") + f.json;
            g.config.*f.member = j.at("config").at(f.json).get<double>();
        }
        size_t i = 0;
        for (const auto& n : j.at("nodes")) {
            field = "nodes[" + std::to_string(i++) + "]";
            NavNode node;
            const auto& p = n.at("p");
            node.position = {p.at(0).get<float>(), p.at(1).get<float>(), p.at(2).get<float>()};
            node.radius = n.at("r").get<float>();
            node.height = n.at("h").get<float>();
            node.surfaceId = n.at("surface").get<int32_t>();
            node.layer = n.at("layer").get<int32_t>();
            g.nodes.push_back(node);
        }
        i = 0;
        for (const auto& e : j.at("edges")) {
            field = "edges[" + std::to_string(i++) + "]";
            NavEdge edge;
            edge.a = e.at("a").get<uint32_t>();
            edge.b = e.at("b").get<uint32_t>();
            edge.length = e.at("length_m").get<float>();
            edge.minClearance = e.at("min_clearance_m").get<float>();
            edge.stepUp = e.at("step_up_m").get<float>();
            edge.stepDown = e.at("step_down_m").get<float>();
            edge.slope = e.at("slope_rad").get<float>();
            edge.isStair = e.at("stair").get<bool>();
            edge.barriers = e.at("barriers").get<std::vector<uint32_t>>();
            g.edges.push_back(std::move(edge));
        }
        i = 0;
        for (const auto& b : j.at("barriers")) {
            field = "barriers[" + std::to_string(i++) + "]";
            Barrier bar;
            const std::string kind = b.at("kind").get<std::string>();
            bool known = false;
            for (uint8_t k = 0; k <= uint8_t(BarrierKind::NarrowPassage); ++k)
                if (kind == barrierKindName(BarrierKind(k))) bar.kind = BarrierKind(k), known = true;
            if (!known) return Error::badInput(what + ": " + field + ": unknown barrier kind \"" + kind + "\"");
            const auto& p = b.at("p");
            bar.position = {p.at(0).get<float>(), p.at(1).get<float>(), p.at(2).get<float>()};
            bar.value = b.at("value").get<float>();
            bar.extent = b.at("extent_m").get<float>();
            bar.edges = b.at("edges").get<std::vector<uint32_t>>();
            bar.nodes = b.at("nodes").get<std::vector<uint32_t>>();
            g.barriers.push_back(std::move(bar));
        }
    } catch (const nlohmann::json::exception& e) {
        return Error::badInput(what + ": " + field + ": " + e.what());
    }
    WS_TRY(checkGraph(g, what));
    g.finalize();
    return g;
}

Status saveModelWithGraph(const EnvironmentModel& model, const NavGraph* graph, const std::filesystem::path& dir,
                          const nlohmann::json& extra) {
    return saveModel(model, dir, extra, [&](const std::filesystem::path& folder, const std::string& id) -> Status {
        if (!graph) return Ok{};
        return saveNavGraph(*graph, folder, id);
    });
}

Status saveNavGraph(const NavGraph& g, const std::filesystem::path& dir, const std::string& modelIdIn) {
    const std::string& modelId = modelIdIn.empty() ? g.modelId : modelIdIn;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return Error::runtime(dir.string() + ": cannot create folder: " + ec.message());
    Writer w;
    w.raw(MAGIC, sizeof MAGIC);
    w.put(NavGraph::FORMAT_VERSION);
    w.put(ENDIAN_MARK);
    w.put(g.cellSize);
    w.put(g.origin.x), w.put(g.origin.y), w.put(g.origin.z);
    w.put(g.freeArea), w.put(g.coveredArea);
    w.put(uint32_t(modelId.size()));
    w.raw(modelId.data(), modelId.size());
    w.put(uint32_t(std::size(CONFIG_FIELDS)));
    for (const auto& f : CONFIG_FIELDS) w.put(g.config.*f.member);
    w.put(uint32_t(g.nodes.size()));
    for (const auto& n : g.nodes) {
        w.put(n.position.x), w.put(n.position.y), w.put(n.position.z);
        w.put(n.radius), w.put(n.height), w.put(n.surfaceId), w.put(n.layer);
    }
    w.put(uint32_t(g.edges.size()));
    for (const auto& e : g.edges) {
        w.put(e.a), w.put(e.b);
        w.put(e.length), w.put(e.minClearance), w.put(e.stepUp), w.put(e.stepDown), w.put(e.slope);
        w.put(uint8_t(e.isStair));
        w.putIds(e.barriers);
    }
    w.put(uint32_t(g.barriers.size()));
    for (const auto& b : g.barriers) {
        w.put(uint8_t(b.kind));
        w.put(b.position.x), w.put(b.position.y), w.put(b.position.z);
        w.put(b.value), w.put(b.extent);
        w.putIds(b.edges);
        w.putIds(b.nodes);
    }
    w.raw(END_MARK, sizeof END_MARK);
    WS_TRY(writeFile(dir / GRAPH_BIN_FILE, w.bytes()));
    nlohmann::json j = navGraphToJson(g);
    j["model_id"] = modelId;
    return writeFile(dir / GRAPH_JSON_FILE, j.dump(1) + "\n");
}

Result<NavGraph> loadNavGraph(const std::filesystem::path& dir) {
    const auto file = dir / GRAPH_BIN_FILE;
    const std::string what = file.string();
    auto bytes = readFile(file);
    if (!bytes) return bytes.error();
    Reader r(std::move(*bytes));
    auto truncated = [&](const char* part) {
        return Error::badInput(what + ": truncated or corrupt at byte " + std::to_string(r.pos()) + " of " +
                               std::to_string(r.size()) + " (reading " + part + ")");
    };
    char magic[8];
    if (!r.raw(magic, 8) || std::memcmp(magic, MAGIC, 8) != 0)
        return Error::badInput(what + ": not a walkscan navigation graph (wrong magic bytes)");
    uint32_t version = 0, endian = 0;
    if (!r.get(version) || !r.get(endian)) return truncated("the header");
    if (version != NavGraph::FORMAT_VERSION) return Error::badInput(what + ": " + versionMismatch(version));
    if (endian != ENDIAN_MARK) return Error::badInput(what + ": written on a machine of the other byte order");
    NavGraph g;
    uint32_t nConfig = 0;
    if (!r.get(g.cellSize) || !r.get(g.origin.x) || !r.get(g.origin.y) || !r.get(g.origin.z) || !r.get(g.freeArea) ||
        !r.get(g.coveredArea))
        return truncated("the header");
    uint32_t idLength = 0;
    if (!r.count(idLength, 1) || idLength > 256) return truncated("the model id");
    g.modelId.resize(idLength);
    if (!r.raw(g.modelId.data(), idLength) || !r.get(nConfig)) return truncated("the header");
    if (nConfig != std::size(CONFIG_FIELDS))
        return Error::badInput(what + ": " + std::to_string(nConfig) + " configuration values, expected " +
                               std::to_string(std::size(CONFIG_FIELDS)));
    for (const auto& f : CONFIG_FIELDS)
        if (!r.get(g.config.*f.member)) return truncated("the configuration");
    uint32_t n = 0;
    if (!r.count(n, 28)) return truncated("the node count");
    g.nodes.resize(n);
    for (auto& node : g.nodes)
        if (!r.get(node.position.x) || !r.get(node.position.y) || !r.get(node.position.z) || !r.get(node.radius) ||
            !r.get(node.height) || !r.get(node.surfaceId) || !r.get(node.layer))
            return truncated("the nodes");
    if (!r.count(n, 33)) return truncated("the edge count");
    g.edges.resize(n);
    for (auto& e : g.edges) {
        uint8_t stair = 0;
        if (!r.get(e.a) || !r.get(e.b) || !r.get(e.length) || !r.get(e.minClearance) || !r.get(e.stepUp) ||
            !r.get(e.stepDown) || !r.get(e.slope) || !r.get(stair) || !r.ids(e.barriers))
            return truncated("the edges");
        e.isStair = stair != 0;
    }
    if (!r.count(n, 29)) return truncated("the barrier count");
    g.barriers.resize(n);
    for (auto& b : g.barriers) {
        uint8_t kind = 0;
        if (!r.get(kind) || !r.get(b.position.x) || !r.get(b.position.y) || !r.get(b.position.z) || !r.get(b.value) ||
            !r.get(b.extent) || !r.ids(b.edges) || !r.ids(b.nodes))
            return truncated("the barriers");
        b.kind = BarrierKind(kind);
    }
    char end[4];
    if (!r.raw(end, 4) || std::memcmp(end, END_MARK, 4) != 0) return truncated("the end mark");
    if (r.pos() != r.size())
        return Error::badInput(what + ": " + std::to_string(r.size() - r.pos()) + " unexpected bytes after the end");
    WS_TRY(checkGraph(g, what));
    WS_TRY(checkAgainstModel(g, dir, what));
    g.finalize();
    return g;
}

Result<NavGraph> loadNavGraphJson(const std::filesystem::path& dir) {
    const auto file = dir / GRAPH_JSON_FILE;
    auto text = readFile(file);
    if (!text) return text.error();
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(*text);
    } catch (const nlohmann::json::exception& e) {
        return Error::badInput(file.string() + ": " + e.what());
    }
    auto g = navGraphFromJson(j, file.string());
    if (!g) return g.error();
    WS_TRY(checkAgainstModel(*g, dir, file.string()));
    return g;
}

nlohmann::json navGraphSummary(const NavGraph& g) {
    using nlohmann::json;
    json j;
    j["nodes"] = g.nodes.size();
    j["edges"] = g.edges.size();
    std::vector<size_t> sizes(g.componentCount, 0);
    for (const auto& n : g.nodes) ++sizes[size_t(n.component)];
    std::sort(sizes.rbegin(), sizes.rend());
    j["components"] = {{"count", g.componentCount}, {"node_counts", sizes}};
    size_t stairs = 0;
    for (const auto& e : g.edges) stairs += e.isStair;
    j["stair_edges"] = stairs;
    j["free_area_m2"] = g.freeArea;
    j["covered_area_m2"] = g.coveredArea;
    j["cell_size_m"] = g.cellSize;
    j["step_height_m"] = g.config.stepHeight;
    std::map<std::string, size_t> byKind;
    json list = json::array();
    for (const auto& b : g.barriers) {
        ++byKind[barrierKindName(b.kind)];
        json item = {
            {"kind", barrierKindName(b.kind)},
            {"position", {b.position.x, b.position.y, b.position.z}},
            {"position_world",
             {g.origin.x + double(b.position.x), g.origin.y + double(b.position.y), g.origin.z + double(b.position.z)}},
            {"extent_m", b.extent},
            {"edges", b.edges.size()}};
        if (b.kind == BarrierKind::SteepSlope)
            item["slope_deg"] = double(b.value) * 180.0 / 3.14159265358979323846;
        else if (b.kind == BarrierKind::NarrowPassage)
            item["width_m"] = b.value;
        else
            item["height_m"] = b.value;
        list.push_back(std::move(item));
    }
    j["barriers"] = {{"count", g.barriers.size()}, {"by_kind", byKind}, {"list", list}};
    return j;
}

} // namespace host
