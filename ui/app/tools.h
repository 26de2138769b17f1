#pragma once
// The viewer's mouse and keyboard tools, each a small object (RecastDemo style): the camera controller and the
// start/goal picker. They read the platform's input and act on the camera or through the app's actions.

#include "ui/platform/window.h"
#include "ui/view/camera.h"
#include "ui/view/pick.h"

#include <glm/vec3.hpp>

#include <functional>
#include <optional>

namespace ui {

class CameraController {
  public:
    /// Applies one frame of input. `mouseFree`/`keysFree`: ImGui does not want them. `sceneSize` (metres) scales
    /// the fly speed; `dt` seconds since the last frame.
    void update(Camera& camera, const Window& window, const InputState& in, bool mouseFree, bool keysFree,
                float sceneSize, float dt, int viewportHeight);
    /// True when the last left press-release moved less than a few pixels (a click, not a drag).
    bool wasClick() const { return m_click; }
    /// True when F was pressed this frame (the app knows the bounds to frame). T (top view) acts directly.
    bool frameAllRequested() const { return m_frameAll; }

  private:
    bool m_dragging = false;
    double m_dragDistance = 0;
    bool m_click = false;
    bool m_tabWasDown = false, m_fWasDown = false, m_tWasDown = false;
    bool m_frameAll = false;
};

class PickTool {
  public:
    enum class Target { None, Start, Goal };
    void arm(Target t) { m_target = t; }
    Target armed() const { return m_target; }
    /// Picks the point under pixel (x, y); when it hits, calls `onPick(target, local position)` and disarms.
    bool click(const Camera& camera, const std::vector<glm::vec3>& points, float x, float y, float width, float height,
               const std::function<void(Target, const glm::vec3&)>& onPick);
    /// Picks for an explicit target (the script's pick-start / pick-goal).
    std::optional<glm::vec3> pickAt(const Camera& camera, const std::vector<glm::vec3>& points, float x, float y,
                                    float width, float height) const;

  private:
    Target m_target = Target::None;
};

} // namespace ui
