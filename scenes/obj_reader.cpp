#include "obj_reader.h"

#include <glm/geometric.hpp>

#include <charconv>
#include <cmath>
#include <fstream>
#include <string>
#include <string_view>

namespace scenes {
namespace {

std::string_view nextToken(std::string_view& s) {
    size_t i = 0;
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t' && s[j] != '\r') ++j;
    std::string_view t = s.substr(i, j - i);
    s = s.substr(j);
    return t;
}

bool parseDouble(std::string_view t, double& out) {
    // from_chars for double is in libstdc++ 11+; strtod would depend on the locale.
    auto r = std::from_chars(t.data(), t.data() + t.size(), out);
    return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

} // namespace

host::Result<ObjMesh> readObj(const std::filesystem::path& path, bool yUp) {
    const std::string name = path.string();
    std::ifstream f(path, std::ios::binary);
    if (!f) return host::Error::badInput(name + ": cannot open mesh file");
    ObjMesh m;
    std::string line;
    size_t lineNo = 0;
    std::vector<long long> face;
    auto err = [&](const std::string& what) {
        return host::Error::badInput(name + ": line " + std::to_string(lineNo) + ": " + what);
    };
    while (std::getline(f, line)) {
        ++lineNo;
        std::string_view s(line);
        const std::string_view key = nextToken(s);
        if (key == "v") {
            double c[3];
            for (double& x : c) {
                const auto t = nextToken(s);
                if (t.empty() || !parseDouble(t, x)) return err("vertex needs three numbers, got '" + line + "'");
                if (!std::isfinite(x)) return err("vertex coordinate is not finite (NaN or infinity)");
            }
            m.vertices.push_back(yUp ? glm::dvec3(c[0], -c[2], c[1]) : glm::dvec3(c[0], c[1], c[2]));
        } else if (key == "f") {
            face.clear();
            for (auto t = nextToken(s); !t.empty(); t = nextToken(s)) {
                const auto slash = t.find('/');
                const auto num = t.substr(0, slash);
                long long idx = 0;
                auto r = std::from_chars(num.data(), num.data() + num.size(), idx);
                if (r.ec != std::errc() || r.ptr != num.data() + num.size() || idx == 0)
                    return err("bad face index '" + std::string(t) + "'");
                const long long n = (long long)m.vertices.size();
                const long long abs = idx > 0 ? idx - 1 : n + idx;
                if (abs < 0 || abs >= n)
                    return err("face index " + std::to_string(idx) + " is out of range (" + std::to_string(n) +
                               " vertices so far)");
                face.push_back(abs);
            }
            if (face.size() < 3) return err("face with fewer than three vertices");
            for (size_t i = 1; i + 1 < face.size(); ++i) {
                const glm::uvec3 t{unsigned(face[0]), unsigned(face[i]), unsigned(face[i + 1])};
                const auto& a = m.vertices[t.x];
                if (glm::length(glm::cross(m.vertices[t.y] - a, m.vertices[t.z] - a)) < 1e-12) {
                    ++m.degenerate;
                    continue;
                }
                m.triangles.push_back(t);
            }
        }
    }
    if (f.bad()) return host::Error::badInput(name + ": read error");
    if (m.triangles.empty())
        return host::Error::badInput(name + ": the mesh has no triangles (" + std::to_string(m.vertices.size()) +
                                     " vertices, no usable 'f' faces)");
    return m;
}

} // namespace scenes
