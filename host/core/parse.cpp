#include "core/parse.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <vector>

namespace host {

namespace {
std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    return s;
}
} // namespace

Result<double> parseDouble(std::string_view text, std::string_view what) {
    std::string_view t = trim(text);
    if (!t.empty() && t.front() == '+') t.remove_prefix(1);
    double v = 0;
    auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || ec != std::errc() || ptr != t.data() + t.size())
        return Error::badInput(std::string(what) + ": '" + std::string(text) + "' is not a number");
    if (!std::isfinite(v)) return Error::badInput(std::string(what) + ": '" + std::string(text) + "' is not finite");
    return v;
}

Result<long long> parseInteger(std::string_view text, std::string_view what, long long minValue, long long maxValue) {
    std::string_view t = trim(text);
    long long v = 0;
    auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || ec != std::errc() || ptr != t.data() + t.size())
        return Error::badInput(std::string(what) + ": '" + std::string(text) + "' is not a whole number");
    if (v < minValue || v > maxValue)
        return Error::badInput(std::string(what) + ": " + std::to_string(v) + " is outside [" +
                               std::to_string(minValue) + ", " + std::to_string(maxValue) + "]");
    return v;
}

Result<glm::dvec3> parseVec3(std::string_view text, std::string_view what) {
    std::vector<std::string_view> parts;
    size_t start = 0;
    for (size_t i = 0; i <= text.size(); ++i) {
        if (i == text.size() || text[i] == ',') {
            parts.push_back(text.substr(start, i - start));
            start = i + 1;
        }
    }
    if (parts.size() != 3)
        return Error::badInput(std::string(what) + ": '" + std::string(text) + "' is not three numbers X,Y,Z");
    glm::dvec3 v;
    for (int i = 0; i < 3; ++i) {
        auto r = parseDouble(parts[static_cast<size_t>(i)], what);
        if (!r) return r.error();
        v[i] = *r;
    }
    return v;
}

std::string formatMetres(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f m", v);
    return buf;
}

std::string formatVec3(const glm::dvec3& v, int decimals) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "%.*f,%.*f,%.*f", decimals, v.x, decimals, v.y, decimals, v.z);
    return buf;
}

} // namespace host
