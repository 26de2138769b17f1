#pragma once
// The Vulkan renderer: swapchain, depth, three pipelines (points, lines, instanced shapes), the ImGui draw data and
// screenshots read back from the presented image. One frame in flight: after waitFrame() the GPU is idle, so the app
// may change layers without double-buffering them (lavapipe runs on the same CPU cores anyway).
//
// Points are drawn progressively into an offscreen colour + depth pair that persists across frames: each frame adds
// the next `pointBudget` points (the buffers are shuffled, so every prefix is a uniform subsample), until all are
// drawn; a change of camera, point size or point layers starts again. Each frame then copies that image into the
// swapchain image and draws the lines, shapes and ImGui over it with the points' depth. So a still view refines to
// the full cloud while a moving one costs only the budget (level of detail), and a walking digital human does not
// restart the points.
//
// The device is a gpu::Context made with the window's instance extensions and surface, a graphics queue that presents
// to it and the swapchain extension, chosen by the one rule of gpu/context.h (WALKSCAN_DEVICE); the compute kernels
// may run on the same context (its queue is shared under a lock).

#include "core/result.h"
#include "gpu/context.h"
#include "gpu/resources.h"
#include "report/image.h"
#include "ui/render/scene_layers.h"
#include "ui/render/swapchain.h"

#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>

struct ImDrawData;

namespace ui {

class Window;

struct RendererOptions {
    /// The device rule of gpu::ContextOptions::device; unset: WALKSCAN_DEVICE, else "auto".
    std::optional<std::string> device;
    /// The validation layer and its message counter; unset: on when WALKSCAN_VALIDATION is "1".
    std::optional<bool> validation;
    bool unthrottled = false; ///< present without vsync where the surface allows (benchmarks)
};

struct FrameView {
    glm::mat4 viewProj{1.f};              ///< local metres → Vulkan clip space
    glm::vec3 lightDir{0.3f, 0.5f, 0.8f}; ///< towards the light
    float pointSize = 2.f;                ///< pixels, clamped to the device's range
    size_t pointBudget = SIZE_MAX;        ///< points added per frame (level of detail); SIZE_MAX: all at once
    float clipHeight = 1e30f;             ///< local z above which points are not drawn (a section to look into rooms)
    glm::vec4 clearColour{0.12f, 0.13f, 0.15f, 1.f};
};

class Renderer {
  public:
    static host::Result<std::unique_ptr<Renderer>> create(Window& window, const RendererOptions& options = {});
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;
    ~Renderer();

    /// Sets up ImGui's Vulkan backend (ImGui's context and its GLFW backend must exist already).
    host::Status initImGui();
    void shutdownImGui();

    /// Waits for the previous frame; afterwards layers may change.
    host::Status waitFrame();
    /// Acquires an image, draws the visible layers and the ImGui data (may be null), presents. When `screenshot` is
    /// given, the presented image is copied into it (RGBA, top row first). Returns false when nothing was drawn
    /// (window minimised, or the swapchain was out of date and has been recreated).
    host::Result<bool> render(const FrameView& view, ImDrawData* ui, host::Image* screenshot);

    SceneLayers& layers() { return *m_layers; }
    /// The Vulkan context the renderer draws with (its device, its validation messages).
    const gpu::Context& device() const { return *m_ctx; }
    VkExtent2D extent() const { return m_swapchain.extent(); }
    VkPresentModeKHR presentMode() const { return m_swapchain.presentMode(); }
    /// Points drawn so far into the current view, and the total of the visible point layers.
    size_t pointsDrawn() const;
    size_t pointsTotal() const { return m_layers->visiblePointCount(); }
    bool isRefined() const { return m_accumValid && pointsDrawn() >= pointsTotal(); }

  private:
    explicit Renderer(Window& window) : m_window(&window) {}
    host::Status createPipelines();
    host::Status createMeshes();
    host::Status recreateSwapchain();
    host::Result<gpu::RenderPass> makePass(bool accumulate, bool load) const;
    /// Records, submits and waits for a one-off command buffer (ImGui's font upload).
    host::Status submitNow(const std::function<void(VkCommandBuffer)>& record) const;
    /// Records the next chunk of points into the accumulation pass; returns false when nothing was left to draw.
    bool recordPoints(VkCommandBuffer cmd, const FrameView& view);
    void recordOverlay(VkCommandBuffer cmd, const FrameView& view);
    // The steps of render(): the point pass into the offscreen image (restarted when the view changed), its copy
    // into the swapchain image, the copy of the presented image for a screenshot, submit + present, the read-back.
    void recordPointPass(VkCommandBuffer cmd, const FrameView& view, VkExtent2D ext);
    void recordCopyToSwapchain(VkCommandBuffer cmd, uint32_t index, VkExtent2D ext);
    void recordScreenshotCopy(VkCommandBuffer cmd, uint32_t index, VkExtent2D ext);
    /// The submit's result; `presented` gets vkQueuePresentKHR's.
    VkResult submitAndPresent(VkCommandBuffer cmd, uint32_t index, VkFence fence, VkResult& presented);
    host::Status readScreenshot(VkExtent2D ext, host::Image& screenshot);

    Window* m_window;
    std::unique_ptr<gpu::Context> m_ctx; // first member: destroyed after everything made from it
    std::optional<SceneLayers> m_layers; // made once the device exists
    VkSurfaceFormatKHR m_format{};
    float m_maxPointSize = 1.f; // pixels; 1 without the largePoints feature
    bool m_unthrottled = false;
    gpu::RenderPass m_pass;                    // swapchain image + depth: lines, shapes, ImGui over the copied points
    gpu::RenderPass m_accumClear, m_accumLoad; // the offscreen point image, restarted or continued
    Swapchain m_swapchain;
    gpu::Image m_accumColour, m_accumDepth;
    gpu::Framebuffer m_accumFramebuffer;
    struct AccumKey {
        glm::mat4 viewProj{0.f};
        float pointSize = 0;
        float clipHeight = 0;
        uint64_t version = 0;
        uint32_t width = 0, height = 0;
        bool operator==(const AccumKey&) const = default;
    };
    AccumKey m_accumKey;
    bool m_accumValid = false;
    std::array<uint32_t, LAYER_COUNT> m_drawn{};
    gpu::PipelineLayout m_colourLayout, m_shapeLayout;
    gpu::Pipeline m_pointPipeline, m_linePipeline, m_shapePipeline;
    gpu::Buffer m_cylinderMesh, m_sphereMesh;
    uint32_t m_cylinderVertices = 0, m_sphereVertices = 0;
    gpu::CommandPool m_commandPool;
    gpu::CommandBuffer m_cmd;
    gpu::Fence m_frameFence;
    gpu::Semaphore m_acquired;
    gpu::Buffer m_readback;
    gpu::DescriptorPool m_imguiPool;
    bool m_imguiReady = false;
};

} // namespace ui
