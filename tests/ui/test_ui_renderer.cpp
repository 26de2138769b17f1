// The Vulkan renderer in a real window on a private Xvfb (lavapipe, validation on): what is drawn is where the
// camera says, layers toggle, the level of detail draws fewer points, and the validation layer stays silent.
#include "ui/platform/window.h"
#include "ui/render/renderer.h"
#include "ui/view/camera.h"
#include "ui/view/colouring.h"
#include "ui/view/point_lod.h"

#include "xvfb.h"

#include <gtest/gtest.h>

#include <cmath>

namespace {

struct Scene {
    ui::ColouredVertices plane;
    ui::ShapeSet body;
};

// A 10 m × 6 m floor of 240 000 points coloured by x, and one red sphere of radius 0.8 m standing on it.
Scene makeScene() {
    Scene s;
    const int nx = 600, ny = 400;
    auto order = ui::shuffledOrder(size_t(nx) * ny);
    for (uint32_t k : order) {
        const int i = static_cast<int>(k) % nx, j = static_cast<int>(k) / nx;
        const float x = -5.f + 10.f * static_cast<float>(i) / (nx - 1),
                    y = -3.f + 6.f * static_cast<float>(j) / (ny - 1);
        s.plane.add({x, y, 0.f}, ui::rampColour((x + 5.f) / 10.f));
    }
    s.body.spheres.push_back({{1.f, 0.f, 0.8f}, 0.8f, {}, ui::packRgba(255, 0, 0)});
    s.body.cylinders.push_back({{-2.f, 1.f, 0.f}, 0.2f, {-2.f, 1.f, 1.5f}, ui::packRgba(0, 0, 255)});
    return s;
}

bool isRed(const host::Rgba& c) {
    return c.r > 60 && c.g < 20 && c.b < 20;
}

size_t countNonBackground(const host::Image& img, const host::Rgba& background) {
    size_t n = 0;
    for (const auto& p : img.pixels) n += !(p == background);
    return n;
}

TEST(Renderer, DrawsLayersWhereTheCameraProjectsThem) {
    WS_REQUIRE_XVFB(display);
    auto window = ui::Window::create("test", 640, 400, true);
    ASSERT_TRUE(window.ok()) << window.error().message;
    auto renderer = ui::Renderer::create(**window);
    ASSERT_TRUE(renderer.ok()) << renderer.error().message;
    ui::Renderer& r = **renderer;

    Scene scene = makeScene();
    ASSERT_TRUE(r.layers().setPoints(ui::Layer::ModelPoints, scene.plane).ok());
    ASSERT_TRUE(r.layers().setShapes(ui::Layer::Dhm, scene.body).ok());

    ui::Camera cam;
    cam.setAngles(-1.2f, 0.7f);
    cam.frameAll({-5, -3, 0}, {5, 3, 1.6f});
    const VkExtent2D e = r.extent();
    ASSERT_EQ(e.width, 640u);
    ASSERT_EQ(e.height, 400u);
    ui::FrameView view;
    view.viewProj = cam.viewProj(640, 400);
    view.pointSize = 2.f;
    const host::Rgba background{static_cast<uint8_t>(view.clearColour.r * 255 + 0.5f),
                                static_cast<uint8_t>(view.clearColour.g * 255 + 0.5f),
                                static_cast<uint8_t>(view.clearColour.b * 255 + 0.5f), 255};

    auto draw = [&]() {
        host::Image img;
        EXPECT_TRUE(r.waitFrame().ok());
        auto ok = r.render(view, nullptr, &img);
        EXPECT_TRUE(ok.ok() && *ok);
        return img;
    };
    host::Image full = draw();
    ASSERT_EQ(full.width, 640);
    // The floor's colour ramp gives many colours (the ramp alone has > 200 steps across 640 px).
    EXPECT_GT(host::countDistinctColours(full), 150u);

    // The sphere's centre projects onto a red pixel (lit: red scaled by 0.35..1, no green or blue).
    auto centre = cam.project({1.f, 0.f, 0.8f}, 640, 400);
    ASSERT_TRUE(centre.has_value());
    const int cx = static_cast<int>(std::lround(centre->x)), cy = static_cast<int>(std::lround(centre->y));
    ASSERT_TRUE(full.contains(cx, cy));
    EXPECT_TRUE(isRed(full.at(cx, cy))) << int(full.at(cx, cy).r) << "," << int(full.at(cx, cy).g) << ","
                                        << int(full.at(cx, cy).b);

    // Toggling the layer off removes it.
    r.layers().setVisible(ui::Layer::Dhm, false);
    host::Image hidden = draw();
    EXPECT_FALSE(isRed(hidden.at(cx, cy)));
    r.layers().setVisible(ui::Layer::Dhm, true);

    // Level of detail: with a budget of a tenth of the points per frame, a new view first shows a tenth (clearly
    // fewer covered pixels with 1-px points at this zoom), and a still view refines, after ten frames, to exactly
    // the image drawn all at once (same points in the same order, so the same depth-test winners).
    view.pointSize = 1.f;
    host::Image dense = draw();
    const ui::FrameView still = view;
    view.viewProj = cam.viewProj(640, 401); // another view: the next one starts again
    (void)draw();
    view = still;
    view.pointBudget = scene.plane.positions.size() / 10;
    host::Image sparse = draw();
    EXPECT_LT(countNonBackground(sparse, background) * 10, countNonBackground(dense, background) * 7);
    EXPECT_FALSE(r.isRefined());
    host::Image refined;
    for (int i = 0; i < 12 && !r.isRefined(); ++i) refined = draw();
    EXPECT_TRUE(r.isRefined());
    EXPECT_EQ(r.pointsDrawn(), scene.plane.positions.size());
    EXPECT_TRUE(refined.pixels == dense.pixels);

    EXPECT_EQ(r.device().validationMessageCount(), 0u);
    for (const auto& m : r.device().validationMessages()) ADD_FAILURE() << m;
}

TEST(Renderer, RecolouringChangesOnlyColours) {
    WS_REQUIRE_XVFB(display);
    auto window = ui::Window::create("test", 320, 200, true);
    ASSERT_TRUE(window.ok()) << window.error().message;
    auto renderer = ui::Renderer::create(**window);
    ASSERT_TRUE(renderer.ok()) << renderer.error().message;
    ui::Renderer& r = **renderer;
    Scene scene = makeScene();
    ASSERT_TRUE(r.layers().setPoints(ui::Layer::RawPoints, scene.plane).ok());
    std::vector<uint32_t> green(scene.plane.positions.size(), ui::packRgba(0, 255, 0));
    ASSERT_TRUE(r.layers().setPointColours(ui::Layer::RawPoints, green).ok());
    std::vector<uint32_t> wrongCount(3, 0);
    EXPECT_FALSE(r.layers().setPointColours(ui::Layer::RawPoints, wrongCount).ok());

    ui::Camera cam;
    cam.topView();
    cam.frameAll({-5, -3, 0}, {5, 3, 0});
    ui::FrameView view;
    view.viewProj = cam.viewProj(320, 200);
    host::Image img;
    ASSERT_TRUE(r.waitFrame().ok());
    ASSERT_TRUE(r.render(view, nullptr, &img).ok());
    const host::Rgba mid = img.at(160, 100);
    EXPECT_EQ(mid.g, 255);
    EXPECT_EQ(mid.r, 0);
    EXPECT_EQ(r.device().validationMessageCount(), 0u);
}

} // namespace
