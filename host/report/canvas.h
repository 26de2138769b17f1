#pragma once
// A small software rasteriser for the report: points, thick lines, circles, rectangles and text on an RGBA image,
// in pixel coordinates or in world coordinates through an orthographic view. Alpha-blended, no anti-aliasing
// beyond what the text rasteriser gives.

#include "report/image.h"

#include <glm/vec2.hpp>

#include <string>
#include <vector>

namespace host {

enum class TextAlign { Left, Centre, Right };

class Canvas {
  public:
    Canvas(int width, int height, Rgba background = {255, 255, 255, 255});

    const Image& image() const { return m_image; }
    Image takeImage() { return std::move(m_image); }
    int width() const { return m_image.width; }
    int height() const { return m_image.height; }

    /// Maps the world rectangle [lo, hi] (x right, y up) into the image with `marginPx` on every side, keeping the
    /// aspect ratio (the rectangle is centred). A degenerate rectangle is widened to 1 m.
    void setView(glm::dvec2 lo, glm::dvec2 hi, int marginPx);
    glm::dvec2 toPixel(glm::dvec2 world) const;
    double pixelsPerMetre() const { return m_scale; }

    // Pixel-space primitives (x right, y down).
    void blend(int x, int y, Rgba c);
    void fillRect(double x0, double y0, double x1, double y1, Rgba c);
    void line(glm::dvec2 a, glm::dvec2 b, double widthPx, Rgba c);
    void disc(glm::dvec2 centre, double radiusPx, Rgba c);
    void ring(glm::dvec2 centre, double radiusPx, double widthPx, Rgba c);
    /// Text with its baseline at `pos`; returns the width in pixels. Needs the DejaVu Sans font
    /// (Debian fonts-dejavu-core); without it text is skipped and fontAvailable() is false.
    double text(glm::dvec2 pos, const std::string& s, double sizePx, Rgba c, TextAlign align = TextAlign::Left);
    static bool fontAvailable();

    // World-space primitives (through setView).
    void worldLine(glm::dvec2 a, glm::dvec2 b, double widthPx, Rgba c) { line(toPixel(a), toPixel(b), widthPx, c); }
    void worldDisc(glm::dvec2 centre, double radiusPx, Rgba c) { disc(toPixel(centre), radiusPx, c); }
    void worldCircle(glm::dvec2 centre, double radiusMetres, double widthPx, Rgba c) {
        ring(toPixel(centre), radiusMetres * m_scale, widthPx, c);
    }

  private:
    Image m_image;
    glm::dvec2 m_lo{0.0};
    double m_scale = 1;
    glm::dvec2 m_offset{0.0};
};

/// A distinct colour for a small integer id (walk surfaces, components), stable across runs.
Rgba paletteColour(int id);
/// A colour on a blue→red ramp for t in [0, 1].
Rgba rampColour(double t);

/// One series of a line plot.
struct PlotSeries {
    std::string name;
    std::vector<double> x, y;
    Rgba colour{0, 0, 0, 255};
    double widthPx = 2;
    bool dashed = false;
};

struct PlotSpec {
    std::string title;
    std::string xLabel, yLabel;
    int width = 640, height = 400;
    std::vector<PlotSeries> series;
};

/// A line plot with axes, ticks, labels and a legend.
Image linePlot(const PlotSpec& spec);

} // namespace host
