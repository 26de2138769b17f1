// DHM points found in a clip: joint names for skeletons, Plug-in-Gait markers for C3D trials.
#include "dhm/retarget.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

namespace host {
namespace {

constexpr double NaN = std::numeric_limits<double>::quiet_NaN();
using P = DhmPoint;

enum class NameSide { None, Left, Right };

// "LeftUpLeg" → (Left, "upleg"); "UpperLeg_L" → (Left, "upperleg"); "mixamorig:LeftFoot" → (Left, "foot").
std::pair<NameSide, std::string> splitName(const std::string& raw) {
    std::string s = raw;
    if (auto c = s.rfind(':'); c != std::string::npos) s = s.substr(c + 1);
    std::string low;
    for (char ch : s) low += char(std::tolower(static_cast<unsigned char>(ch)));
    auto strip = [](std::string x) {
        std::string o;
        for (char ch : x)
            if (std::isalnum(static_cast<unsigned char>(ch))) o += ch;
        return o;
    };
    for (auto [suffix, side] : {std::pair{"_l", NameSide::Left},
                                {".l", NameSide::Left},
                                {"-l", NameSide::Left},
                                {" l", NameSide::Left},
                                {"_r", NameSide::Right},
                                {".r", NameSide::Right},
                                {"-r", NameSide::Right},
                                {" r", NameSide::Right},
                                {"left", NameSide::Left},
                                {"right", NameSide::Right}}) {
        const std::string sf = suffix;
        if (low.size() > sf.size() && low.compare(low.size() - sf.size(), sf.size(), sf) == 0)
            return {side, strip(low.substr(0, low.size() - sf.size()))};
    }
    if (low.rfind("left", 0) == 0) return {NameSide::Left, strip(low.substr(4))};
    if (low.rfind("right", 0) == 0) return {NameSide::Right, strip(low.substr(5))};
    if (low.size() > 1 && low[0] == 'l') return {NameSide::Left, strip(low.substr(1))};
    if (low.size() > 1 && low[0] == 'r') return {NameSide::Right, strip(low.substr(1))};
    return {NameSide::None, strip(low)};
}

bool isAncestor(const Clip& clip, int ancestor, int j) {
    for (int p = clip.joints[size_t(j)].parent; p >= 0; p = clip.joints[size_t(p)].parent)
        if (p == ancestor) return true;
    return false;
}

// The first joint on `side` whose name part is in `parts` (earlier parts win), optionally below `below`.
int findPart(const Clip& clip, NameSide side, std::initializer_list<const char*> parts, int below = -1) {
    for (const char* part : parts) {
        for (size_t j = 0; j < clip.joints.size(); ++j) {
            if (clip.joints[j].isEndSite) continue;
            auto [s, name] = splitName(clip.joints[j].name);
            // Unsided names ("hips", "spine") must not be read as sided through their first letter.
            if (side == NameSide::None) {
                std::string low;
                for (char ch : clip.joints[j].name)
                    if (std::isalnum(static_cast<unsigned char>(ch)))
                        low += char(std::tolower(static_cast<unsigned char>(ch)));
                if (auto c = clip.joints[j].name.rfind(':'); c != std::string::npos) {
                    low.clear();
                    for (char ch : clip.joints[j].name.substr(c + 1))
                        if (std::isalnum(static_cast<unsigned char>(ch)))
                            low += char(std::tolower(static_cast<unsigned char>(ch)));
                }
                if (low != part) continue;
            } else if (s != side || name != part) {
                continue;
            }
            if (below >= 0 && !isAncestor(clip, below, int(j))) continue;
            return int(j);
        }
    }
    return -1;
}

// The child (joint or end site) of j farthest from it in the rest pose, or -1.
int farthestChild(const Clip& clip, int j, double minLength) {
    int best = -1;
    double bestLen = minLength;
    for (size_t c = 0; c < clip.joints.size(); ++c) {
        if (clip.joints[c].parent != j) continue;
        const double len = glm::length(clip.joints[c].offset);
        if (len > bestLen) bestLen = len, best = int(c);
    }
    return best;
}

Result<ClipLandmarks> skeletonLandmarks(const Clip& clip) {
    std::array<int, DHM_POINTS> map;
    map.fill(-1);
    auto side = [](bool left) { return left ? NameSide::Left : NameSide::Right; };
    int pelvis = findPart(clip, NameSide::None, {"hips", "pelvis", "hip"});
    if (pelvis < 0) pelvis = 0;
    std::string missing;
    for (bool left : {true, false}) {
        const NameSide s = side(left);
        const int hip = findPart(clip, s, {"upleg", "upperleg", "thigh", "femur", "hip"});
        const int knee =
            hip < 0 ? -1 : findPart(clip, s, {"leg", "lowerleg", "shin", "knee", "calf", "tibia", "lowleg"}, hip);
        const int ankle = knee < 0 ? -1 : findPart(clip, s, {"foot", "ankle"}, knee);
        if (hip < 0 || knee < 0 || ankle < 0) {
            missing += std::string(missing.empty() ? "" : ", ") + (left ? "left " : "right ") +
                       (hip < 0    ? "hip"
                        : knee < 0 ? "knee"
                                   : "ankle");
            continue;
        }
        const int toe = findPart(clip, s, {"toebase", "toes", "toe", "ball"}, ankle);
        const int tip = toe < 0 ? -1 : farthestChild(clip, toe, 0.01);
        const int sh = findPart(clip, s, {"arm", "upperarm", "humerus", "shoulder"});
        const int el = sh < 0 ? -1 : findPart(clip, s, {"forearm", "lowerarm", "elbow"}, sh);
        const int wr = el < 0 ? -1 : findPart(clip, s, {"hand", "wrist"}, el);
        const int hand = wr < 0 ? -1 : farthestChild(clip, wr, 0.02);
        map[size_t(left ? P::HipL : P::HipR)] = hip;
        map[size_t(left ? P::KneeL : P::KneeR)] = knee;
        map[size_t(left ? P::AnkleL : P::AnkleR)] = ankle;
        map[size_t(left ? P::ToeL : P::ToeR)] = toe;
        map[size_t(left ? P::ToeTipL : P::ToeTipR)] = tip;
        if (sh >= 0 && el >= 0 && wr >= 0) {
            map[size_t(left ? P::ShoulderL : P::ShoulderR)] = sh;
            map[size_t(left ? P::ElbowL : P::ElbowR)] = el;
            map[size_t(left ? P::WristL : P::WristR)] = wr;
            map[size_t(left ? P::HandL : P::HandR)] = hand;
        }
    }
    if (!missing.empty())
        return Error::badInput(
            clip.source + ": no recognisable legs in the skeleton (missing " + missing +
            "; expected joints named like LeftUpLeg/LeftLeg/LeftFoot or UpperLeg_L/LowerLeg_L/Foot_L)");

    // Spine: the path from the pelvis to the head; the thorax is the lowest joint carrying both shoulders.
    int head = findPart(clip, NameSide::None, {"head"});
    if (head < 0) { // no head joint: the neck's end site marks the head
        const int neckJ = findPart(clip, NameSide::None, {"neck"});
        if (neckJ >= 0) head = farthestChild(clip, neckJ, 0.02);
    }
    const int shL = map[size_t(P::ShoulderL)], shR = map[size_t(P::ShoulderR)];
    if (head >= 0 && isAncestor(clip, pelvis, head)) {
        std::vector<int> path;
        for (int j = head; j >= 0 && j != pelvis; j = clip.joints[size_t(j)].parent) path.push_back(j);
        std::reverse(path.begin(), path.end()); // pelvis child ... head
        int thorax = -1;
        if (shL >= 0 && shR >= 0)
            for (int j : path)
                if (isAncestor(clip, j, shL) && isAncestor(clip, j, shR)) thorax = j;
        int neck = findPart(clip, NameSide::None, {"neck"});
        if (neck < 0 || !isAncestor(clip, pelvis, neck)) neck = path.size() >= 2 ? path[path.size() - 2] : -1;
        if (thorax < 0 && path.size() >= 3) thorax = path[path.size() - 3];
        // The lumbar joint: the first spine joint, unless it sits on the hip centres' midpoint (no pelvis height).
        int lumbar = -1;
        {
            std::vector<glm::dvec3> gp;
            std::vector<glm::dquat> gr;
            clip.globalPose(0, gp, gr);
            const glm::dvec3 mid = 0.5 * (gp[size_t(map[size_t(P::HipL)])] + gp[size_t(map[size_t(P::HipR)])]);
            for (int j : path) {
                if (j == thorax) break;
                if (glm::length(gp[size_t(j)] - mid) > 0.02) {
                    lumbar = j;
                    break;
                }
            }
        }
        if (lumbar >= 0 && thorax >= 0 && neck >= 0 && thorax != neck) {
            map[size_t(P::Lumbar)] = lumbar;
            map[size_t(P::Thorax)] = thorax;
            map[size_t(P::Neck)] = neck;
            const int tip = clip.joints[size_t(head)].isEndSite ? -1 : farthestChild(clip, head, 0.02);
            map[size_t(P::Head)] = tip >= 0 ? tip : head;
        }
    }

    ClipLandmarks lm;
    lm.frameCount = clip.frameCount;
    lm.frameTime = clip.frameTime;
    lm.hasRotations = true;
    lm.position.assign(clip.frameCount * DHM_POINTS, glm::dvec3(NaN));
    lm.rotation.assign(clip.frameCount * DHM_POINTS, glm::dquat(1, 0, 0, 0));
    for (int p = 0; p < DHM_POINTS; ++p) {
        lm.present[size_t(p)] = map[size_t(p)] >= 0;
        if (lm.present[size_t(p)]) lm.clipName[size_t(p)] = clip.joints[size_t(map[size_t(p)])].name;
    }
    lm.present[size_t(P::Pelvis)] = true;
    lm.clipName[size_t(P::Pelvis)] =
        "midpoint of " + lm.clipName[size_t(P::HipL)] + " and " + lm.clipName[size_t(P::HipR)];
    std::vector<glm::dvec3> gp;
    std::vector<glm::dquat> gr;
    for (size_t f = 0; f < clip.frameCount; ++f) {
        clip.globalPose(f, gp, gr);
        for (int p = 0; p < DHM_POINTS; ++p) {
            const int j = map[size_t(p)];
            if (j < 0) continue;
            lm.position[f * DHM_POINTS + size_t(p)] = gp[size_t(j)];
            lm.rotation[f * DHM_POINTS + size_t(p)] = gr[size_t(j)];
        }
        lm.at(f, P::Pelvis) = 0.5 * (lm.at(f, P::HipL) + lm.at(f, P::HipR));
        lm.rotation[f * DHM_POINTS] = gr[size_t(pelvis)];
    }
    return lm;
}

// ---- C3D: Plug-in-Gait markers ----

Result<ClipLandmarks> markerLandmarks(const Clip& clip) {
    auto idx = [&](const char* name) { return clip.findMarker(name); };
    const int lasi = idx("LASI"), rasi = idx("RASI"), sacr = idx("SACR"), lpsi = idx("LPSI"), rpsi = idx("RPSI");
    std::string missing;
    for (const char* m : {"LASI", "RASI", "LKNE", "RKNE", "LANK", "RANK", "LTOE", "RTOE", "LHEE", "RHEE"})
        if (idx(m) < 0) missing += std::string(missing.empty() ? "" : ", ") + m;
    if (sacr < 0 && (lpsi < 0 || rpsi < 0)) missing += std::string(missing.empty() ? "" : ", ") + "SACR (or LPSI/RPSI)";
    if (!missing.empty())
        return Error::badInput(clip.source + ": no recognisable legs in the marker set (missing Plug-in-Gait markers " +
                               missing + ")");
    const auto& sp = clip.subject;
    const double mr = sp.markerDiameter.value_or(0.014) / 2;
    ClipLandmarks lm;
    lm.frameCount = clip.frameCount;
    lm.frameTime = clip.frameTime;
    lm.position.assign(clip.frameCount * DHM_POINTS, glm::dvec3(NaN));
    for (P p :
         {P::Pelvis, P::HipL, P::HipR, P::KneeL, P::KneeR, P::AnkleL, P::AnkleR, P::ToeL, P::ToeR, P::HeelL, P::HeelR})
        lm.present[size_t(p)] = true;
    lm.clipName[size_t(P::HipL)] = "Davis 1991 hip centre from LASI/RASI/SACR";
    lm.clipName[size_t(P::HipR)] = lm.clipName[size_t(P::HipL)];
    lm.clipName[size_t(P::Pelvis)] = "midpoint of the hip centres";
    lm.clipName[size_t(P::KneeL)] = "LKNE + half knee width medially";
    lm.clipName[size_t(P::KneeR)] = "RKNE + half knee width medially";
    lm.clipName[size_t(P::AnkleL)] = "LANK + half ankle width medially";
    lm.clipName[size_t(P::AnkleR)] = "RANK + half ankle width medially";
    lm.clipName[size_t(P::ToeL)] = "LTOE";
    lm.clipName[size_t(P::ToeR)] = "RTOE";
    lm.clipName[size_t(P::HeelL)] = "LHEE";
    lm.clipName[size_t(P::HeelR)] = "RHEE";
    lm.pelvisForward.assign(clip.frameCount, glm::dvec3(1, 0, 0));
    const bool modelCentres = idx("LHJC") >= 0 && idx("RHJC") >= 0;
    const bool modelKnees = (idx("LKJC") >= 0 || idx("LFEO") >= 0) && (idx("RKJC") >= 0 || idx("RFEO") >= 0);
    const bool modelAnkles = (idx("LAJC") >= 0 || idx("LTIO") >= 0) && (idx("RAJC") >= 0 || idx("RTIO") >= 0);
    if (modelCentres) lm.clipName[size_t(P::HipL)] = "LHJC", lm.clipName[size_t(P::HipR)] = "RHJC";
    if (modelKnees) lm.clipName[size_t(P::KneeL)] = "LKJC/LFEO", lm.clipName[size_t(P::KneeR)] = "RKJC/RFEO";
    if (modelAnkles) lm.clipName[size_t(P::AnkleL)] = "LAJC/LTIO", lm.clipName[size_t(P::AnkleR)] = "RAJC/RTIO";
    const int feo[2] = {idx("LFEO"), idx("RFEO")}, fel[2] = {idx("LFEL"), idx("RFEL")};
    if (feo[0] >= 0 && feo[1] >= 0 && fel[0] >= 0 && fel[1] >= 0)
        for (int side = 0; side < 2; ++side) {
            lm.thighLateral[size_t(side)].assign(clip.frameCount, glm::dvec3(NaN));
            for (size_t f = 0; f < clip.frameCount; ++f) {
                const glm::dvec3 a = clip.marker(f, size_t(fel[side])) - clip.marker(f, size_t(feo[side]));
                const double len = glm::length(a);
                if (std::isfinite(len) && len > 1e-6) lm.thighLateral[size_t(side)][f] = a / len;
            }
        }
    for (size_t f = 0; f < clip.frameCount; ++f) {
        const glm::dvec3 la = clip.marker(f, size_t(lasi)), ra = clip.marker(f, size_t(rasi));
        const glm::dvec3 sa = sacr >= 0 ? clip.marker(f, size_t(sacr))
                                        : 0.5 * (clip.marker(f, size_t(lpsi)) + clip.marker(f, size_t(rpsi)));
        const glm::dvec3 mid = 0.5 * (la + ra);
        const glm::dvec3 y = glm::normalize(la - ra);
        const glm::dvec3 xr = mid - sa;
        const glm::dvec3 x = glm::normalize(xr - glm::dot(xr, y) * y);
        const glm::dvec3 z = glm::cross(x, y);
        const double aa = 0.5 * glm::length(la - ra);
        lm.pelvisForward[f] = x;
        for (bool left : {true, false}) {
            // Davis et al. (1991) hip centre in the pelvis frame, from the leg length (mm in their regression).
            double leg = (left ? sp.legLengthL : sp.legLengthR).value_or(0.0);
            if (leg <= 0) leg = (sp.height.value_or(0.0) > 0 ? 0.53 * *sp.height : 0.8);
            const double Lmm = leg * 1000;
            const double C = (0.115 * Lmm - 15.3) / 1000, xdis = (0.1288 * Lmm - 48.56) / 1000;
            const double th = glm::radians(28.4), be = glm::radians(18.0);
            const double hx = C * std::cos(th) * std::sin(be) - (xdis + mr) * std::cos(be);
            const double hy = aa - C * std::sin(th);
            const double hz = -C * std::cos(th) * std::cos(be) - (xdis + mr) * std::sin(be);
            const glm::dvec3 hip = mid + hx * x + (left ? hy : -hy) * y + hz * z;
            const double s = left ? 1.0 : -1.0;
            const glm::dvec3 kneeM = clip.marker(f, size_t(idx(left ? "LKNE" : "RKNE")));
            const glm::dvec3 ankM = clip.marker(f, size_t(idx(left ? "LANK" : "RANK")));
            const double kw = (left ? sp.kneeWidthL : sp.kneeWidthR).value_or(0.10);
            const double aw = (left ? sp.ankleWidthL : sp.ankleWidthR).value_or(0.07);
            // Medial: the pelvis's lateral axis made perpendicular to the segment.
            auto medial = [&](const glm::dvec3& prox, const glm::dvec3& dist) {
                glm::dvec3 ax = glm::normalize(prox - dist);
                glm::dvec3 m = -s * y;
                return glm::normalize(m - glm::dot(m, ax) * ax);
            };
            const glm::dvec3 knee = kneeM + (kw / 2 + mr) * medial(hip, kneeM);
            const glm::dvec3 ankle = ankM + (aw / 2 + mr) * medial(knee, ankM);
            // Joint centres the lab's model already computed (Plug-in-Gait HJC, femur and tibia origins) win.
            auto model = [&](std::initializer_list<const char*> names, const glm::dvec3& fallback) {
                for (const char* n : names)
                    if (const int i = idx(n); i >= 0) {
                        const glm::dvec3 v = clip.marker(f, size_t(i));
                        if (!std::isnan(v.x)) return v;
                    }
                return fallback;
            };
            lm.at(f, left ? P::HipL : P::HipR) = model({left ? "LHJC" : "RHJC"}, hip);
            lm.at(f, left ? P::KneeL : P::KneeR) = model({left ? "LKJC" : "RKJC", left ? "LFEO" : "RFEO"}, knee);
            lm.at(f, left ? P::AnkleL : P::AnkleR) = model({left ? "LAJC" : "RAJC", left ? "LTIO" : "RTIO"}, ankle);
            lm.at(f, left ? P::ToeL : P::ToeR) = clip.marker(f, size_t(idx(left ? "LTOE" : "RTOE")));
            lm.at(f, left ? P::HeelL : P::HeelR) = clip.marker(f, size_t(idx(left ? "LHEE" : "RHEE")));
        }
        lm.at(f, P::Pelvis) = 0.5 * (lm.at(f, P::HipL) + lm.at(f, P::HipR));
    }
    // Upper body from the Plug-in-Gait trunk markers where present (approximate joint centres).
    const int c7 = idx("C7"), clav = idx("CLAV"), t10 = idx("T10"), strn = idx("STRN");
    const int lfhd = idx("LFHD"), rfhd = idx("RFHD"), lbhd = idx("LBHD"), rbhd = idx("RBHD");
    const int lsho = idx("LSHO"), rsho = idx("RSHO");
    if (c7 >= 0 && clav >= 0 && t10 >= 0 && strn >= 0 && lfhd >= 0 && rfhd >= 0 && lbhd >= 0 && rbhd >= 0 &&
        lsho >= 0 && rsho >= 0) {
        for (P p : {P::Lumbar, P::Thorax, P::Neck, P::Head}) lm.present[size_t(p)] = true;
        lm.clipName[size_t(P::Thorax)] = "midpoint of T10 and STRN";
        lm.clipName[size_t(P::Neck)] = "midpoint of C7 and CLAV";
        lm.clipName[size_t(P::Head)] = "centre of the four head markers";
        lm.clipName[size_t(P::Lumbar)] = "midpoint of the pelvis and thorax points";
        for (size_t f = 0; f < clip.frameCount; ++f) {
            auto m = [&](int i) { return clip.marker(f, size_t(i)); };
            lm.at(f, P::Thorax) = 0.5 * (m(t10) + m(strn));
            lm.at(f, P::Neck) = 0.5 * (m(c7) + m(clav));
            lm.at(f, P::Head) = 0.25 * (m(lfhd) + m(rfhd) + m(lbhd) + m(rbhd));
            lm.at(f, P::Lumbar) = 0.5 * (lm.at(f, P::Pelvis) + lm.at(f, P::Thorax));
        }
    }
    return lm;
}

} // namespace

Result<ClipLandmarks> clipLandmarks(const Clip& clip) {
    if (clip.frameCount == 0) return Error::badInput(clip.source + ": the clip has zero frames");
    if (clip.hasSkeleton()) return skeletonLandmarks(clip);
    if (!clip.markerNames.empty()) return markerLandmarks(clip);
    return Error::badInput(clip.source + ": the clip has neither a skeleton nor markers");
}

} // namespace host
