#include "ui/view/colouring.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ui {

std::string_view colourByName(ColourBy c) {
    switch (c) {
    case ColourBy::Class:
        return "class";
    case ColourBy::Normal:
        return "normal";
    case ColourBy::Height:
        return "height";
    case ColourBy::Surface:
        return "surface";
    }
    return "?";
}

bool parseColourBy(std::string_view text, ColourBy& out) {
    for (ColourBy c : {ColourBy::Class, ColourBy::Normal, ColourBy::Height, ColourBy::Surface})
        if (text == colourByName(c)) {
            out = c;
            return true;
        }
    return false;
}

uint32_t rampColour(float t) {
    t = std::clamp(std::isfinite(t) ? t : 0.f, 0.f, 1.f);
    // Piecewise-linear blue → cyan → green → yellow → red.
    const float stops[5][3] = {
        {0.15f, 0.25f, 0.9f}, {0.1f, 0.8f, 0.9f}, {0.2f, 0.85f, 0.2f}, {0.95f, 0.9f, 0.15f}, {0.9f, 0.15f, 0.1f}};
    float x = t * 4.f;
    int i = std::min(3, static_cast<int>(x));
    float f = x - static_cast<float>(i);
    auto ch = [&](int c) {
        return static_cast<uint8_t>(255.f * (stops[i][c] * (1.f - f) + stops[i + 1][c] * f) + 0.5f);
    };
    return packRgba(ch(0), ch(1), ch(2));
}

uint32_t idColour(int64_t id) {
    if (id < 0) return packRgba(110, 110, 115);
    const double hue = std::fmod(static_cast<double>(id) * 0.6180339887498949, 1.0);
    const double s = 0.75, v = (id % 2 == 0) ? 0.95 : 0.75;
    const double h6 = hue * 6.0;
    const int sector = static_cast<int>(h6) % 6;
    const double f = h6 - std::floor(h6);
    const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
    double r = v, g = t, b = p;
    switch (sector) {
    case 0:
        r = v;
        g = t;
        b = p;
        break;
    case 1:
        r = q;
        g = v;
        b = p;
        break;
    case 2:
        r = p;
        g = v;
        b = t;
        break;
    case 3:
        r = p;
        g = q;
        b = v;
        break;
    case 4:
        r = t;
        g = p;
        b = v;
        break;
    default:
        r = v;
        g = p;
        b = q;
        break;
    }
    return packRgba(static_cast<uint8_t>(r * 255), static_cast<uint8_t>(g * 255), static_cast<uint8_t>(b * 255));
}

uint32_t normalColour(const glm::vec3& n) {
    auto ch = [](float c) { return static_cast<uint8_t>(std::clamp(std::fabs(c), 0.f, 1.f) * 235.f + 20.f); };
    return packRgba(ch(n.x), ch(n.y), ch(n.z));
}

namespace {

template <class GetZ> void zRange(size_t n, GetZ z, float& lo, float& hi) {
    lo = std::numeric_limits<float>::max();
    hi = std::numeric_limits<float>::lowest();
    for (size_t i = 0; i < n; ++i) {
        lo = std::min(lo, z(i));
        hi = std::max(hi, z(i));
    }
    if (!(hi > lo)) hi = lo + 1.f;
}

// Class colours for ground-truth labels and for the model's own classes.
uint32_t classColour(uint32_t label) {
    static const uint32_t palette[] = {packRgba(150, 150, 150), packRgba(70, 170, 80),  packRgba(200, 190, 170),
                                       packRgba(220, 120, 60),  packRgba(80, 120, 210), packRgba(200, 80, 160),
                                       packRgba(230, 210, 70),  packRgba(90, 200, 200), packRgba(160, 100, 60)};
    return palette[label % (sizeof(palette) / sizeof(palette[0]))];
}

} // namespace

std::vector<uint32_t> colourCloud(const host::PointCloud& cloud, ColourBy by, const std::vector<uint32_t>& order) {
    std::vector<uint32_t> out(order.size());
    const auto& P = cloud.positions;
    if (by == ColourBy::Class && !cloud.label.empty()) {
        for (size_t i = 0; i < order.size(); ++i) out[i] = classColour(cloud.label[order[i]]);
        return out;
    }
    if (by == ColourBy::Class && !cloud.colour.empty()) {
        for (size_t i = 0; i < order.size(); ++i) {
            const auto& c = cloud.colour[order[i]];
            out[i] = packRgba(c.r, c.g, c.b);
        }
        return out;
    }
    if (by == ColourBy::Surface && !cloud.labelId.empty()) {
        for (size_t i = 0; i < order.size(); ++i) out[i] = idColour(cloud.labelId[order[i]]);
        return out;
    }
    if (by == ColourBy::Class && !cloud.intensity.empty()) {
        float lo = 0, hi = 1;
        zRange(
            cloud.intensity.size(), [&](size_t i) { return cloud.intensity[i]; }, lo, hi);
        for (size_t i = 0; i < order.size(); ++i) {
            auto g = static_cast<uint8_t>(40.f + 215.f * (cloud.intensity[order[i]] - lo) / (hi - lo));
            out[i] = packRgba(g, g, g);
        }
        return out;
    }
    float lo = 0, hi = 1;
    zRange(
        P.size(), [&](size_t i) { return P[i].z; }, lo, hi);
    for (size_t i = 0; i < order.size(); ++i) out[i] = rampColour((P[order[i]].z - lo) / (hi - lo));
    return out;
}

std::vector<uint32_t> colourModel(const host::EnvironmentModel& model, ColourBy by,
                                  const std::vector<uint32_t>& order) {
    std::vector<uint32_t> out(order.size());
    const auto& P = model.points;
    switch (by) {
    case ColourBy::Class:
        for (size_t i = 0; i < order.size(); ++i) {
            uint32_t k = order[i];
            bool walk = k < model.isWalk.size() && model.isWalk[k];
            out[i] = walk ? packRgba(70, 170, 80) : packRgba(175, 170, 160);
        }
        return out;
    case ColourBy::Normal:
        if (model.normals.size() == P.size()) {
            for (size_t i = 0; i < order.size(); ++i) out[i] = normalColour(model.normals[order[i]]);
            return out;
        }
        break;
    case ColourBy::Surface:
        for (size_t i = 0; i < order.size(); ++i) {
            uint32_t k = order[i];
            out[i] = idColour(k < model.surfaceId.size() ? model.surfaceId[k] : -1);
        }
        return out;
    case ColourBy::Height:
        break;
    }
    float lo = 0, hi = 1;
    zRange(
        P.size(), [&](size_t i) { return P[i].z; }, lo, hi);
    for (size_t i = 0; i < order.size(); ++i) out[i] = rampColour((P[order[i]].z - lo) / (hi - lo));
    return out;
}

} // namespace ui
