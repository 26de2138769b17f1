#include "gpu/context.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <iterator>

namespace gpu {

namespace {

constexpr const char* VALIDATION_LAYER = "VK_LAYER_KHRONOS_validation";
constexpr std::uint32_t API_VERSION = VK_API_VERSION_1_2;
constexpr std::size_t MAX_KEPT_MESSAGES = 32;

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

std::string versionText(std::uint32_t v) {
    return std::to_string(VK_API_VERSION_MAJOR(v)) + "." + std::to_string(VK_API_VERSION_MINOR(v)) + "." +
           std::to_string(VK_API_VERSION_PATCH(v));
}

const char* envOrNull(const char* name) {
    const char* v = std::getenv(name);
    return (v && *v) ? v : nullptr;
}

/// Where the loader looked for drivers, for error messages.
std::string driverSearchText() {
    std::string s;
    for (const char* var : {"VK_DRIVER_FILES", "VK_ICD_FILENAMES", "VK_ADD_DRIVER_FILES"}) {
        if (const char* v = envOrNull(var)) s += std::string(s.empty() ? "" : ", ") + var + "=" + v;
    }
    if (s.empty()) s = "the default driver manifest folders (/usr/share/vulkan/icd.d, /etc/vulkan/icd.d)";
    return "driver manifests from " + s;
}

DeviceType toType(VkPhysicalDeviceType t) {
    switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
        return DeviceType::Discrete;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
        return DeviceType::Integrated;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
        return DeviceType::Virtual;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
        return DeviceType::Cpu;
    default:
        return DeviceType::Other;
    }
}

/// The compute queue family (with graphics too when `needsGraphics`, presenting to `surface` when there is one): one
/// with timestamps if any, else the first. -1 when none.
int pickQueueFamily(VkPhysicalDevice pd, bool needsGraphics, VkSurfaceKHR surface, std::uint32_t& timestampBits) {
    std::uint32_t n = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, nullptr);
    std::vector<VkQueueFamilyProperties> families(n);
    vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, families.data());
    const VkQueueFlags want = VK_QUEUE_COMPUTE_BIT | (needsGraphics ? VK_QUEUE_GRAPHICS_BIT : 0);
    int first = -1;
    for (std::uint32_t i = 0; i < n; ++i) {
        if ((families[i].queueFlags & want) != want) continue;
        if (surface != VK_NULL_HANDLE) {
            VkBool32 presents = VK_FALSE;
            if (vkGetPhysicalDeviceSurfaceSupportKHR(pd, i, surface, &presents) != VK_SUCCESS || !presents) continue;
        }
        if (families[i].timestampValidBits > 0) {
            timestampBits = families[i].timestampValidBits;
            return int(i);
        }
        if (first < 0) first = int(i);
    }
    timestampBits = 0;
    return first;
}

DeviceInfo describeDevice(VkPhysicalDevice pd, std::uint32_t index, const ContextOptions& options, VkSurfaceKHR surface,
                          int& queueFamily) {
    VkPhysicalDeviceProperties base{};
    vkGetPhysicalDeviceProperties(pd, &base);

    DeviceInfo info;
    info.index = index;
    info.name = base.deviceName;
    info.type = toType(base.deviceType);
    info.apiVersion = versionText(base.apiVersion);
    info.driverVersion = versionText(base.driverVersion);
    info.vendorId = base.vendorID;
    info.deviceId = base.deviceID;

    DeviceLimits& lim = info.limits;
    lim.maxStorageBufferRange = base.limits.maxStorageBufferRange;
    for (int i = 0; i < 3; ++i) {
        lim.maxWorkGroupCount[i] = base.limits.maxComputeWorkGroupCount[i];
        lim.maxWorkGroupSize[i] = base.limits.maxComputeWorkGroupSize[i];
    }
    lim.maxWorkGroupInvocations = base.limits.maxComputeWorkGroupInvocations;
    lim.maxPushConstantsSize = base.limits.maxPushConstantsSize;
    lim.maxStorageBuffersPerStage = base.limits.maxPerStageDescriptorStorageBuffers;
    lim.minStorageBufferOffsetAlignment = base.limits.minStorageBufferOffsetAlignment;
    lim.timestampPeriod = base.limits.timestampPeriod;

    if (base.apiVersion < API_VERSION) {
        info.unsuitableReason = "supports Vulkan " + info.apiVersion + ", walkscan needs 1.2";
        queueFamily = -1;
        return info;
    }

    // Vulkan 1.1/1.2 properties; valid to query because the device is 1.2+.
    VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
    VkPhysicalDeviceSubgroupProperties subgroup{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES, &driver};
    VkPhysicalDeviceMaintenance3Properties maint3{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES,
                                                  &subgroup};
    VkPhysicalDeviceProperties2 props2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &maint3};
    vkGetPhysicalDeviceProperties2(pd, &props2);
    info.driverName = driver.driverName;
    info.driverInfo = driver.driverInfo;
    lim.subgroupSize = subgroup.subgroupSize;
    lim.maxMemoryAllocationSize = maint3.maxMemoryAllocationSize;

    VkPhysicalDeviceMemoryProperties mem{};
    vkGetPhysicalDeviceMemoryProperties(pd, &mem);
    for (std::uint32_t h = 0; h < mem.memoryHeapCount; ++h) {
        if (mem.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
            lim.deviceLocalHeapBytes = std::max<std::uint64_t>(lim.deviceLocalHeapBytes, mem.memoryHeaps[h].size);
    }

    queueFamily = pickQueueFamily(pd, options.isGraphicsQueueRequired, surface, lim.timestampValidBits);
    if (queueFamily < 0) {
        info.unsuitableReason =
            std::string(options.isGraphicsQueueRequired ? "has no queue for both graphics and compute"
                                                        : "has no compute queue") +
            (surface != VK_NULL_HANDLE ? " that presents to the window" : "");
        return info;
    }

    std::uint32_t n = 0;
    vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, nullptr);
    std::vector<VkExtensionProperties> exts(n);
    vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, exts.data());
    for (const std::string& want : options.deviceExtensions) {
        bool found = std::any_of(exts.begin(), exts.end(),
                                 [&](const VkExtensionProperties& e) { return want == e.extensionName; });
        if (!found) {
            info.unsuitableReason = "lacks the device extension " + want;
            return info;
        }
    }
    info.isSuitable = true;
    return info;
}

std::string deviceListText(const std::vector<DeviceInfo>& devices) {
    if (devices.empty()) return "none";
    std::string s;
    for (const DeviceInfo& d : devices) {
        if (!s.empty()) s += "; ";
        s += "'" + d.name + "' (" + deviceTypeName(d.type) + ", Vulkan " + d.apiVersion +
             (d.isSuitable ? ")" : ", unsuitable: " + d.unsuitableReason + ")");
    }
    return s;
}

int rank(DeviceType t) {
    return int(t);
}

struct Choice {
    std::size_t index = 0;
    std::string reason;
};

/// Applies the selection rule `request` (already lower-case) to the devices. `source` names where it came from.
host::Result<Choice> chooseDevice(const std::vector<DeviceInfo>& devices, const std::string& request,
                                  const std::string& source) {
    std::vector<std::size_t> suitable;
    for (std::size_t i = 0; i < devices.size(); ++i) {
        if (devices[i].isSuitable) suitable.push_back(i);
    }
    const std::string seen = "devices found: " + deviceListText(devices);
    if (suitable.empty()) {
        return host::Error::runtime("no suitable Vulkan device (needs Vulkan 1.2 and a compute queue); " + seen);
    }

    auto best = [&](auto accept) -> std::optional<std::size_t> {
        std::optional<std::size_t> b;
        for (std::size_t i : suitable) {
            if (!accept(devices[i])) continue;
            if (!b || rank(devices[i].type) < rank(devices[*b].type)) b = i;
        }
        return b;
    };
    auto countOf = [&](auto accept) {
        return std::count_if(suitable.begin(), suitable.end(), [&](std::size_t i) { return accept(devices[i]); });
    };

    if (request == "auto") {
        auto all = [](const DeviceInfo&) { return true; };
        std::size_t i = *best(all);
        std::string why = suitable.size() == 1
                              ? "the only suitable device"
                              : "the best-ranked of " + std::to_string(suitable.size()) + " suitable devices";
        return Choice{i, source + ": prefers discrete > integrated > virtual > cpu; '" + devices[i].name + "' (" +
                             deviceTypeName(devices[i].type) + ") is " + why};
    }

    std::optional<DeviceType> wantType;
    if (request == "discrete") wantType = DeviceType::Discrete;
    if (request == "integrated") wantType = DeviceType::Integrated;
    if (request == "virtual") wantType = DeviceType::Virtual;
    if (request == "cpu") wantType = DeviceType::Cpu;
    if (wantType || request == "gpu") {
        auto accept = [&](const DeviceInfo& d) {
            return wantType ? d.type == *wantType
                            : (d.type == DeviceType::Discrete || d.type == DeviceType::Integrated ||
                               d.type == DeviceType::Virtual);
        };
        auto i = best(accept);
        if (!i) return host::Error::runtime(source + ": no suitable " + request + " device; " + seen);
        return Choice{*i, source + ": '" + devices[*i].name + "' is " +
                              (countOf(accept) == 1 ? "the only suitable " : "the best-ranked suitable ") + request +
                              " device"};
    }

    auto byName = [&](const DeviceInfo& d) { return lower(d.name).find(request) != std::string::npos; };
    auto i = best(byName);
    if (!i) {
        return host::Error::runtime(source + ": no suitable device whose name contains '" + request + "'; " + seen);
    }
    return Choice{*i, source + ": the name '" + devices[*i].name + "' contains '" + request + "'"};
}

bool hasLayer(const char* name) {
    std::uint32_t n = 0;
    vkEnumerateInstanceLayerProperties(&n, nullptr);
    std::vector<VkLayerProperties> layers(n);
    vkEnumerateInstanceLayerProperties(&n, layers.data());
    return std::any_of(layers.begin(), layers.end(),
                       [&](const VkLayerProperties& l) { return !std::strcmp(l.layerName, name); });
}

std::vector<std::string> instanceExtensionNames(const char* layer) {
    std::uint32_t n = 0;
    vkEnumerateInstanceExtensionProperties(layer, &n, nullptr);
    std::vector<VkExtensionProperties> exts(n);
    vkEnumerateInstanceExtensionProperties(layer, &n, exts.data());
    std::vector<std::string> names;
    for (const auto& e : exts) names.emplace_back(e.extensionName);
    return names;
}

} // namespace

const char* deviceTypeName(DeviceType type) {
    // In the order of DeviceType.
    static constexpr const char* NAMES[] = {"discrete", "integrated", "virtual", "cpu", "other"};
    const auto i = static_cast<std::size_t>(type);
    return i < std::size(NAMES) ? NAMES[i] : "other";
}

const char* resultName(VkResult r) {
    switch (r) {
    case VK_SUCCESS:
        return "VK_SUCCESS";
    case VK_NOT_READY:
        return "VK_NOT_READY";
    case VK_TIMEOUT:
        return "VK_TIMEOUT";
    case VK_INCOMPLETE:
        return "VK_INCOMPLETE";
    case VK_SUBOPTIMAL_KHR:
        return "VK_SUBOPTIMAL_KHR";
    case VK_ERROR_OUT_OF_DATE_KHR:
        return "VK_ERROR_OUT_OF_DATE_KHR";
    case VK_ERROR_SURFACE_LOST_KHR:
        return "VK_ERROR_SURFACE_LOST_KHR";
    case VK_ERROR_OUT_OF_HOST_MEMORY:
        return "VK_ERROR_OUT_OF_HOST_MEMORY";
    case VK_ERROR_OUT_OF_DEVICE_MEMORY:
        return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
    case VK_ERROR_INITIALIZATION_FAILED:
        return "VK_ERROR_INITIALIZATION_FAILED";
    case VK_ERROR_DEVICE_LOST:
        return "VK_ERROR_DEVICE_LOST";
    case VK_ERROR_MEMORY_MAP_FAILED:
        return "VK_ERROR_MEMORY_MAP_FAILED";
    case VK_ERROR_LAYER_NOT_PRESENT:
        return "VK_ERROR_LAYER_NOT_PRESENT";
    case VK_ERROR_EXTENSION_NOT_PRESENT:
        return "VK_ERROR_EXTENSION_NOT_PRESENT";
    case VK_ERROR_FEATURE_NOT_PRESENT:
        return "VK_ERROR_FEATURE_NOT_PRESENT";
    case VK_ERROR_INCOMPATIBLE_DRIVER:
        return "VK_ERROR_INCOMPATIBLE_DRIVER";
    case VK_ERROR_TOO_MANY_OBJECTS:
        return "VK_ERROR_TOO_MANY_OBJECTS";
    case VK_ERROR_FORMAT_NOT_SUPPORTED:
        return "VK_ERROR_FORMAT_NOT_SUPPORTED";
    case VK_ERROR_FRAGMENTED_POOL:
        return "VK_ERROR_FRAGMENTED_POOL";
    case VK_ERROR_OUT_OF_POOL_MEMORY:
        return "VK_ERROR_OUT_OF_POOL_MEMORY";
    case VK_ERROR_INVALID_SHADER_NV:
        return "VK_ERROR_INVALID_SHADER_NV";
    default:
        return "VK_ERROR_UNKNOWN";
    }
}

host::Error vulkanError(const std::string& what, const char* call, VkResult result) {
    return host::Error::runtime(what + ": " + call + " failed with " + resultName(result) + " (" +
                                std::to_string(int(result)) + ")");
}

host::Result<std::unique_ptr<Context>> Context::create(const ContextOptions& options) {
    std::unique_ptr<Context> ctx(new Context());
    ctx->m_onMessage = options.onMessage;

    // 1. Decide what was asked for, before touching the driver, so a malformed request is a usage error.
    std::string request = "auto";
    std::string source = "auto (no device requested)";
    if (options.device) {
        request = lower(*options.device);
        source = "device option '" + *options.device + "'";
    } else if (const char* env = envOrNull("WALKSCAN_DEVICE")) {
        request = lower(env);
        source = std::string("WALKSCAN_DEVICE=") + env;
    }
    if (request.empty()) return host::Error::badInput(source + ": empty device name");
    const char* valEnv = envOrNull("WALKSCAN_VALIDATION");
    const bool wantValidation = options.validation.value_or(valEnv && std::string(valEnv) == "1");

    // 2. The instance: Vulkan 1.2, the requested extensions, validation and debug messenger when asked.
    WS_TRY(ctx->createInstance(options, wantValidation));

    // 3. The window's surface, when a renderer shares the context: devices are judged on presenting to it.
    if (options.surface) {
        auto surface = options.surface->createSurface(ctx->m_instance);
        if (!surface) return surface.error();
        ctx->m_surface = *surface;
    }

    // 4. Every physical device, described and judged; then the rule picks one.
    std::uint32_t count = 0;
    vkEnumeratePhysicalDevices(ctx->m_instance, &count, nullptr);
    std::vector<VkPhysicalDevice> physical(count);
    if (count > 0) vkEnumeratePhysicalDevices(ctx->m_instance, &count, physical.data());
    if (physical.empty()) {
        return host::Error::runtime("no Vulkan device: the loader created an instance but reported no physical "
                                    "device; it read " +
                                    driverSearchText());
    }
    std::vector<int> families(physical.size(), -1);
    for (std::uint32_t i = 0; i < physical.size(); ++i) {
        ctx->m_devices.push_back(describeDevice(physical[i], i, options, ctx->m_surface, families[i]));
    }
    auto choice = chooseDevice(ctx->m_devices, request, source);
    if (!choice) return choice.error();
    ctx->m_chosen = choice->index;
    ctx->m_reason = choice->reason;
    ctx->m_physical = physical[choice->index];
    ctx->m_queueFamily = std::uint32_t(families[choice->index]);
    vkGetPhysicalDeviceMemoryProperties(ctx->m_physical, &ctx->m_memory);

    // 5. The logical device with one queue and the optional features the device has.
    WS_TRY(ctx->createDevice(options));
    return ctx;
}

host::Status Context::createInstance(const ContextOptions& options, bool wantValidation) {
    std::uint32_t loaderVersion = VK_API_VERSION_1_0;
    if (vkEnumerateInstanceVersion(&loaderVersion) != VK_SUCCESS || loaderVersion < API_VERSION) {
        return host::Error::runtime("the Vulkan loader supports version " + versionText(loaderVersion) +
                                    ", walkscan needs 1.2 (install a newer libvulkan1)");
    }
    std::vector<std::string> extNames = options.instanceExtensions;
    std::vector<const char*> layers;
    if (wantValidation) {
        if (!hasLayer(VALIDATION_LAYER)) {
            return host::Error::runtime(std::string("validation was requested but the layer ") + VALIDATION_LAYER +
                                        " is not installed (Debian package vulkan-validationlayers)");
        }
        layers.push_back(VALIDATION_LAYER);
        extNames.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
        extNames.push_back(VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
    }
    {
        std::vector<std::string> available = instanceExtensionNames(nullptr);
        if (wantValidation) {
            auto fromLayer = instanceExtensionNames(VALIDATION_LAYER);
            available.insert(available.end(), fromLayer.begin(), fromLayer.end());
        }
        for (const std::string& e : extNames) {
            if (std::find(available.begin(), available.end(), e) == available.end())
                return host::Error::runtime("the Vulkan instance extension " + e + " is not available");
        }
    }
    std::vector<const char*> exts;
    for (const std::string& e : extNames) exts.push_back(e.c_str());

    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = options.applicationName.c_str();
    app.pEngineName = "walkscan";
    app.apiVersion = API_VERSION;

    VkDebugUtilsMessengerCreateInfoEXT messenger{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    messenger.messageSeverity =
        VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    messenger.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                            VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                            VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    messenger.pfnUserCallback = &Context::debugCallback;
    messenger.pUserData = this;
    const VkValidationFeatureEnableEXT enables[] = {VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT};
    VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT, &messenger};
    features.enabledValidationFeatureCount = 1;
    features.pEnabledValidationFeatures = enables;

    VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    ici.pNext = wantValidation ? &features : nullptr;
    ici.pApplicationInfo = &app;
    ici.enabledLayerCount = std::uint32_t(layers.size());
    ici.ppEnabledLayerNames = layers.data();
    ici.enabledExtensionCount = std::uint32_t(exts.size());
    ici.ppEnabledExtensionNames = exts.data();
    if (VkResult r = vkCreateInstance(&ici, nullptr, &m_instance); r != VK_SUCCESS) {
        m_instance = VK_NULL_HANDLE;
        std::string hint = r == VK_ERROR_INCOMPATIBLE_DRIVER ? "no usable Vulkan driver"
                                                             : std::string("cannot create a Vulkan instance");
        return host::Error::runtime(hint + ": vkCreateInstance (Vulkan 1.2, " +
                                    (options.surface ? "window surface" : "headless") + ", validation " +
                                    (wantValidation ? "on" : "off") + ") failed with " + resultName(r) +
                                    "; the loader read " + driverSearchText() +
                                    " (install mesa-vulkan-drivers for the CPU device lavapipe, or a GPU driver)");
    }
    if (wantValidation) {
        auto createMessenger = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(m_instance, "vkCreateDebugUtilsMessengerEXT"));
        m_setObjectName = reinterpret_cast<PFN_vkSetDebugUtilsObjectNameEXT>(
            vkGetInstanceProcAddr(m_instance, "vkSetDebugUtilsObjectNameEXT"));
        if (!createMessenger) return host::Error::runtime("vkCreateDebugUtilsMessengerEXT is not available");
        messenger.pNext = nullptr;
        if (VkResult r = createMessenger(m_instance, &messenger, nullptr, &m_debugMessenger); r != VK_SUCCESS)
            return vulkanError("validation messenger", "vkCreateDebugUtilsMessengerEXT", r);
    }
    return host::Ok{};
}

host::Status Context::createDevice(const ContextOptions& options) {
    // VkPhysicalDeviceFeatures is an array of VkBool32 by the spec's definition: the wanted ones the device has.
    const VkPhysicalDeviceFeatures none{};
    VkPhysicalDeviceFeatures supported{};
    vkGetPhysicalDeviceFeatures(m_physical, &supported);
    const auto* want = reinterpret_cast<const VkBool32*>(options.optionalFeatures ? options.optionalFeatures : &none);
    const auto* has = reinterpret_cast<const VkBool32*>(&supported);
    auto* on = reinterpret_cast<VkBool32*>(&m_features);
    for (std::size_t i = 0; i < sizeof(VkPhysicalDeviceFeatures) / sizeof(VkBool32); ++i)
        on[i] = (want[i] && has[i]) ? VK_TRUE : VK_FALSE;

    const float priority = 1.0f;
    VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qci.queueFamilyIndex = m_queueFamily;
    qci.queueCount = 1;
    qci.pQueuePriorities = &priority;
    std::vector<const char*> devExts;
    for (const std::string& e : options.deviceExtensions) devExts.push_back(e.c_str());
    VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    dci.pNext = options.deviceFeatures;
    dci.pEnabledFeatures = &m_features;
    dci.queueCreateInfoCount = 1;
    dci.pQueueCreateInfos = &qci;
    dci.enabledExtensionCount = std::uint32_t(devExts.size());
    dci.ppEnabledExtensionNames = devExts.data();
    if (VkResult r = vkCreateDevice(m_physical, &dci, nullptr, &m_device); r != VK_SUCCESS) {
        m_device = VK_NULL_HANDLE;
        return vulkanError("device '" + chosen().name + "'", "vkCreateDevice", r);
    }
    vkGetDeviceQueue(m_device, m_queueFamily, 0, &m_queue);
    return host::Ok{};
}

Context::~Context() {
    if (m_device) {
        vkDeviceWaitIdle(m_device);
        vkDestroyDevice(m_device, nullptr);
    }
    if (m_surface) vkDestroySurfaceKHR(m_instance, m_surface, nullptr);
    if (m_debugMessenger) {
        auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(m_instance, "vkDestroyDebugUtilsMessengerEXT"));
        if (destroy) destroy(m_instance, m_debugMessenger, nullptr);
    }
    if (m_instance) vkDestroyInstance(m_instance, nullptr);
}

VKAPI_ATTR VkBool32 VKAPI_CALL Context::debugCallback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                      VkDebugUtilsMessageTypeFlagsEXT types,
                                                      const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
    auto* self = static_cast<Context*>(user);
    // General warnings come from the loader (e.g. "env var VK_INSTANCE_LAYERS defined and adding layers"), not from
    // validation; they say nothing about our use of the API.
    const bool isGeneralOnly =
        !(types & (VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT));
    if (isGeneralOnly && !(severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT)) return VK_FALSE;
    const MessageSeverity sev =
        (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) ? MessageSeverity::Error : MessageSeverity::Warning;
    const char* source = isGeneralOnly ? "vulkan loader" : "validation";
    std::string text = std::string(source) + (sev == MessageSeverity::Error ? " error: " : " warning: ") +
                       (data && data->pMessage ? data->pMessage : "(no message)");
    self->m_messageCount.fetch_add(1);
    {
        std::lock_guard lock(self->m_messageMutex);
        if (self->m_messages.size() < MAX_KEPT_MESSAGES) self->m_messages.push_back(text);
    }
    if (self->m_onMessage) self->m_onMessage(sev, text);
    return VK_FALSE;
}

std::vector<std::string> Context::validationMessages() const {
    std::lock_guard lock(m_messageMutex);
    return m_messages;
}

void Context::resetValidationMessages() {
    std::lock_guard lock(m_messageMutex);
    m_messages.clear();
    m_messageCount.store(0);
}

host::Result<std::uint32_t> Context::findMemoryType(std::uint32_t typeBits, VkMemoryPropertyFlags required,
                                                    VkMemoryPropertyFlags preferred) const {
    int fallback = -1;
    for (std::uint32_t i = 0; i < m_memory.memoryTypeCount; ++i) {
        if (!(typeBits & (1u << i))) continue;
        const VkMemoryPropertyFlags f = m_memory.memoryTypes[i].propertyFlags;
        if ((f & required) != required) continue;
        if ((f & preferred) == preferred) return i;
        if (fallback < 0) fallback = int(i);
    }
    if (fallback >= 0) return std::uint32_t(fallback);
    return host::Error::runtime("device '" + chosen().name + "' has no memory type with property flags " +
                                std::to_string(required) + " among the allowed types (mask " +
                                std::to_string(typeBits) + ")");
}

VkResult Context::submit(const VkSubmitInfo& info, VkFence fence) const {
    std::lock_guard lock(m_queueMutex);
    return vkQueueSubmit(m_queue, 1, &info, fence);
}

VkResult Context::present(const VkPresentInfoKHR& info) const {
    std::lock_guard lock(m_queueMutex);
    return vkQueuePresentKHR(m_queue, &info);
}

VkResult Context::waitIdle() const {
    std::lock_guard lock(m_queueMutex);
    return vkQueueWaitIdle(m_queue);
}

VkMemoryPropertyFlags Context::memoryTypeFlags(std::uint32_t index) const {
    return index < m_memory.memoryTypeCount ? m_memory.memoryTypes[index].propertyFlags : 0;
}

void Context::setObjectName(VkObjectType type, std::uint64_t handle, const std::string& name) const {
    if (!m_setObjectName || name.empty()) return;
    VkDebugUtilsObjectNameInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_OBJECT_NAME_INFO_EXT};
    info.objectType = type;
    info.objectHandle = handle;
    info.pObjectName = name.c_str();
    m_setObjectName(m_device, &info);
}

} // namespace gpu
