#pragma once
// The window's swapchain with a depth buffer and one framebuffer per image. Images are created with TRANSFER_SRC
// usage so that a screenshot reads back exactly what was presented, and TRANSFER_DST (colour and depth) so that the
// accumulated point image can be copied in before the per-frame layers are drawn over it.

#include "gpu/context.h"
#include "gpu/resources.h"

#include <vector>

namespace ui {

class Swapchain {
  public:
    /// Picks an 8-bit UNORM surface format (B8G8R8A8 or R8G8B8A8), the present mode (IMMEDIATE or MAILBOX when
    /// `unthrottled` and offered, else FIFO) and the surface's extent.
    static host::Result<VkSurfaceFormatKHR> chooseFormat(const gpu::Context& ctx);
    static VkFormat depthFormat() { return VK_FORMAT_D32_SFLOAT; }

    Swapchain() = default;
    /// (Re)creates for the given framebuffer size; `old` (may be null) is retired.
    static host::Result<Swapchain> create(const gpu::Context& ctx, VkRenderPass pass, VkSurfaceFormatKHR format,
                                          uint32_t width, uint32_t height, bool unthrottled, VkSwapchainKHR old);
    Swapchain(Swapchain&& o) noexcept { *this = std::move(o); }
    Swapchain& operator=(Swapchain&& o) noexcept;
    Swapchain(const Swapchain&) = delete;
    Swapchain& operator=(const Swapchain&) = delete;
    ~Swapchain() { reset(); }
    void reset();

    VkSwapchainKHR handle() const { return m_swapchain.get(); }
    VkExtent2D extent() const { return m_extent; }
    uint32_t imageCount() const { return static_cast<uint32_t>(m_images.size()); }
    uint32_t minImageCount() const { return m_minImageCount; }
    VkImage image(uint32_t i) const { return m_images[i]; }
    VkFramebuffer framebuffer(uint32_t i) const { return m_framebuffers[i].get(); }
    VkSemaphore renderDone(uint32_t i) const { return m_renderDone[i].get(); }
    VkImage depthImage() const { return m_depth.handle(); }
    VkFormat format() const { return m_format; }
    VkPresentModeKHR presentMode() const { return m_presentMode; }

  private:
    gpu::DeviceHandle<VkSwapchainKHR, vkDestroySwapchainKHR> m_swapchain;
    VkExtent2D m_extent{};
    VkFormat m_format = VK_FORMAT_UNDEFINED;
    VkPresentModeKHR m_presentMode = VK_PRESENT_MODE_FIFO_KHR;
    uint32_t m_minImageCount = 2;
    std::vector<VkImage> m_images;
    std::vector<gpu::ImageView> m_views;
    std::vector<gpu::Framebuffer> m_framebuffers;
    std::vector<gpu::Semaphore> m_renderDone; // one per image: presentation waits on the one of its image
    gpu::Image m_depth;
};

} // namespace ui
