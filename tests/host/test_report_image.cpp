#include "report/canvas.h"
#include "report/image.h"

#include "test_data.h"

#include <cmath>

#include <gtest/gtest.h>

#include <fstream>

using namespace host;

TEST(Png, WriteThenReadGivesTheSamePixels) {
    Image img(37, 21);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            img.at(x, y) = {static_cast<uint8_t>(x * 7), static_cast<uint8_t>(y * 11), static_cast<uint8_t>(x ^ y),
                            200};
    auto dir = testsupport::scratchDir("png");
    ASSERT_TRUE(writePng(img, dir / "a.png").ok());
    auto back = readPng(dir / "a.png");
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->width, 37);
    EXPECT_EQ(back->height, 21);
    EXPECT_TRUE(back->pixels == img.pixels);
}

TEST(Png, CorruptFilesGiveErrorsNamingTheFile) {
    auto dir = testsupport::scratchDir("png-bad");
    Image img(8, 8, {1, 2, 3, 255});
    ASSERT_TRUE(writePng(img, dir / "good.png").ok());
    std::ifstream in(dir / "good.png", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

    std::ofstream(dir / "truncated.png", std::ios::binary) << bytes.substr(0, bytes.size() - 20);
    std::string flipped = bytes;
    flipped[40] = static_cast<char>(flipped[40] ^ 0x55); // inside IDAT: the CRC no longer matches
    std::ofstream(dir / "flipped.png", std::ios::binary) << flipped;
    std::ofstream(dir / "text.png") << "not a png at all";
    for (const char* name : {"truncated.png", "flipped.png", "text.png", "missing.png"}) {
        auto r = readPng(dir / name);
        ASSERT_FALSE(r.ok()) << name;
        EXPECT_NE(r.error().message.find(name), std::string::npos) << r.error().message;
    }
}

TEST(Canvas, WorldViewKeepsAspectAndYUp) {
    Canvas cv(200, 100);
    cv.setView({0, 0}, {10, 10}, 0);
    // A square world fits the height: 10 px per metre, centred horizontally.
    EXPECT_NEAR(cv.pixelsPerMetre(), 10.0, 1e-9);
    glm::dvec2 p = cv.toPixel({0, 0});
    EXPECT_NEAR(p.x, 50.0, 1e-9);
    EXPECT_NEAR(p.y, 100.0, 1e-9) << "world y = 0 is the bottom row";
    EXPECT_NEAR(cv.toPixel({10, 10}).y, 0.0, 1e-9);
}

TEST(Canvas, LinesAndDiscsCoverTheRightPixels) {
    Canvas cv(50, 50, {255, 255, 255, 255});
    cv.line({5, 25}, {45, 25}, 3, {255, 0, 0, 255});
    cv.disc({10, 10}, 4, {0, 0, 255, 255});
    EXPECT_EQ(cv.image().at(25, 25), (Rgba{255, 0, 0, 255}));
    EXPECT_EQ(cv.image().at(25, 20), (Rgba{255, 255, 255, 255})) << "a 3 px line stays within 1.5 px";
    EXPECT_EQ(cv.image().at(10, 10), (Rgba{0, 0, 255, 255}));
    EXPECT_EQ(cv.image().at(10, 16), (Rgba{255, 255, 255, 255}));
    Canvas half(4, 4, {0, 0, 0, 255});
    half.fillRect(0, 0, 4, 4, {255, 255, 255, 128});
    EXPECT_NEAR(half.image().at(1, 1).r, 128, 1) << "alpha blends";
}

TEST(Plot, HasAxesSeriesAndText) {
    PlotSpec spec;
    spec.title = "knee flexion";
    spec.xLabel = "gait phase";
    spec.yLabel = "deg";
    PlotSeries a{"left", {}, {}, {200, 30, 30, 255}};
    for (int i = 0; i <= 100; ++i) {
        a.x.push_back(i / 100.0);
        a.y.push_back(30 * std::sin(i / 100.0 * 6.28));
    }
    spec.series.push_back(a);
    Image img = linePlot(spec);
    EXPECT_EQ(img.width, 640);
    EXPECT_GT(countDistinctColours(img), 10u) << "axes, grid, a series and anti-aliased text";
    size_t red = 0;
    for (const auto& p : img.pixels) red += (p.r == 200 && p.g == 30 && p.b == 30);
    EXPECT_GT(red, 300u) << "the series is drawn";
    if (!Canvas::fontAvailable()) GTEST_SKIP() << "DejaVu Sans absent (fonts-dejavu-core): text not drawn";
}
