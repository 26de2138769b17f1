#include "ui/platform/window.h"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include <cstdlib>
#include <mutex>

namespace ui {
namespace {

std::mutex g_errorMutex;
std::string g_lastGlfwError;

void onGlfwError(int code, const char* description) {
    std::lock_guard lock(g_errorMutex);
    g_lastGlfwError = std::string(description ? description : "unknown") + " (GLFW error " + std::to_string(code) + ")";
}

std::string lastGlfwError() {
    std::lock_guard lock(g_errorMutex);
    return g_lastGlfwError.empty() ? std::string("no reason given") : g_lastGlfwError;
}

// GLFW holds process-wide state; the viewer opens one window at a time, tests open several in turn.
int g_windows = 0;

} // namespace

host::Result<std::unique_ptr<Window>> Window::create(const std::string& title, int width, int height, bool visible) {
    glfwSetErrorCallback(onGlfwError);
    if (g_windows == 0 && !glfwInit()) {
        const char* display = std::getenv("DISPLAY");
        const char* wayland = std::getenv("WAYLAND_DISPLAY");
        std::string why = (!display || !*display) && (!wayland || !*wayland)
                              ? "no display: neither DISPLAY nor WAYLAND_DISPLAY is set"
                              : "cannot open the display";
        return host::Error::runtime(why + " (" + lastGlfwError() +
                                    "). walkscan-ui needs a window; on a machine without a screen run it under "
                                    "xvfb-run, or use the walkscan CLI");
    }
    if (!glfwVulkanSupported()) {
        if (g_windows == 0) glfwTerminate();
        return host::Error::runtime("the display has no Vulkan presentation support (no Vulkan loader or driver "
                                    "found by GLFW: " +
                                    lastGlfwError() + ")");
    }
    glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
    glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
    GLFWwindow* w = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
    if (!w) {
        if (g_windows == 0) glfwTerminate();
        return host::Error::runtime("cannot create a window: " + lastGlfwError());
    }
    ++g_windows;
    std::unique_ptr<Window> window(new Window());
    window->m_window = w;
    glfwSetWindowUserPointer(w, window.get());
    glfwSetScrollCallback(w, scrollCallback);
    return window;
}

Window::~Window() {
    if (m_window) {
        glfwDestroyWindow(m_window);
        if (--g_windows == 0) glfwTerminate();
    }
}

std::vector<std::string> Window::requiredInstanceExtensions() {
    uint32_t count = 0;
    const char** names = glfwGetRequiredInstanceExtensions(&count);
    std::vector<std::string> out;
    for (uint32_t i = 0; i < count; ++i) out.emplace_back(names[i]);
    return out;
}

host::Result<VkSurfaceKHR> Window::createSurface(VkInstance instance) const {
    VkSurfaceKHR surface = VK_NULL_HANDLE;
    VkResult r = glfwCreateWindowSurface(instance, m_window, nullptr, &surface);
    if (r != VK_SUCCESS)
        return host::Error::runtime("cannot create a Vulkan surface for the window: " + lastGlfwError());
    return surface;
}

void Window::scrollCallback(GLFWwindow* w, double /*dx*/, double dy) {
    auto* self = static_cast<Window*>(glfwGetWindowUserPointer(w));
    if (self) self->m_scrollAccum += dy;
    // ImGui's GLFW backend installs its callbacks first and chains to the previous ones; this one is installed
    // before ImGui, so ImGui calls it (see App).
}

const InputState& Window::beginFrame() {
    glfwPollEvents();
    InputState& in = m_input;
    double x = 0, y = 0;
    glfwGetCursorPos(m_window, &x, &y);
    in.deltaX = m_firstFrame ? 0 : x - in.mouseX;
    in.deltaY = m_firstFrame ? 0 : y - in.mouseY;
    in.mouseX = x;
    in.mouseY = y;
    m_firstFrame = false;
    const int buttons[3] = {GLFW_MOUSE_BUTTON_LEFT, GLFW_MOUSE_BUTTON_RIGHT, GLFW_MOUSE_BUTTON_MIDDLE};
    for (int i = 0; i < 3; ++i) {
        bool down = glfwGetMouseButton(m_window, buttons[i]) == GLFW_PRESS;
        in.buttonPressed[static_cast<size_t>(i)] = down && !in.buttonDown[static_cast<size_t>(i)];
        in.buttonReleased[static_cast<size_t>(i)] = !down && in.buttonDown[static_cast<size_t>(i)];
        in.buttonDown[static_cast<size_t>(i)] = down;
    }
    in.scroll = m_scrollAccum;
    m_scrollAccum = 0;
    in.shift = isKeyDown(GLFW_KEY_LEFT_SHIFT) || isKeyDown(GLFW_KEY_RIGHT_SHIFT);
    in.ctrl = isKeyDown(GLFW_KEY_LEFT_CONTROL) || isKeyDown(GLFW_KEY_RIGHT_CONTROL);
    return in;
}

bool Window::shouldClose() const {
    return glfwWindowShouldClose(m_window) != 0;
}
void Window::requestClose() {
    glfwSetWindowShouldClose(m_window, GLFW_TRUE);
}
void Window::framebufferSize(int& width, int& height) const {
    glfwGetFramebufferSize(m_window, &width, &height);
}
bool Window::isKeyDown(int glfwKey) const {
    return glfwGetKey(m_window, glfwKey) == GLFW_PRESS;
}
void Window::setTitle(const std::string& title) {
    glfwSetWindowTitle(m_window, title.c_str());
}

} // namespace ui
