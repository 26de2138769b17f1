#include "ui/app/tools.h"

#include <GLFW/glfw3.h>

#include <cmath>

namespace ui {

void CameraController::update(Camera& camera, const Window& window, const InputState& in, bool mouseFree, bool keysFree,
                              float sceneSize, float dt, int viewportHeight) {
    m_click = false;
    m_frameAll = false;
    const float dx = static_cast<float>(in.deltaX), dy = static_cast<float>(in.deltaY);
    if (in.buttonPressed[0] && mouseFree) {
        m_dragging = true;
        m_dragDistance = 0;
    }
    if (m_dragging && in.buttonDown[0]) {
        m_dragDistance += std::hypot(in.deltaX, in.deltaY);
        if (in.shift)
            camera.pan(dx, dy, static_cast<float>(viewportHeight));
        else
            camera.rotate(dx, dy);
    }
    if (m_dragging && in.buttonReleased[0]) {
        m_dragging = false;
        m_click = m_dragDistance < 4.0;
    }
    if (mouseFree && (in.buttonDown[1] || in.buttonDown[2])) camera.pan(dx, dy, static_cast<float>(viewportHeight));
    if (mouseFree && in.scroll != 0) camera.zoom(static_cast<float>(in.scroll));

    if (!keysFree) return;
    const bool tab = window.isKeyDown(GLFW_KEY_TAB);
    if (tab && !m_tabWasDown)
        camera.setMode(camera.mode() == Camera::Mode::Orbit ? Camera::Mode::Fly : Camera::Mode::Orbit);
    m_tabWasDown = tab;
    const bool keyF = window.isKeyDown(GLFW_KEY_F), keyT = window.isKeyDown(GLFW_KEY_T);
    m_frameAll = keyF && !m_fWasDown;
    if (keyT && !m_tWasDown) camera.topView();
    m_fWasDown = keyF;
    m_tWasDown = keyT;
    if (camera.mode() == Camera::Mode::Fly) {
        const float speed = std::max(1.f, sceneSize * 0.25f) * (in.shift ? 3.f : 1.f) * dt;
        float f = 0, r = 0, u = 0;
        if (window.isKeyDown(GLFW_KEY_W)) f += speed;
        if (window.isKeyDown(GLFW_KEY_S)) f -= speed;
        if (window.isKeyDown(GLFW_KEY_D)) r += speed;
        if (window.isKeyDown(GLFW_KEY_A)) r -= speed;
        if (window.isKeyDown(GLFW_KEY_E)) u += speed;
        if (window.isKeyDown(GLFW_KEY_Q)) u -= speed;
        if (f != 0 || r != 0 || u != 0) camera.fly(f, r, u);
    }
}

std::optional<glm::vec3> PickTool::pickAt(const Camera& camera, const std::vector<glm::vec3>& points, float x, float y,
                                          float width, float height) const {
    const Ray ray = camera.pixelRay(x, y, width, height);
    // A cone of about 4 pixels: wide enough to hit a sparse cloud, narrow enough to mean the point under the cursor.
    const float tanPerPixel = 2.f * std::tan(camera.fovY() * 0.5f) / std::max(1.f, height);
    auto hit = pickPoint(points, nullptr, ray, 4.f * tanPerPixel);
    if (!hit) return std::nullopt;
    return hit->position;
}

bool PickTool::click(const Camera& camera, const std::vector<glm::vec3>& points, float x, float y, float width,
                     float height, const std::function<void(Target, const glm::vec3&)>& onPick) {
    if (m_target == Target::None) return false;
    auto p = pickAt(camera, points, x, y, width, height);
    if (!p) return false;
    onPick(m_target, *p);
    m_target = Target::None;
    return true;
}

} // namespace ui
