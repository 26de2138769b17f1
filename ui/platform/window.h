#pragma once
// The platform layer: one GLFW window and its input, kept apart from the renderer. The renderer only asks it for the
// instance extensions a surface needs, a VkSurfaceKHR and the framebuffer size.

#include "core/result.h"

#include <vulkan/vulkan_core.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

struct GLFWwindow;

namespace ui {

/// Input gathered since the last beginFrame(); positions in window pixels, top-left origin.
struct InputState {
    double mouseX = 0, mouseY = 0;
    double deltaX = 0, deltaY = 0;        ///< mouse motion since the last frame
    double scroll = 0;                    ///< wheel steps since the last frame (positive: away from the user)
    std::array<bool, 3> buttonDown{};     ///< left, right, middle held
    std::array<bool, 3> buttonPressed{};  ///< went down this frame
    std::array<bool, 3> buttonReleased{}; ///< went up this frame
    bool shift = false, ctrl = false;
};

class Window {
  public:
    /// Opens a window. Without a display (no X11/Wayland server, or GLFW built without one) the error says so and
    /// how to run headless (xvfb-run); a display without Vulkan presentation support is named as well.
    static host::Result<std::unique_ptr<Window>> create(const std::string& title, int width, int height, bool visible);
    Window(const Window&) = delete;
    Window& operator=(const Window&) = delete;
    ~Window();

    /// Instance extensions the surface needs (VK_KHR_surface and the platform's).
    static std::vector<std::string> requiredInstanceExtensions();
    host::Result<VkSurfaceKHR> createSurface(VkInstance instance) const;

    /// Polls events and returns the input of this frame.
    const InputState& beginFrame();
    bool shouldClose() const;
    void requestClose();
    /// Framebuffer size in pixels (0 × 0 while minimised).
    void framebufferSize(int& width, int& height) const;
    bool isKeyDown(int glfwKey) const;
    void setTitle(const std::string& title);
    GLFWwindow* handle() const { return m_window; }

  private:
    Window() = default;
    static void scrollCallback(GLFWwindow* w, double dx, double dy);
    GLFWwindow* m_window = nullptr;
    InputState m_input;
    double m_scrollAccum = 0;
    bool m_firstFrame = true;
};

} // namespace ui
