#pragma once
// The Vulkan context of walkscan, shared by the compute core and the viewer: an instance (headless, or with the
// window's surface when a renderer asks), one physical device chosen by a readable rule, a logical device with one
// queue (compute, and graphics + present for a renderer), and, when asked, the Khronos validation layer with a debug
// messenger that counts its messages (tests assert the count is zero).
//
// Device choice: discrete > integrated > virtual > CPU (lavapipe). ContextOptions::device or the environment variable
// WALKSCAN_DEVICE forces one: "auto", "gpu" (any non-CPU device), "discrete", "integrated", "virtual", "cpu", or a
// case-insensitive substring of the device name. The chosen device and the reason are kept as text.
//
// The context owns the VkInstance and VkDevice; everything made from it (buffers, pipelines, sequences) holds a
// pointer to it and must be destroyed first. It is neither copyable nor movable; create() hands out a unique_ptr.

#include "gpu/device_info.h"

#include "core/result.h"

#include <vulkan/vulkan_core.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gpu {

enum class MessageSeverity { Info, Warning, Error };

/// Makes a window's surface once the instance exists (a renderer's window: glfwCreateWindowSurface).
class SurfaceFactory {
  public:
    virtual ~SurfaceFactory() = default;
    /// The surface, owned by the context from then on. An error fails Context::create() with it.
    virtual host::Result<VkSurfaceKHR> createSurface(VkInstance instance) const = 0;
};

struct ContextOptions {
    /// "auto", "gpu", "discrete", "integrated", "virtual", "cpu" or a name substring. Unset: the environment variable
    /// WALKSCAN_DEVICE, else "auto".
    std::optional<std::string> device;
    /// Enables VK_LAYER_KHRONOS_validation (with synchronization validation) and a debug messenger. Unset: enabled
    /// when the environment variable WALKSCAN_VALIDATION is "1". Fails when asked for and the layer is missing.
    std::optional<bool> validation;
    /// Extra extensions, e.g. from a renderer that shares the device (surface and swapchain extensions). Missing
    /// instance extensions fail create(); a device lacking a device extension is unsuitable, with that reason.
    std::vector<std::string> instanceExtensions;
    std::vector<std::string> deviceExtensions;
    /// The queue must also do graphics (a renderer sharing the device); devices without such a family are
    /// unsuitable.
    bool isGraphicsQueueRequired = false;
    /// The window whose surface the queue must present to (a renderer sharing the device); it must stay valid during
    /// create(). The context owns the surface and destroys it before the instance; a device without a queue family
    /// that presents to it is unsuitable, with that reason. Null: headless.
    const SurfaceFactory* surface = nullptr;
    /// Core features turned on where the chosen device supports them (e.g. largePoints for a renderer);
    /// enabledFeatures() says which were. A device lacking one is still suitable. It must stay valid during create().
    /// Null: none.
    const VkPhysicalDeviceFeatures* optionalFeatures = nullptr;
    /// pNext chain of feature structs passed to vkCreateDevice (for example VkPhysicalDeviceVulkan12Features, not
    /// VkPhysicalDeviceFeatures2: core features go in optionalFeatures); it must stay valid during create(). Null:
    /// none.
    const void* deviceFeatures = nullptr;
    /// Called for every validation message, in addition to counting it; may be called from driver threads.
    std::function<void(MessageSeverity, std::string_view)> onMessage;
    std::string applicationName = "walkscan";
};

class Context {
  public:
    /// Creates the instance, chooses a device and creates it. Errors (no loader driver, no suitable device, the
    /// forced device absent, validation layer missing) are Error::runtime with the steps tried and the devices seen;
    /// a malformed `device` option is Error::badInput.
    static host::Result<std::unique_ptr<Context>> create(const ContextOptions& options = {});

    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;
    ~Context();

    VkInstance instance() const { return m_instance; }
    VkPhysicalDevice physicalDevice() const { return m_physical; }
    VkDevice device() const { return m_device; }
    /// The one queue. Submit, present and wait through submit(), present() and waitIdle(), which serialise callers
    /// (VkQueue needs external synchronisation): a renderer and the compute kernels may share it from two threads.
    VkQueue queue() const { return m_queue; }
    std::uint32_t queueFamily() const { return m_queueFamily; }
    /// The window's surface (ContextOptions::surface), or VK_NULL_HANDLE when headless.
    VkSurfaceKHR surface() const { return m_surface; }
    /// The optional core features that were turned on.
    const VkPhysicalDeviceFeatures& enabledFeatures() const { return m_features; }

    /// Every device the loader reported, in enumeration order, each with its suitability.
    const std::vector<DeviceInfo>& devices() const { return m_devices; }
    const DeviceInfo& chosen() const { return m_devices[m_chosen]; }
    const DeviceLimits& limits() const { return chosen().limits; }
    /// One sentence: the rule applied and why this device won, e.g. "auto: the only suitable device".
    const std::string& selectionReason() const { return m_reason; }

    bool isValidationEnabled() const { return m_debugMessenger != VK_NULL_HANDLE; }
    /// Warnings and errors reported by the validation layer since creation (or the last reset).
    std::uint32_t validationMessageCount() const { return m_messageCount.load(); }
    /// The first messages (at most 32), for test diagnostics.
    std::vector<std::string> validationMessages() const;
    void resetValidationMessages();

    /// vkQueueSubmit of one batch under the queue's lock; safe to call from several threads.
    VkResult submit(const VkSubmitInfo& info, VkFence fence) const;
    /// vkQueuePresentKHR under the queue's lock.
    VkResult present(const VkPresentInfoKHR& info) const;
    /// vkQueueWaitIdle under the queue's lock: all work submitted so far, by any caller, has finished.
    VkResult waitIdle() const;

    /// A memory type index allowed by `typeBits` with all `required` flags, preferring one that also has `preferred`.
    host::Result<std::uint32_t> findMemoryType(std::uint32_t typeBits, VkMemoryPropertyFlags required,
                                               VkMemoryPropertyFlags preferred) const;
    VkMemoryPropertyFlags memoryTypeFlags(std::uint32_t index) const;

    /// Names an object for validation messages and debuggers; does nothing without validation.
    void setObjectName(VkObjectType type, std::uint64_t handle, const std::string& name) const;

  private:
    Context() = default;
    host::Status createInstance(const ContextOptions& options, bool wantValidation);
    host::Status createDevice(const ContextOptions& options);
    static VKAPI_ATTR VkBool32 VKAPI_CALL debugCallback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                        VkDebugUtilsMessageTypeFlagsEXT types,
                                                        const VkDebugUtilsMessengerCallbackDataEXT* data, void* user);

    VkInstance m_instance = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT m_debugMessenger = VK_NULL_HANDLE;
    VkSurfaceKHR m_surface = VK_NULL_HANDLE;
    VkPhysicalDeviceFeatures m_features{};
    VkPhysicalDevice m_physical = VK_NULL_HANDLE;
    VkDevice m_device = VK_NULL_HANDLE;
    VkQueue m_queue = VK_NULL_HANDLE;
    std::uint32_t m_queueFamily = 0;
    VkPhysicalDeviceMemoryProperties m_memory{};
    PFN_vkSetDebugUtilsObjectNameEXT m_setObjectName = nullptr;

    std::vector<DeviceInfo> m_devices;
    std::size_t m_chosen = 0;
    std::string m_reason;

    std::function<void(MessageSeverity, std::string_view)> m_onMessage;
    std::atomic<std::uint32_t> m_messageCount{0};
    mutable std::mutex m_queueMutex;
    mutable std::mutex m_messageMutex;
    std::vector<std::string> m_messages;
};

/// "VK_ERROR_OUT_OF_DEVICE_MEMORY" etc.
const char* resultName(VkResult result);

/// An Error::runtime for a failed Vulkan call: "<what>: <call> failed with VK_ERROR_...".
host::Error vulkanError(const std::string& what, const char* call, VkResult result);

} // namespace gpu
