#include "ui/view/camera.h"

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

namespace ui {
namespace {
constexpr float MAX_ELEVATION = 1.5600f; // just short of straight down, so lookAt keeps a defined "up"
constexpr float ROTATE_PER_PIXEL = 0.006f;
} // namespace

glm::vec3 Camera::forward() const {
    glm::vec3 toEye{std::cos(m_elevation) * std::cos(m_yaw), std::cos(m_elevation) * std::sin(m_yaw),
                    std::sin(m_elevation)};
    return -toEye;
}

glm::vec3 Camera::eye() const {
    return m_target - forward() * m_distance;
}

void Camera::rotate(float dx, float dy) {
    if (m_mode == Mode::Orbit) {
        m_yaw -= dx * ROTATE_PER_PIXEL;
        m_elevation = std::clamp(m_elevation + dy * ROTATE_PER_PIXEL, -MAX_ELEVATION, MAX_ELEVATION);
    } else {
        // Look around the eye: keep it fixed and swing the target.
        glm::vec3 e = eye();
        m_yaw -= dx * ROTATE_PER_PIXEL;
        m_elevation = std::clamp(m_elevation + dy * ROTATE_PER_PIXEL, -MAX_ELEVATION, MAX_ELEVATION);
        m_target = e + forward() * m_distance;
    }
}

void Camera::pan(float dx, float dy, float heightPx) {
    const glm::vec3 f = forward();
    const glm::vec3 right = glm::normalize(glm::cross(f, glm::vec3(0, 0, 1)));
    const glm::vec3 up = glm::cross(right, f);
    const float metresPerPixel = 2.f * m_distance * std::tan(m_fovY * 0.5f) / std::max(1.f, heightPx);
    m_target += (-dx * right + dy * up) * metresPerPixel;
}

void Camera::zoom(float steps) {
    const float factor = std::pow(0.85f, steps);
    if (m_mode == Mode::Orbit) {
        m_distance = std::clamp(m_distance * factor, 0.05f, 1e5f);
    } else {
        fly((1.f - factor) * m_distance, 0, 0);
    }
}

void Camera::fly(float fwd, float right, float up) {
    const glm::vec3 f = forward();
    const glm::vec3 r = glm::normalize(glm::cross(f, glm::vec3(0, 0, 1)));
    m_target += f * fwd + r * right + glm::vec3(0, 0, 1) * up;
}

void Camera::frameAll(const glm::vec3& boxMin, const glm::vec3& boxMax) {
    m_target = (boxMin + boxMax) * 0.5f;
    m_sceneRadius = std::max(0.1f, glm::length(boxMax - boxMin) * 0.5f);
    m_distance = m_sceneRadius / std::sin(m_fovY * 0.5f) * 1.05f;
}

void Camera::topView() {
    // From above with +X to the right and +Y up the screen, as on a plan.
    m_yaw = -1.5707963f;
    m_elevation = MAX_ELEVATION;
}

void Camera::setAngles(float yaw, float elevation) {
    m_yaw = yaw;
    m_elevation = std::clamp(elevation, -MAX_ELEVATION, MAX_ELEVATION);
}

void Camera::setDistance(float d) {
    m_distance = std::clamp(d, 0.05f, 1e5f);
}

glm::mat4 Camera::view() const {
    return glm::lookAt(eye(), m_target, glm::vec3(0, 0, 1));
}

glm::mat4 Camera::projection(float aspect) const {
    // Near and far follow the scene and the distance so that depth precision stays useful at any zoom.
    const float farPlane = std::max(m_distance + 4.f * m_sceneRadius, 10.f);
    const float nearPlane = std::max(farPlane * 1e-5f, std::min(0.05f, m_distance * 0.01f));
    glm::mat4 p = glm::perspectiveRH_ZO(m_fovY, std::max(1e-3f, aspect), nearPlane, farPlane);
    p[1][1] *= -1.f;
    return p;
}

Ray Camera::pixelRay(float x, float y, float width, float height) const {
    const float ndcX = 2.f * (x + 0.5f) / width - 1.f;
    const float ndcY = 2.f * (y + 0.5f) / height - 1.f; // Vulkan: +y is down, like pixels
    const glm::mat4 inv = glm::inverse(viewProj(width, height));
    glm::vec4 nearH = inv * glm::vec4(ndcX, ndcY, 0.f, 1.f);
    glm::vec4 farH = inv * glm::vec4(ndcX, ndcY, 1.f, 1.f);
    glm::vec3 a = glm::vec3(nearH) / nearH.w, b = glm::vec3(farH) / farH.w;
    return {a, glm::normalize(b - a)};
}

std::optional<glm::vec2> Camera::project(const glm::vec3& p, float width, float height) const {
    glm::vec4 c = viewProj(width, height) * glm::vec4(p, 1.f);
    if (c.w <= 1e-6f) return std::nullopt;
    glm::vec3 ndc = glm::vec3(c) / c.w;
    return glm::vec2((ndc.x + 1.f) * 0.5f * width - 0.5f, (ndc.y + 1.f) * 0.5f * height - 0.5f);
}

} // namespace ui
