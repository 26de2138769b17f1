#include "route/profile.h"

#include "core/json_file.h"
#include "core/parse.h"

#include <nlohmann/json.hpp>

namespace host {

std::vector<AbilityProfile> builtinProfiles() {
    AbilityProfile adult;
    AbilityProfile elderly{"elderly", 0.17, 0.17, 0.70, true, 8.0, 0.9, 0.27, true};
    // Wheelchair: ADA 2010 §303 (changes in level ≤ 1/2 in. bevelled, we take 2 cm), §404.2.3 (door clear width
    // ≥ 32 in. ≈ 0.815 m, we take 0.80 m), §405.2 (ramp slope ≤ 1:12).
    AbilityProfile wheelchair{"wheelchair", 0.02, 0.02, 0.80, false, 4.8, 0.8, 0.35};
    return {adult, elderly, wheelchair};
}

Result<AbilityProfile> loadProfile(const std::string& nameOrFile) {
    for (const auto& p : builtinProfiles())
        if (p.name == nameOrFile) return p;
    std::filesystem::path path(nameOrFile);
    if (!std::filesystem::exists(path)) {
        std::string names;
        for (const auto& p : builtinProfiles()) names += (names.empty() ? "" : ", ") + p.name;
        return Error::badInput("profile '" + nameOrFile + "' is neither a built-in profile (" + names + ") nor a file");
    }
    auto parsed = readJsonFile(path);
    if (!parsed) return parsed.error();
    nlohmann::json j = std::move(*parsed);
    if (!j.is_object()) return Error::badInput(path.string() + ": a profile is a JSON object");
    AbilityProfile p;
    p.name = path.stem().string();
    auto num = [&](const char* key, double& field, double lo, double hi) -> Status {
        if (!j.contains(key)) return Ok{};
        if (!j[key].is_number()) return Error::badInput(path.string() + ": '" + key + "' must be a number");
        const double v = j[key].get<double>();
        if (!(v >= lo && v <= hi))
            return Error::badInput(path.string() + ": '" + key + "' = " + std::to_string(v) + " is outside [" +
                                   std::to_string(lo) + ", " + std::to_string(hi) + "]");
        field = v;
        return Ok{};
    };
    if (j.contains("name") && j["name"].is_string()) p.name = j["name"].get<std::string>();
    WS_TRY(num("max_step_up", p.maxStepUp, 0, 0.5));
    WS_TRY(num("max_step_down", p.maxStepDown, 0, 0.5));
    WS_TRY(num("min_passage_width", p.minPassageWidth, 0.2, 3));
    WS_TRY(num("max_slope_deg", p.maxSlopeDeg, 0, 45));
    WS_TRY(num("walking_speed", p.walkingSpeed, 0.01, 3));
    WS_TRY(num("body_half_width", p.bodyHalfWidth, 0.1, 0.8));
    if (j.contains("may_use_stairs")) {
        if (!j["may_use_stairs"].is_boolean())
            return Error::badInput(path.string() + ": 'may_use_stairs' must be true or false");
        p.mayUseStairs = j["may_use_stairs"].get<bool>();
    }
    if (j.contains("stair_step_to")) {
        if (!j["stair_step_to"].is_boolean())
            return Error::badInput(path.string() + ": 'stair_step_to' must be true or false");
        p.stairStepTo = j["stair_step_to"].get<bool>();
    }
    return p;
}

Result<PreferenceWeights> parsePreference(const std::string& text) {
    PreferenceWeights w;
    w.name = text;
    if (text == "shortest") return w;
    if (text == "fewest-turns") {
        w.turns = 2.0;
        return w;
    }
    if (text == "widest") {
        w.narrowest = 100.0;
        return w;
    }
    if (text == "avoid-stairs") {
        w.stairs = 20.0;
        return w;
    }
    if (text.find('=') == std::string::npos)
        return Error::badInput("--prefer: '" + text +
                               "' is not shortest, fewest-turns, widest, avoid-stairs or weights "
                               "like length=1,turns=0.5");
    w = PreferenceWeights{};
    w.name = "weights";
    w.length = 0;
    size_t start = 0;
    while (start <= text.size()) {
        size_t end = text.find(',', start);
        if (end == std::string::npos) end = text.size();
        const std::string item = text.substr(start, end - start);
        const size_t eq = item.find('=');
        if (eq == std::string::npos) return Error::badInput("--prefer: '" + item + "' is not name=weight");
        const std::string key = item.substr(0, eq);
        auto v = parseDouble(item.substr(eq + 1), "--prefer " + key);
        if (!v) return v.error();
        if (*v < 0) return Error::badInput("--prefer " + key + ": weights are non-negative");
        if (key == "length")
            w.length = *v;
        else if (key == "turns")
            w.turns = *v;
        else if (key == "narrow" || key == "widest")
            w.narrow = *v;
        else if (key == "stairs")
            w.stairs = *v;
        else if (key == "barriers")
            w.barriers = *v;
        else if (key == "narrowest")
            w.narrowest = *v;
        else
            return Error::badInput("--prefer: unknown cost term '" + key +
                                   "' (length, turns, narrow, stairs, barriers, narrowest)");
        start = end + 1;
    }
    if (w.length + w.turns + w.narrow + w.stairs + w.barriers + w.narrowest <= 0)
        return Error::badInput("--prefer: at least one weight must be positive");
    return w;
}

} // namespace host
