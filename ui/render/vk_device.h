#pragma once
// The renderer's Vulkan device: instance (with the Khronos validation layer and a message counter when asked), the
// window's surface, a physical device that can draw and present to it, one graphics+present queue and a command
// pool. Not copyable or movable; everything the renderer makes from it holds a pointer to it and dies first.
//
// Device choice: the environment variable WALKSCAN_DEVICE ("cpu", "gpu" or a case-insensitive substring of the
// device name) forces one; otherwise discrete > integrated > virtual > CPU (lavapipe), among devices that present.

#include "core/result.h"

#include <vulkan/vulkan_core.h>

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace ui {

class Window;

struct DeviceOptions {
    /// Validation layer and messenger; unset: on when WALKSCAN_VALIDATION is "1".
    int validation = -1; ///< -1 from the environment, 0 off, 1 on
};

class VulkanDevice {
  public:
    static host::Result<std::unique_ptr<VulkanDevice>> create(const Window& window, const DeviceOptions& options = {});
    VulkanDevice(const VulkanDevice&) = delete;
    VulkanDevice& operator=(const VulkanDevice&) = delete;
    ~VulkanDevice();

    VkInstance instance() const { return m_instance; }
    VkSurfaceKHR surface() const { return m_surface; }
    VkPhysicalDevice physical() const { return m_physical; }
    VkDevice device() const { return m_device; }
    VkQueue queue() const { return m_queue; }
    uint32_t queueFamily() const { return m_queueFamily; }
    VkCommandPool commandPool() const { return m_pool; }
    const VkPhysicalDeviceProperties& properties() const { return m_props; }
    const std::string& deviceName() const { return m_name; }
    bool isCpuDevice() const { return m_props.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU; }
    /// Largest point size the pipeline may use (1 without the largePoints feature).
    float maxPointSize() const { return m_maxPointSize; }

    bool isValidationEnabled() const { return m_messenger != VK_NULL_HANDLE; }
    /// Validation warnings and errors since creation.
    uint32_t validationMessageCount() const { return m_messageCount.load(); }
    std::vector<std::string> validationMessages() const;

    uint32_t findMemoryType(uint32_t typeBits, VkMemoryPropertyFlags wanted) const;
    /// Records and submits a one-off command buffer, then waits for it.
    host::Status submitNow(const std::function<void(VkCommandBuffer)>& record) const;

  private:
    VulkanDevice() = default;
    static VkBool32 VKAPI_PTR onMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                        VkDebugUtilsMessageTypeFlagsEXT types,
                                        const VkDebugUtilsMessengerCallbackDataEXT* data, void* user);

    VkInstance m_instance = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT m_messenger = VK_NULL_HANDLE;
    VkSurfaceKHR m_surface = VK_NULL_HANDLE;
    VkPhysicalDevice m_physical = VK_NULL_HANDLE;
    VkPhysicalDeviceProperties m_props{};
    VkPhysicalDeviceMemoryProperties m_memProps{};
    VkDevice m_device = VK_NULL_HANDLE;
    VkQueue m_queue = VK_NULL_HANDLE;
    uint32_t m_queueFamily = 0;
    VkCommandPool m_pool = VK_NULL_HANDLE;
    std::string m_name;
    float m_maxPointSize = 1.f;
    std::atomic<uint32_t> m_messageCount{0};
    mutable std::mutex m_msgMutex;
    std::vector<std::string> m_messages;
};

/// "vkCreateX failed: VK_ERROR_..." as an error value.
host::Error vkError(const char* what, VkResult result);
const char* vkResultName(VkResult result);

} // namespace ui
