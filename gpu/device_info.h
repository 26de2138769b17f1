#pragma once
// What walkscan knows about a Vulkan device: identity, the limits the kernels respect, and whether it can be used.
// Plain data with no Vulkan types, so reports (the CLI's `info`, the demo summary) need not include Vulkan.

#include <array>
#include <cstdint>
#include <string>

namespace gpu {

/// Device kinds in the order automatic selection prefers them.
enum class DeviceType { Discrete, Integrated, Virtual, Cpu, Other };

/// "discrete", "integrated", "virtual", "cpu" or "other".
const char* deviceTypeName(DeviceType type);

/// The limits kernels must respect. Queried from the device, never assumed.
struct DeviceLimits {
    std::uint64_t maxStorageBufferRange = 0; ///< bytes one storage-buffer binding may span (128 MiB on lavapipe)
    std::array<std::uint32_t, 3> maxWorkGroupCount{};  ///< workgroups per dispatch, per dimension (65535 on lavapipe)
    std::array<std::uint32_t, 3> maxWorkGroupSize{};   ///< invocations per workgroup, per dimension
    std::uint32_t maxWorkGroupInvocations = 0;         ///< invocations per workgroup in total
    std::uint32_t subgroupSize = 0;                    ///< lanes per subgroup (8 on lavapipe)
    std::uint32_t maxPushConstantsSize = 0;            ///< bytes
    std::uint32_t maxStorageBuffersPerStage = 0;       ///< storage-buffer bindings a compute shader may use
    std::uint64_t minStorageBufferOffsetAlignment = 0; ///< bytes; binding offsets must be multiples of it
    std::uint64_t maxMemoryAllocationSize = 0;         ///< bytes one allocation may have
    std::uint64_t deviceLocalHeapBytes = 0;            ///< size of the largest device-local memory heap
    float timestampPeriod = 0;                         ///< nanoseconds per timestamp tick
    std::uint32_t timestampValidBits = 0;              ///< of the compute queue; 0 means no timestamps
};

struct DeviceInfo {
    std::uint32_t index = 0; ///< position in vkEnumeratePhysicalDevices
    std::string name;
    DeviceType type = DeviceType::Other;
    std::string apiVersion;    ///< "1.3.230"
    std::string driverName;    ///< VkPhysicalDeviceDriverProperties::driverName, e.g. "llvmpipe"
    std::string driverInfo;    ///< e.g. "Mesa 22.3.6 (LLVM 15.0.6)"
    std::string driverVersion; ///< the raw driverVersion decoded as major.minor.patch
    std::uint32_t vendorId = 0;
    std::uint32_t deviceId = 0;
    DeviceLimits limits;
    bool isSuitable = false;      ///< Vulkan 1.2+, a compute queue (graphics, present as asked), the extensions
    std::string unsuitableReason; ///< why not, when !isSuitable
};

} // namespace gpu
