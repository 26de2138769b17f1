#include "walk/stair_peaks.h"

#include "dhm/dhm.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace host {

namespace {
constexpr double DEG = 57.29577951308232;
constexpr int MIN_STEPS = 6;

std::vector<int> modeSteps(const WalkResult& w, StepMode mode) {
    std::vector<int> steps;
    for (const auto& s : w.steps)
        if (s.mode == mode) steps.push_back(s.index);
    return steps;
}
} // namespace

const StairNorms& camargoStairNorms(StepMode mode) {
    static const StairNorms ascent{{54.5, 5.3}, {85.8, 5.4}, {13.9, 2.9}, {-12.1, 5.2}};
    static const StairNorms descent{{31.2, 3.6}, {87.0, 5.7}, {25.8, 3.6}, {-29.1, 4.5}};
    return mode == StepMode::StairsUp ? ascent : descent;
}

bool withinStairNorm(double v, const StairNorm& n, double sds) {
    return std::abs(v - n.mean) <= sds * n.sd;
}

StairPeaks stepPeaks(const WalkResult& w, int first, int last) {
    StairPeaks p;
    p.steps = std::max(0, last - first + 1);
    const DhmPose neutral = dhmForwardKinematics(w.motion.body, DhmPosture{});
    auto angle = [](const glm::dvec3& a, const glm::dvec3& b) {
        return std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0));
    };
    double neutralAnkle[2];
    for (int s = 0; s < 2; ++s) {
        const int o = s * 6;
        const glm::dvec3 shank =
            neutral.position[size_t(int(DhmPoint::AnkleL) + o)] - neutral.position[size_t(int(DhmPoint::KneeL) + o)];
        const glm::dvec3 foot =
            neutral.position[size_t(int(DhmPoint::ToeL) + o)] - neutral.position[size_t(int(DhmPoint::AnkleL) + o)];
        neutralAnkle[s] = angle(-shank, foot);
    }
    for (size_t f = 0; f < w.motion.frames.size() && f < w.stepOfFrame.size(); ++f) {
        const int si = w.stepOfFrame[f];
        if (si < first || si > last) continue;
        const DhmPose pose = dhmForwardKinematics(w.motion.body, w.motion.frames[f]);
        const glm::dvec3 fwd(std::cos(w.headingOfFrame[f]), std::sin(w.headingOfFrame[f]), 0), up(0, 0, 1);
        // The neutral thigh lies along the pelvis's down axis.
        const glm::dvec3 across =
            glm::normalize(pose.position[size_t(DhmPoint::HipL)] - pose.position[size_t(DhmPoint::HipR)]);
        glm::dvec3 pelvisUp = pose.position[size_t(DhmPoint::Lumbar)] - pose.position[size_t(DhmPoint::Pelvis)];
        pelvisUp = glm::normalize(pelvisUp - across * glm::dot(pelvisUp, across));
        const glm::dvec3 pelvisFwd = glm::cross(across, pelvisUp);
        for (int s = 0; s < 2; ++s) {
            const int o = s * 6;
            const glm::dvec3 hip = pose.position[size_t(int(DhmPoint::HipL) + o)];
            const glm::dvec3 knee = pose.position[size_t(int(DhmPoint::KneeL) + o)];
            const glm::dvec3 ankle = pose.position[size_t(int(DhmPoint::AnkleL) + o)];
            const glm::dvec3 toe = pose.position[size_t(int(DhmPoint::ToeL) + o)];
            auto sag = [&](const glm::dvec3& v) { return glm::dvec3(glm::dot(v, fwd), 0, glm::dot(v, up)); };
            const glm::dvec3 thigh = sag(knee - hip), shank = sag(ankle - knee), foot = sag(toe - ankle);
            const double dorsi = (neutralAnkle[s] - angle(-shank, foot)) * DEG;
            const glm::dvec3 t = knee - hip;
            p.hipMax = std::max(p.hipMax, std::atan2(glm::dot(t, pelvisFwd), -glm::dot(t, pelvisUp)) * DEG);
            p.kneeMax = std::max(p.kneeMax, angle(thigh, shank) * DEG);
            p.ankleMax = std::max(p.ankleMax, dorsi), p.ankleMin = std::min(p.ankleMin, dorsi);
        }
    }
    return p;
}

StairPeaks sagittalPeaks(const WalkResult& w, StepMode mode) {
    const std::vector<int> steps = modeSteps(w, mode);
    if (steps.size() < size_t(MIN_STEPS)) return StairPeaks{};
    return stepPeaks(w, steps[2], steps[steps.size() - 3]);
}

nlohmann::json stairPeaksJson(const WalkResult& w) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto mode : {StepMode::StairsUp, StepMode::StairsDown}) {
        const char* key = mode == StepMode::StairsUp ? "ascent" : "descent";
        const size_t n = modeSteps(w, mode).size();
        if (n < size_t(MIN_STEPS)) {
            j[key] = nullptr;
            j[std::string(key) + "_reason"] = std::to_string(n) + " " + stepModeName(mode) + " steps, " +
                                              std::to_string(MIN_STEPS) +
                                              " needed (the first and last two are left out)";
            continue;
        }
        const StairPeaks p = sagittalPeaks(w, mode);
        const StairNorms& c = camargoStairNorms(mode);
        const bool hip = withinStairNorm(p.hipMax, c.hipMax), knee = withinStairNorm(p.kneeMax, c.kneeMax),
                   dorsi = withinStairNorm(p.ankleMax, c.ankleMax), plantar = withinStairNorm(p.ankleMin, c.ankleMin);
        j[key] = {{"steps", p.steps},
                  {"hip_flexion_max_deg", p.hipMax},
                  {"knee_flexion_max_deg", p.kneeMax},
                  {"ankle_dorsi_max_deg", p.ankleMax},
                  {"ankle_plantar_min_deg", p.ankleMin},
                  {"within_2_5_sd",
                   {{"hip_flexion_max", hip},
                    {"knee_flexion_max", knee},
                    {"ankle_dorsi_max", dorsi},
                    {"ankle_plantar_min", plantar},
                    {"all", hip && knee && dorsi && plantar}}}};
    }
    return j;
}

std::string stairPeaksLine(const WalkResult& w, StepMode mode) {
    const size_t n = modeSteps(w, mode).size();
    if (n == 0) return {};
    const std::string name = mode == StepMode::StairsUp ? "stairs up" : "stairs down";
    char buf[256];
    if (n < size_t(MIN_STEPS)) {
        std::snprintf(buf, sizeof buf, "%s: %zu steps, too few for peaks (%d needed)", name.c_str(), n, MIN_STEPS);
        return buf;
    }
    const StairPeaks p = sagittalPeaks(w, mode);
    const StairNorms& c = camargoStairNorms(mode);
    std::string outside;
    auto check = [&](double v, const StairNorm& norm, const char* what) {
        if (withinStairNorm(v, norm)) return;
        char b[96];
        std::snprintf(b, sizeof b, "%s%s %.1f outside %.1f..%.1f", outside.empty() ? "" : ", ", what, v,
                      norm.mean - 2.5 * norm.sd, norm.mean + 2.5 * norm.sd);
        outside += b;
    };
    check(p.hipMax, c.hipMax, "hip");
    check(p.kneeMax, c.kneeMax, "knee");
    check(p.ankleMin, c.ankleMin, "plantarflexion");
    check(p.ankleMax, c.ankleMax, "dorsiflexion");
    std::snprintf(buf, sizeof buf, "%s: hip %.1f°, knee %.1f°, ankle %.1f..%.1f° (Camargo 2021 ±2.5 SD: %s)",
                  name.c_str(), p.hipMax, p.kneeMax, p.ankleMin, p.ankleMax,
                  outside.empty() ? "all within" : outside.c_str());
    return buf;
}

} // namespace host
