#include "ui/render/vk_device.h"

#include "ui/platform/window.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>

namespace ui {

const char* vkResultName(VkResult r) {
    switch (r) {
    case VK_SUCCESS:
        return "VK_SUCCESS";
    case VK_NOT_READY:
        return "VK_NOT_READY";
    case VK_TIMEOUT:
        return "VK_TIMEOUT";
    case VK_SUBOPTIMAL_KHR:
        return "VK_SUBOPTIMAL_KHR";
    case VK_ERROR_OUT_OF_HOST_MEMORY:
        return "VK_ERROR_OUT_OF_HOST_MEMORY";
    case VK_ERROR_OUT_OF_DEVICE_MEMORY:
        return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
    case VK_ERROR_INITIALIZATION_FAILED:
        return "VK_ERROR_INITIALIZATION_FAILED";
    case VK_ERROR_DEVICE_LOST:
        return "VK_ERROR_DEVICE_LOST";
    case VK_ERROR_LAYER_NOT_PRESENT:
        return "VK_ERROR_LAYER_NOT_PRESENT";
    case VK_ERROR_EXTENSION_NOT_PRESENT:
        return "VK_ERROR_EXTENSION_NOT_PRESENT";
    case VK_ERROR_FEATURE_NOT_PRESENT:
        return "VK_ERROR_FEATURE_NOT_PRESENT";
    case VK_ERROR_INCOMPATIBLE_DRIVER:
        return "VK_ERROR_INCOMPATIBLE_DRIVER";
    case VK_ERROR_SURFACE_LOST_KHR:
        return "VK_ERROR_SURFACE_LOST_KHR";
    case VK_ERROR_OUT_OF_DATE_KHR:
        return "VK_ERROR_OUT_OF_DATE_KHR";
    default:
        return "VkResult (other)";
    }
}

host::Error vkError(const char* what, VkResult result) {
    return host::Error::runtime(std::string(what) + " failed: " + vkResultName(result) + " (" +
                                std::to_string(static_cast<int>(result)) + ")");
}

namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

int typeRank(VkPhysicalDeviceType t) {
    switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
        return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
        return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
        return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
        return 1;
    default:
        return 0;
    }
}

bool hasLayer(const char* name) {
    uint32_t n = 0;
    vkEnumerateInstanceLayerProperties(&n, nullptr);
    std::vector<VkLayerProperties> layers(n);
    vkEnumerateInstanceLayerProperties(&n, layers.data());
    for (const auto& l : layers)
        if (std::strcmp(l.layerName, name) == 0) return true;
    return false;
}

} // namespace

VkBool32 VKAPI_PTR VulkanDevice::onMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                           VkDebugUtilsMessageTypeFlagsEXT types,
                                           const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
    auto* self = static_cast<VulkanDevice*>(user);
    if (severity < VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) return VK_FALSE;
    // General warnings come from the loader (e.g. "env var VK_INSTANCE_LAYERS defined and adding layers"), not from
    // validation; they say nothing about our use of the API.
    const bool isGeneralOnly =
        !(types & (VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT));
    if (isGeneralOnly && !(severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT)) return VK_FALSE;
    self->m_messageCount.fetch_add(1);
    std::lock_guard lock(self->m_msgMutex);
    if (self->m_messages.size() < 32) self->m_messages.emplace_back(data && data->pMessage ? data->pMessage : "");
    return VK_FALSE;
}

std::vector<std::string> VulkanDevice::validationMessages() const {
    std::lock_guard lock(m_msgMutex);
    return m_messages;
}

host::Result<std::unique_ptr<VulkanDevice>> VulkanDevice::create(const Window& window, const DeviceOptions& options) {
    std::unique_ptr<VulkanDevice> d(new VulkanDevice());
    bool validation = options.validation == 1;
    if (options.validation < 0) {
        const char* env = std::getenv("WALKSCAN_VALIDATION");
        validation = env && std::string(env) == "1";
    }
    const char* validationLayer = "VK_LAYER_KHRONOS_validation";
    if (validation && !hasLayer(validationLayer))
        return host::Error::runtime("validation was asked for (WALKSCAN_VALIDATION=1) but VK_LAYER_KHRONOS_validation "
                                    "is not installed (Debian package vulkan-validationlayers)");

    // 1. Instance with the surface extensions the window needs.
    std::vector<std::string> extNames = Window::requiredInstanceExtensions();
    if (validation) extNames.emplace_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    std::vector<const char*> exts;
    for (const auto& e : extNames) exts.push_back(e.c_str());
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "walkscan-ui";
    app.apiVersion = VK_API_VERSION_1_1;
    VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    ici.pApplicationInfo = &app;
    ici.enabledExtensionCount = static_cast<uint32_t>(exts.size());
    ici.ppEnabledExtensionNames = exts.data();
    if (validation) {
        ici.enabledLayerCount = 1;
        ici.ppEnabledLayerNames = &validationLayer;
    }
    VkDebugUtilsMessengerCreateInfoEXT mci{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    mci.messageSeverity =
        VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    mci.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                      VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    mci.pfnUserCallback = onMessage;
    mci.pUserData = d.get();
    if (validation) ici.pNext = &mci; // also reports on vkCreateInstance / vkDestroyInstance
    VkResult r = vkCreateInstance(&ici, nullptr, &d->m_instance);
    if (r != VK_SUCCESS) return vkError("vkCreateInstance (is a Vulkan driver installed? mesa-vulkan-drivers)", r);
    if (validation) {
        auto createMessenger = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(d->m_instance, "vkCreateDebugUtilsMessengerEXT"));
        if (!createMessenger) return host::Error::runtime("vkCreateDebugUtilsMessengerEXT is missing");
        r = createMessenger(d->m_instance, &mci, nullptr, &d->m_messenger);
        if (r != VK_SUCCESS) return vkError("vkCreateDebugUtilsMessengerEXT", r);
    }

    // 2. The window's surface.
    auto surface = window.createSurface(d->m_instance);
    if (!surface) return surface.error();
    d->m_surface = *surface;

    // 3. A physical device with a queue family that draws and presents.
    uint32_t count = 0;
    vkEnumeratePhysicalDevices(d->m_instance, &count, nullptr);
    std::vector<VkPhysicalDevice> devices(count);
    vkEnumeratePhysicalDevices(d->m_instance, &count, devices.data());
    const char* forced = std::getenv("WALKSCAN_DEVICE");
    std::string want = forced ? lower(forced) : std::string("auto");
    int bestScore = -1;
    std::string seen;
    for (VkPhysicalDevice pd : devices) {
        VkPhysicalDeviceProperties props;
        vkGetPhysicalDeviceProperties(pd, &props);
        std::string name = props.deviceName;
        seen += (seen.empty() ? "" : ", ") + name;
        uint32_t qn = 0;
        vkGetPhysicalDeviceQueueFamilyProperties(pd, &qn, nullptr);
        std::vector<VkQueueFamilyProperties> qf(qn);
        vkGetPhysicalDeviceQueueFamilyProperties(pd, &qn, qf.data());
        int family = -1;
        for (uint32_t i = 0; i < qn; ++i) {
            VkBool32 present = VK_FALSE;
            vkGetPhysicalDeviceSurfaceSupportKHR(pd, i, d->m_surface, &present);
            if ((qf[i].queueFlags & VK_QUEUE_GRAPHICS_BIT) && present) {
                family = static_cast<int>(i);
                break;
            }
        }
        if (family < 0) continue;
        bool isCpu = props.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
        int score = typeRank(props.deviceType);
        if (want == "cpu")
            score = isCpu ? 10 : -1;
        else if (want == "gpu")
            score = isCpu ? -1 : score;
        else if (want != "auto")
            score = lower(name).find(want) != std::string::npos ? 10 : -1;
        if (score > bestScore) {
            bestScore = score;
            d->m_physical = pd;
            d->m_props = props;
            d->m_queueFamily = static_cast<uint32_t>(family);
        }
    }
    if (!d->m_physical)
        return host::Error::runtime("no Vulkan device can draw to this window" +
                                    (forced ? std::string(" matching WALKSCAN_DEVICE=") + forced : std::string()) +
                                    " (devices seen: " + (seen.empty() ? "none" : seen) + ")");
    d->m_name = d->m_props.deviceName;
    vkGetPhysicalDeviceMemoryProperties(d->m_physical, &d->m_memProps);

    // 4. Logical device with the swapchain extension and, where offered, large points.
    VkPhysicalDeviceFeatures supported{};
    vkGetPhysicalDeviceFeatures(d->m_physical, &supported);
    VkPhysicalDeviceFeatures enabled{};
    if (supported.largePoints) {
        enabled.largePoints = VK_TRUE;
        d->m_maxPointSize = std::max(1.f, d->m_props.limits.pointSizeRange[1]);
    }
    float priority = 1.f;
    VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qci.queueFamilyIndex = d->m_queueFamily;
    qci.queueCount = 1;
    qci.pQueuePriorities = &priority;
    const char* devExt = VK_KHR_SWAPCHAIN_EXTENSION_NAME;
    VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    dci.queueCreateInfoCount = 1;
    dci.pQueueCreateInfos = &qci;
    dci.enabledExtensionCount = 1;
    dci.ppEnabledExtensionNames = &devExt;
    dci.pEnabledFeatures = &enabled;
    r = vkCreateDevice(d->m_physical, &dci, nullptr, &d->m_device);
    if (r != VK_SUCCESS) return vkError("vkCreateDevice", r);
    vkGetDeviceQueue(d->m_device, d->m_queueFamily, 0, &d->m_queue);

    VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pci.queueFamilyIndex = d->m_queueFamily;
    r = vkCreateCommandPool(d->m_device, &pci, nullptr, &d->m_pool);
    if (r != VK_SUCCESS) return vkError("vkCreateCommandPool", r);
    return d;
}

VulkanDevice::~VulkanDevice() {
    if (m_device) {
        vkDeviceWaitIdle(m_device);
        if (m_pool) vkDestroyCommandPool(m_device, m_pool, nullptr);
        vkDestroyDevice(m_device, nullptr);
    }
    if (m_surface) vkDestroySurfaceKHR(m_instance, m_surface, nullptr);
    if (m_messenger) {
        auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(m_instance, "vkDestroyDebugUtilsMessengerEXT"));
        if (destroy) destroy(m_instance, m_messenger, nullptr);
    }
    if (m_instance) vkDestroyInstance(m_instance, nullptr);
}

uint32_t VulkanDevice::findMemoryType(uint32_t typeBits, VkMemoryPropertyFlags wanted) const {
    for (uint32_t i = 0; i < m_memProps.memoryTypeCount; ++i)
        if ((typeBits & (1u << i)) && (m_memProps.memoryTypes[i].propertyFlags & wanted) == wanted) return i;
    return UINT32_MAX;
}

host::Status VulkanDevice::submitNow(const std::function<void(VkCommandBuffer)>& record) const {
    VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    ai.commandPool = m_pool;
    ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ai.commandBufferCount = 1;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    VkResult r = vkAllocateCommandBuffers(m_device, &ai, &cmd);
    if (r != VK_SUCCESS) return vkError("vkAllocateCommandBuffers", r);
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vkBeginCommandBuffer(cmd, &bi);
    record(cmd);
    vkEndCommandBuffer(cmd);
    VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.commandBufferCount = 1;
    si.pCommandBuffers = &cmd;
    r = vkQueueSubmit(m_queue, 1, &si, VK_NULL_HANDLE);
    if (r == VK_SUCCESS) r = vkQueueWaitIdle(m_queue);
    vkFreeCommandBuffers(m_device, m_pool, 1, &cmd);
    if (r != VK_SUCCESS) return vkError("vkQueueSubmit (one-off)", r);
    return host::Ok{};
}

} // namespace ui
