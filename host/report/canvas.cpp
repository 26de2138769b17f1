#include "report/canvas.h"

#define STB_TRUETYPE_IMPLEMENTATION
#define STBTT_STATIC
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wcast-align"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#include <stb/stb_truetype.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <mutex>

namespace host {

namespace {

struct Font {
    std::vector<unsigned char> data;
    stbtt_fontinfo info{};
    bool ok = false;
};

const Font& font() {
    static Font f;
    static std::once_flag once;
    std::call_once(once, [] {
        for (const char* path :
             {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf"}) {
            std::ifstream in(path, std::ios::binary);
            if (!in) continue;
            f.data.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
            if (stbtt_InitFont(&f.info, f.data.data(), stbtt_GetFontOffsetForIndex(f.data.data(), 0))) {
                f.ok = true;
                break;
            }
        }
    });
    return f;
}

} // namespace

Canvas::Canvas(int width, int height, Rgba background) : m_image(width, height, background) {}

void Canvas::setView(glm::dvec2 lo, glm::dvec2 hi, int marginPx) {
    glm::dvec2 size = hi - lo;
    if (size.x < 1e-9) {
        lo.x -= 0.5;
        size.x = 1;
    }
    if (size.y < 1e-9) {
        lo.y -= 0.5;
        size.y = 1;
    }
    const double availW = std::max(1, m_image.width - 2 * marginPx);
    const double availH = std::max(1, m_image.height - 2 * marginPx);
    m_scale = std::min(availW / size.x, availH / size.y);
    m_lo = lo;
    m_offset = {marginPx + (availW - size.x * m_scale) / 2, marginPx + (availH - size.y * m_scale) / 2};
}

glm::dvec2 Canvas::toPixel(glm::dvec2 world) const {
    const double x = m_offset.x + (world.x - m_lo.x) * m_scale;
    const double y = m_image.height - (m_offset.y + (world.y - m_lo.y) * m_scale);
    return {x, y};
}

void Canvas::blend(int x, int y, Rgba c) {
    if (!m_image.contains(x, y) || c.a == 0) return;
    Rgba& d = m_image.at(x, y);
    if (c.a == 255) {
        d = c;
        return;
    }
    const int a = c.a;
    d.r = static_cast<uint8_t>((c.r * a + d.r * (255 - a)) / 255);
    d.g = static_cast<uint8_t>((c.g * a + d.g * (255 - a)) / 255);
    d.b = static_cast<uint8_t>((c.b * a + d.b * (255 - a)) / 255);
    d.a = static_cast<uint8_t>(std::min(255, d.a + a));
}

void Canvas::fillRect(double x0, double y0, double x1, double y1, Rgba c) {
    int ix0 = std::max(0, static_cast<int>(std::floor(std::min(x0, x1))));
    int ix1 = std::min(m_image.width - 1, static_cast<int>(std::ceil(std::max(x0, x1))) - 1);
    int iy0 = std::max(0, static_cast<int>(std::floor(std::min(y0, y1))));
    int iy1 = std::min(m_image.height - 1, static_cast<int>(std::ceil(std::max(y0, y1))) - 1);
    for (int y = iy0; y <= iy1; ++y)
        for (int x = ix0; x <= ix1; ++x) blend(x, y, c);
}

void Canvas::line(glm::dvec2 a, glm::dvec2 b, double widthPx, Rgba c) {
    const double r = std::max(0.5, widthPx / 2);
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min(a.x, b.x) - r)));
    const int x1 = std::min(m_image.width - 1, static_cast<int>(std::ceil(std::max(a.x, b.x) + r)));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min(a.y, b.y) - r)));
    const int y1 = std::min(m_image.height - 1, static_cast<int>(std::ceil(std::max(a.y, b.y) + r)));
    if (x0 > x1 || y0 > y1) return;
    // Guard against lines thrown far off-screen by a bad view: they would loop over nothing anyway.
    const glm::dvec2 d = b - a;
    const double len2 = d.x * d.x + d.y * d.y;
    for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
            glm::dvec2 p{x + 0.5, y + 0.5};
            double t = len2 > 0 ? std::clamp(((p.x - a.x) * d.x + (p.y - a.y) * d.y) / len2, 0.0, 1.0) : 0.0;
            glm::dvec2 q = a + t * d - p;
            if (q.x * q.x + q.y * q.y <= r * r) blend(x, y, c);
        }
    }
}

void Canvas::disc(glm::dvec2 centre, double radiusPx, Rgba c) {
    const double r = std::max(0.5, radiusPx);
    const int x0 = std::max(0, static_cast<int>(std::floor(centre.x - r)));
    const int x1 = std::min(m_image.width - 1, static_cast<int>(std::ceil(centre.x + r)));
    const int y0 = std::max(0, static_cast<int>(std::floor(centre.y - r)));
    const int y1 = std::min(m_image.height - 1, static_cast<int>(std::ceil(centre.y + r)));
    for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
            const double dx = x + 0.5 - centre.x, dy = y + 0.5 - centre.y;
            if (dx * dx + dy * dy <= r * r) blend(x, y, c);
        }
}

void Canvas::ring(glm::dvec2 centre, double radiusPx, double widthPx, Rgba c) {
    const double ro = radiusPx + widthPx / 2, ri = std::max(0.0, radiusPx - widthPx / 2);
    const int x0 = std::max(0, static_cast<int>(std::floor(centre.x - ro)));
    const int x1 = std::min(m_image.width - 1, static_cast<int>(std::ceil(centre.x + ro)));
    const int y0 = std::max(0, static_cast<int>(std::floor(centre.y - ro)));
    const int y1 = std::min(m_image.height - 1, static_cast<int>(std::ceil(centre.y + ro)));
    for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
            const double dx = x + 0.5 - centre.x, dy = y + 0.5 - centre.y;
            const double d2 = dx * dx + dy * dy;
            if (d2 <= ro * ro && d2 >= ri * ri) blend(x, y, c);
        }
}

bool Canvas::fontAvailable() {
    return font().ok;
}

double Canvas::text(glm::dvec2 pos, const std::string& s, double sizePx, Rgba c, TextAlign align) {
    const Font& f = font();
    if (!f.ok || s.empty()) return 0;
    const float scale = stbtt_ScaleForPixelHeight(&f.info, static_cast<float>(sizePx));
    // Measure first, for alignment.
    double width = 0;
    for (unsigned char ch : s) {
        int adv = 0, lsb = 0;
        stbtt_GetCodepointHMetrics(&f.info, ch, &adv, &lsb);
        width += adv * static_cast<double>(scale);
    }
    double x = pos.x - (align == TextAlign::Centre ? width / 2 : align == TextAlign::Right ? width : 0);
    for (size_t i = 0; i < s.size(); ++i) {
        const int ch = static_cast<unsigned char>(s[i]);
        int adv = 0, lsb = 0, w = 0, h = 0, xoff = 0, yoff = 0;
        stbtt_GetCodepointHMetrics(&f.info, ch, &adv, &lsb);
        unsigned char* bmp = stbtt_GetCodepointBitmap(&f.info, scale, scale, ch, &w, &h, &xoff, &yoff);
        const int bx = static_cast<int>(std::lround(x)) + xoff, by = static_cast<int>(std::lround(pos.y)) + yoff;
        for (int yy = 0; yy < h; ++yy)
            for (int xx = 0; xx < w; ++xx) {
                Rgba p = c;
                p.a = static_cast<uint8_t>(c.a * bmp[yy * w + xx] / 255);
                blend(bx + xx, by + yy, p);
            }
        stbtt_FreeBitmap(bmp, nullptr);
        x += adv * static_cast<double>(scale);
        if (i + 1 < s.size())
            x += static_cast<double>(scale) *
                 stbtt_GetCodepointKernAdvance(&f.info, ch, static_cast<unsigned char>(s[i + 1]));
    }
    return width;
}

Rgba paletteColour(int id) {
    static const Rgba TABLE[] = {
        {31, 119, 180, 255},  {255, 127, 14, 255},  {44, 160, 44, 255},   {214, 39, 40, 255},
        {148, 103, 189, 255}, {140, 86, 75, 255},   {227, 119, 194, 255}, {127, 127, 127, 255},
        {188, 189, 34, 255},  {23, 190, 207, 255},  {174, 199, 232, 255}, {255, 187, 120, 255},
        {152, 223, 138, 255}, {255, 152, 150, 255}, {197, 176, 213, 255}, {196, 156, 148, 255}};
    if (id < 0) return {200, 200, 200, 255};
    return TABLE[static_cast<size_t>(id) % (sizeof TABLE / sizeof TABLE[0])];
}

Rgba rampColour(double t) {
    t = std::clamp(t, 0.0, 1.0);
    // A perceptually ordered blue → cyan → yellow → red ramp.
    const double r = std::clamp(1.5 - std::abs(4 * t - 3), 0.0, 1.0);
    const double g = std::clamp(1.5 - std::abs(4 * t - 2), 0.0, 1.0);
    const double b = std::clamp(1.5 - std::abs(4 * t - 1), 0.0, 1.0);
    return {static_cast<uint8_t>(255 * r), static_cast<uint8_t>(255 * g), static_cast<uint8_t>(255 * b), 255};
}

namespace {

/// "Nice" tick step for a range, 1/2/5 × 10^k.
double niceStep(double range, int targetTicks) {
    if (range <= 0) return 1;
    const double raw = range / targetTicks;
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    const double n = raw / mag;
    return (n < 1.5 ? 1 : n < 3.5 ? 2 : n < 7.5 ? 5 : 10) * mag;
}

std::string tickLabel(double v, double step) {
    char buf[32];
    const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step)));
    std::snprintf(buf, sizeof buf, "%.*f", decimals, std::abs(v) < step * 1e-6 ? 0.0 : v);
    return buf;
}

} // namespace

Image linePlot(const PlotSpec& spec) {
    Canvas cv(spec.width, spec.height);
    double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
    for (const auto& s : spec.series)
        for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
            if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
            xmin = std::min(xmin, s.x[i]);
            xmax = std::max(xmax, s.x[i]);
            ymin = std::min(ymin, s.y[i]);
            ymax = std::max(ymax, s.y[i]);
        }
    if (xmin > xmax) {
        xmin = 0;
        xmax = 1;
        ymin = 0;
        ymax = 1;
    }
    if (xmax - xmin < 1e-12) {
        xmin -= 0.5;
        xmax += 0.5;
    }
    if (ymax - ymin < 1e-12) {
        ymin -= 0.5;
        ymax += 0.5;
    }
    const double ystep = niceStep(ymax - ymin, 5), xstep = niceStep(xmax - xmin, 6);
    ymin = std::floor(ymin / ystep) * ystep;
    ymax = std::ceil(ymax / ystep) * ystep;

    const double left = 62, right = spec.width - 16.0, top = 34, bottom = spec.height - 46.0;
    auto px = [&](double x) { return left + (x - xmin) / (xmax - xmin) * (right - left); };
    auto py = [&](double y) { return bottom - (y - ymin) / (ymax - ymin) * (bottom - top); };
    const Rgba grid{225, 225, 225, 255}, axis{60, 60, 60, 255};
    for (double y = ymin; y <= ymax + ystep * 0.5; y += ystep) {
        cv.line({left, py(y)}, {right, py(y)}, 1, grid);
        cv.text({left - 6, py(y) + 4}, tickLabel(y, ystep), 12, axis, TextAlign::Right);
    }
    for (double x = std::ceil(xmin / xstep) * xstep; x <= xmax + xstep * 1e-6; x += xstep) {
        cv.line({px(x), top}, {px(x), bottom}, 1, grid);
        cv.text({px(x), bottom + 16}, tickLabel(x, xstep), 12, axis, TextAlign::Centre);
    }
    cv.line({left, bottom}, {right, bottom}, 1.5, axis);
    cv.line({left, top}, {left, bottom}, 1.5, axis);
    for (const auto& s : spec.series) {
        double run = 0;
        for (size_t i = 1; i < std::min(s.x.size(), s.y.size()); ++i) {
            glm::dvec2 a{px(s.x[i - 1]), py(s.y[i - 1])}, b{px(s.x[i]), py(s.y[i])};
            if (!std::isfinite(a.x + a.y + b.x + b.y)) continue;
            const double seg = std::hypot(b.x - a.x, b.y - a.y);
            if (!s.dashed || std::fmod(run, 12.0) < 7.0) cv.line(a, b, s.widthPx, s.colour);
            run += seg;
        }
    }
    cv.text({spec.width / 2.0, 22}, spec.title, 16, {20, 20, 20, 255}, TextAlign::Centre);
    cv.text({(left + right) / 2, spec.height - 10.0}, spec.xLabel, 13, axis, TextAlign::Centre);
    cv.text({8, top - 10}, spec.yLabel, 13, axis, TextAlign::Left);
    double lx = right - 8, ly = top + 16;
    for (const auto& s : spec.series) {
        const double w = cv.text({lx, ly}, s.name, 12, {30, 30, 30, 255}, TextAlign::Right);
        cv.line({lx - w - 28, ly - 4}, {lx - w - 6, ly - 4}, s.widthPx + 1, s.colour);
        ly += 16;
    }
    return cv.takeImage();
}

} // namespace host
