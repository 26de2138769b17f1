#include "ui/render/swapchain.h"

#include <algorithm>

namespace ui {

host::Result<VkSurfaceFormatKHR> Swapchain::chooseFormat(const gpu::Context& ctx) {
    uint32_t n = 0;
    vkGetPhysicalDeviceSurfaceFormatsKHR(ctx.physicalDevice(), ctx.surface(), &n, nullptr);
    std::vector<VkSurfaceFormatKHR> formats(n);
    vkGetPhysicalDeviceSurfaceFormatsKHR(ctx.physicalDevice(), ctx.surface(), &n, formats.data());
    if (formats.empty()) return host::Error::runtime("the window's surface offers no formats");
    for (VkFormat want : {VK_FORMAT_B8G8R8A8_UNORM, VK_FORMAT_R8G8B8A8_UNORM})
        for (const auto& f : formats)
            if (f.format == want) return f;
    return host::Error::runtime("the window's surface offers no 8-bit UNORM RGBA/BGRA format");
}

host::Result<Swapchain> Swapchain::create(const gpu::Context& ctx, VkRenderPass pass, VkSurfaceFormatKHR format,
                                          uint32_t width, uint32_t height, bool unthrottled, VkSwapchainKHR old) {
    Swapchain s;
    s.m_format = format.format;
    VkSurfaceCapabilitiesKHR caps;
    VkResult r = vkGetPhysicalDeviceSurfaceCapabilitiesKHR(ctx.physicalDevice(), ctx.surface(), &caps);
    if (r != VK_SUCCESS) return gpu::vulkanError("swapchain", "vkGetPhysicalDeviceSurfaceCapabilitiesKHR", r);
    if ((caps.supportedUsageFlags & (VK_IMAGE_USAGE_TRANSFER_SRC_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT)) !=
        (VK_IMAGE_USAGE_TRANSFER_SRC_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT))
        return host::Error::runtime("the window's swapchain images cannot be copied to and from (TRANSFER_SRC and "
                                    "TRANSFER_DST usage), which the renderer needs");
    if (caps.currentExtent.width != UINT32_MAX) {
        s.m_extent = caps.currentExtent;
    } else {
        s.m_extent.width = std::clamp(width, caps.minImageExtent.width, caps.maxImageExtent.width);
        s.m_extent.height = std::clamp(height, caps.minImageExtent.height, caps.maxImageExtent.height);
    }
    uint32_t count = std::max(2u, caps.minImageCount + 1);
    if (caps.maxImageCount > 0) count = std::min(count, caps.maxImageCount);
    s.m_minImageCount = std::max(2u, caps.minImageCount);

    uint32_t nModes = 0;
    vkGetPhysicalDeviceSurfacePresentModesKHR(ctx.physicalDevice(), ctx.surface(), &nModes, nullptr);
    std::vector<VkPresentModeKHR> modes(nModes);
    vkGetPhysicalDeviceSurfacePresentModesKHR(ctx.physicalDevice(), ctx.surface(), &nModes, modes.data());
    s.m_presentMode = VK_PRESENT_MODE_FIFO_KHR;
    if (unthrottled) {
        for (VkPresentModeKHR want : {VK_PRESENT_MODE_IMMEDIATE_KHR, VK_PRESENT_MODE_MAILBOX_KHR})
            if (std::find(modes.begin(), modes.end(), want) != modes.end()) {
                s.m_presentMode = want;
                break;
            }
    }

    VkSwapchainCreateInfoKHR ci{VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR};
    ci.surface = ctx.surface();
    ci.minImageCount = count;
    ci.imageFormat = format.format;
    ci.imageColorSpace = format.colorSpace;
    ci.imageExtent = s.m_extent;
    ci.imageArrayLayers = 1;
    ci.imageUsage =
        VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
    ci.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
    ci.preTransform = caps.currentTransform;
    ci.compositeAlpha = (caps.supportedCompositeAlpha & VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR)
                            ? VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR
                            : VK_COMPOSITE_ALPHA_INHERIT_BIT_KHR;
    ci.presentMode = s.m_presentMode;
    ci.clipped = VK_TRUE;
    ci.oldSwapchain = old;
    VkSwapchainKHR swapchain = VK_NULL_HANDLE;
    r = vkCreateSwapchainKHR(ctx.device(), &ci, nullptr, &swapchain);
    if (r != VK_SUCCESS) return gpu::vulkanError("swapchain", "vkCreateSwapchainKHR", r);
    s.m_swapchain = {ctx, swapchain};

    uint32_t n = 0;
    vkGetSwapchainImagesKHR(ctx.device(), swapchain, &n, nullptr);
    s.m_images.resize(n);
    vkGetSwapchainImagesKHR(ctx.device(), swapchain, &n, s.m_images.data());

    auto depth = gpu::Image::create(ctx, s.m_extent.width, s.m_extent.height, depthFormat(),
                                    VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                                    VK_IMAGE_ASPECT_DEPTH_BIT, "swapchain depth");
    if (!depth) return depth.error();
    s.m_depth = std::move(*depth);

    for (VkImage img : s.m_images) {
        VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
        vci.image = img;
        vci.viewType = VK_IMAGE_VIEW_TYPE_2D;
        vci.format = format.format;
        vci.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        VkImageView view = VK_NULL_HANDLE;
        r = vkCreateImageView(ctx.device(), &vci, nullptr, &view);
        if (r != VK_SUCCESS) return gpu::vulkanError("swapchain image view", "vkCreateImageView", r);
        s.m_views.emplace_back(ctx, view);
        VkImageView attachments[2] = {view, s.m_depth.view()};
        VkFramebufferCreateInfo fci{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
        fci.renderPass = pass;
        fci.attachmentCount = 2;
        fci.pAttachments = attachments;
        fci.width = s.m_extent.width;
        fci.height = s.m_extent.height;
        fci.layers = 1;
        VkFramebuffer fb = VK_NULL_HANDLE;
        r = vkCreateFramebuffer(ctx.device(), &fci, nullptr, &fb);
        if (r != VK_SUCCESS) return gpu::vulkanError("swapchain framebuffer", "vkCreateFramebuffer", r);
        s.m_framebuffers.emplace_back(ctx, fb);
        auto sem = gpu::createSemaphore(ctx);
        if (!sem) return sem.error();
        s.m_renderDone.push_back(std::move(*sem));
    }
    return s;
}

Swapchain& Swapchain::operator=(Swapchain&& o) noexcept {
    if (this != &o) {
        reset();
        m_swapchain = std::move(o.m_swapchain);
        m_extent = o.m_extent;
        m_format = o.m_format;
        m_presentMode = o.m_presentMode;
        m_minImageCount = o.m_minImageCount;
        m_images = std::move(o.m_images);
        m_views = std::move(o.m_views);
        m_framebuffers = std::move(o.m_framebuffers);
        m_renderDone = std::move(o.m_renderDone);
        m_depth = std::move(o.m_depth);
    }
    return *this;
}

void Swapchain::reset() {
    m_renderDone.clear();
    m_framebuffers.clear();
    m_views.clear();
    m_depth.reset();
    m_images.clear();
    m_swapchain.reset();
}

} // namespace ui
