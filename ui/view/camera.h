#pragma once
// The viewer's camera, +Z up, in local metres. Orbit mode (CloudCompare / RecastDemo style): left drag orbits around
// the target, right or middle drag (or shift + left) pans, the wheel dollies towards the target. Fly mode: W/A/S/D
// move, Q/E go down/up, a drag looks around the eye. "Frame all" fits a bounding box in view.

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <optional>

namespace ui {

struct Ray {
    glm::vec3 origin{0.f};
    glm::vec3 direction{0.f, 0.f, -1.f}; ///< unit
};

class Camera {
  public:
    enum class Mode { Orbit, Fly };

    void setMode(Mode m) { m_mode = m; }
    Mode mode() const { return m_mode; }

    /// Mouse drag by (dx, dy) pixels: orbits (orbit mode) or looks around (fly mode).
    void rotate(float dx, float dy);
    /// Mouse drag by (dx, dy) pixels in a viewport `heightPx` tall: the point under the cursor follows it.
    void pan(float dx, float dy, float heightPx);
    /// Wheel steps (positive: towards the target).
    void zoom(float steps);
    /// Fly by (forward, right, up) metres.
    void fly(float forward, float right, float up);
    /// Fits the box in view, keeping the direction the camera looks from.
    void frameAll(const glm::vec3& boxMin, const glm::vec3& boxMax);
    /// Looks straight down on the target, +X to the right and +Y up (a plan view).
    void topView();
    /// Puts the eye at yaw/elevation (radians) around the target.
    void setAngles(float yaw, float elevation);
    void setTarget(const glm::vec3& t) { m_target = t; }
    void setDistance(float d);

    glm::vec3 eye() const;
    glm::vec3 target() const { return m_target; }
    glm::vec3 forward() const;
    float distance() const { return m_distance; }
    float yaw() const { return m_yaw; }
    float elevation() const { return m_elevation; }
    float fovY() const { return m_fovY; }

    glm::mat4 view() const;
    /// Vulkan clip space (depth 0..1, y down).
    glm::mat4 projection(float aspect) const;
    glm::mat4 viewProj(float width, float height) const { return projection(width / height) * view(); }

    /// The ray through pixel (x, y) (top-left origin) of a width × height viewport.
    Ray pixelRay(float x, float y, float width, float height) const;
    /// Pixel position of a world point, or nullopt behind the camera.
    std::optional<glm::vec2> project(const glm::vec3& p, float width, float height) const;

  private:
    Mode m_mode = Mode::Orbit;
    glm::vec3 m_target{0.f};
    float m_distance = 10.f;
    float m_yaw = -2.2f;
    float m_elevation = 0.6f;
    float m_fovY = 0.9f; // radians (≈ 52°)
    float m_sceneRadius = 10.f;
};

} // namespace ui
