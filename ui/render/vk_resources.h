#pragma once
// Move-only RAII wrappers for the renderer's Vulkan objects. Each holds a pointer to its VulkanDevice (which outlives
// it); moves use std::exchange.

#include "core/result.h"
#include "ui/render/vk_device.h"

#include <vulkan/vulkan_core.h>

#include <cstdint>
#include <span>
#include <utility>

namespace ui {

/// A host-visible, coherent, persistently mapped buffer. On lavapipe and on integrated GPUs this is the device's own
/// memory; on a discrete GPU vertex data crosses the bus per draw, which is acceptable for a viewer of this size.
class Buffer {
  public:
    Buffer() = default;
    static host::Result<Buffer> create(const VulkanDevice& dev, VkDeviceSize size, VkBufferUsageFlags usage);
    Buffer(Buffer&& o) noexcept { *this = std::move(o); }
    Buffer& operator=(Buffer&& o) noexcept;
    Buffer(const Buffer&) = delete;
    Buffer& operator=(const Buffer&) = delete;
    ~Buffer() { reset(); }
    void reset();

    VkBuffer handle() const { return m_buffer; }
    VkDeviceSize size() const { return m_size; }
    void* mapped() const { return m_mapped; }
    explicit operator bool() const { return m_buffer != VK_NULL_HANDLE; }

  private:
    const VulkanDevice* m_dev = nullptr;
    VkBuffer m_buffer = VK_NULL_HANDLE;
    VkDeviceMemory m_memory = VK_NULL_HANDLE;
    VkDeviceSize m_size = 0;
    void* m_mapped = nullptr;
};

/// A device-local 2D image with one view (depth attachments).
class Image {
  public:
    Image() = default;
    static host::Result<Image> create(const VulkanDevice& dev, uint32_t width, uint32_t height, VkFormat format,
                                      VkImageUsageFlags usage, VkImageAspectFlags aspect);
    Image(Image&& o) noexcept { *this = std::move(o); }
    Image& operator=(Image&& o) noexcept;
    Image(const Image&) = delete;
    Image& operator=(const Image&) = delete;
    ~Image() { reset(); }
    void reset();

    VkImage handle() const { return m_image; }
    VkImageView view() const { return m_view; }

  private:
    const VulkanDevice* m_dev = nullptr;
    VkImage m_image = VK_NULL_HANDLE;
    VkDeviceMemory m_memory = VK_NULL_HANDLE;
    VkImageView m_view = VK_NULL_HANDLE;
};

/// Any VkDevice child destroyed by one vkDestroyX(device, handle, allocator) call.
template <class T, void (*Destroy)(VkDevice, T, const VkAllocationCallbacks*)> class DeviceHandle {
  public:
    DeviceHandle() = default;
    DeviceHandle(const VulkanDevice& dev, T h) : m_dev(&dev), m_h(h) {}
    DeviceHandle(DeviceHandle&& o) noexcept : m_dev(std::exchange(o.m_dev, nullptr)), m_h(std::exchange(o.m_h, T{})) {}
    DeviceHandle& operator=(DeviceHandle&& o) noexcept {
        if (this != &o) {
            reset();
            m_dev = std::exchange(o.m_dev, nullptr);
            m_h = std::exchange(o.m_h, T{});
        }
        return *this;
    }
    DeviceHandle(const DeviceHandle&) = delete;
    DeviceHandle& operator=(const DeviceHandle&) = delete;
    ~DeviceHandle() { reset(); }
    void reset() {
        if (m_dev && m_h) Destroy(m_dev->device(), m_h, nullptr);
        m_h = T{};
    }
    T get() const { return m_h; }

  private:
    const VulkanDevice* m_dev = nullptr;
    T m_h{};
};

using Pipeline = DeviceHandle<VkPipeline, vkDestroyPipeline>;
using PipelineLayout = DeviceHandle<VkPipelineLayout, vkDestroyPipelineLayout>;
using RenderPass = DeviceHandle<VkRenderPass, vkDestroyRenderPass>;
using Framebuffer = DeviceHandle<VkFramebuffer, vkDestroyFramebuffer>;
using ImageView = DeviceHandle<VkImageView, vkDestroyImageView>;
using Semaphore = DeviceHandle<VkSemaphore, vkDestroySemaphore>;
using Fence = DeviceHandle<VkFence, vkDestroyFence>;
using DescriptorPool = DeviceHandle<VkDescriptorPool, vkDestroyDescriptorPool>;
using ShaderModule = DeviceHandle<VkShaderModule, vkDestroyShaderModule>;

host::Result<ShaderModule> createShaderModule(const VulkanDevice& dev, std::span<const uint32_t> spirv,
                                              const char* name);
host::Result<Semaphore> createSemaphore(const VulkanDevice& dev);
host::Result<Fence> createFence(const VulkanDevice& dev, bool signalled);

} // namespace ui
