#pragma once
// Move-only RAII owners of the Vulkan objects walkscan creates, for the compute core and the viewer's renderer alike.
// Each holds a pointer to its Context (which must outlive it), destroys its handle in the destructor, and moves with
// std::exchange so a moved-from owner is empty. Creation returns host::Result: failures (out of memory, a missing
// kernel) are values with readable reasons.

#include "gpu/context.h"

#include <vulkan/vulkan_core.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gpu {

/// An owner of one device-level handle destroyed by `Destroy(device, handle, nullptr)`.
template <class Handle, void (*Destroy)(VkDevice, Handle, const VkAllocationCallbacks*)> class DeviceHandle {
  public:
    DeviceHandle() = default;
    DeviceHandle(const Context& ctx, Handle h) : m_ctx(&ctx), m_handle(h) {}
    DeviceHandle(const DeviceHandle&) = delete;
    DeviceHandle& operator=(const DeviceHandle&) = delete;
    DeviceHandle(DeviceHandle&& o) noexcept
        : m_ctx(std::exchange(o.m_ctx, nullptr)), m_handle(std::exchange(o.m_handle, VK_NULL_HANDLE)) {}
    DeviceHandle& operator=(DeviceHandle&& o) noexcept {
        if (this != &o) {
            reset();
            m_ctx = std::exchange(o.m_ctx, nullptr);
            m_handle = std::exchange(o.m_handle, VK_NULL_HANDLE);
        }
        return *this;
    }
    ~DeviceHandle() { reset(); }

    Handle get() const { return m_handle; }
    explicit operator bool() const { return m_handle != VK_NULL_HANDLE; }
    void reset() {
        if (m_handle != VK_NULL_HANDLE) Destroy(m_ctx->device(), m_handle, nullptr);
        m_handle = VK_NULL_HANDLE;
    }

  private:
    const Context* m_ctx = nullptr;
    Handle m_handle = VK_NULL_HANDLE;
};

using Fence = DeviceHandle<VkFence, vkDestroyFence>;
using QueryPool = DeviceHandle<VkQueryPool, vkDestroyQueryPool>;
using CommandPool = DeviceHandle<VkCommandPool, vkDestroyCommandPool>;
/// Sets allocated from a pool are freed with it; they are plain VkDescriptorSet handles.
using DescriptorPool = DeviceHandle<VkDescriptorPool, vkDestroyDescriptorPool>;
using DescriptorSetLayout = DeviceHandle<VkDescriptorSetLayout, vkDestroyDescriptorSetLayout>;
using PipelineLayout = DeviceHandle<VkPipelineLayout, vkDestroyPipelineLayout>;
using Pipeline = DeviceHandle<VkPipeline, vkDestroyPipeline>;
using ShaderModule = DeviceHandle<VkShaderModule, vkDestroyShaderModule>;
using Semaphore = DeviceHandle<VkSemaphore, vkDestroySemaphore>;
using RenderPass = DeviceHandle<VkRenderPass, vkDestroyRenderPass>;
using Framebuffer = DeviceHandle<VkFramebuffer, vkDestroyFramebuffer>;
using ImageView = DeviceHandle<VkImageView, vkDestroyImageView>;

/// A fence, created signalled when `signalled` (a frame loop's first wait then returns at once).
host::Result<Fence> createFence(const Context& ctx, bool signalled = false);
host::Result<Semaphore> createSemaphore(const Context& ctx);
/// A shader module of SPIR-V words; `name` names it in errors. An empty span is an error (a shader not embedded).
host::Result<ShaderModule> createShaderModule(const Context& ctx, std::span<const std::uint32_t> spirv,
                                              std::string_view name);
/// A timestamp query pool with `count` queries.
host::Result<QueryPool> createTimestampPool(const Context& ctx, std::uint32_t count);
/// A pool for the context's compute queue family whose buffers can be reset one by one.
host::Result<CommandPool> createCommandPool(const Context& ctx);
/// A pool for `sets` sets holding `storageBuffers` storage-buffer descriptors in all.
host::Result<DescriptorPool> createDescriptorPool(const Context& ctx, std::uint32_t sets, std::uint32_t storageBuffers);

/// A primary command buffer, freed back to its pool (which must outlive it).
class CommandBuffer {
  public:
    CommandBuffer() = default;
    static host::Result<CommandBuffer> allocate(const Context& ctx, const CommandPool& pool);
    CommandBuffer(const CommandBuffer&) = delete;
    CommandBuffer& operator=(const CommandBuffer&) = delete;
    CommandBuffer(CommandBuffer&& o) noexcept;
    CommandBuffer& operator=(CommandBuffer&& o) noexcept;
    ~CommandBuffer();
    VkCommandBuffer get() const { return m_cmd; }

  private:
    void release();
    const Context* m_ctx = nullptr;
    VkCommandPool m_pool = VK_NULL_HANDLE;
    VkCommandBuffer m_cmd = VK_NULL_HANDLE;
};

/// Where a buffer's memory lives and who touches it.
enum class MemoryUse {
    DeviceLocal, ///< fastest for kernels; filled and read through Sequence::upload/download
    Upload,      ///< host-visible, written by the host (staging), read by the device
    Readback,    ///< host-visible and cached, written by the device, read by the host
};

/// What a kernel's buffer is used for: storage, and transfers both ways (Sequence::upload/download).
constexpr VkBufferUsageFlags STORAGE_BUFFER_USAGE =
    VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;

/// A buffer and its own memory allocation.
class Buffer {
  public:
    Buffer() = default;
    /// `bytes` > 0 and at most the device's maxMemoryAllocationSize; `label` names it in errors and in validation
    /// messages; `usage` is a kernel's by default (a renderer passes vertex or transfer-destination usage). Errors:
    /// size out of range (badInput), out of device or host memory (runtime), with the sizes.
    static host::Result<Buffer> create(const Context& ctx, VkDeviceSize bytes, MemoryUse use, std::string label,
                                       VkBufferUsageFlags usage = STORAGE_BUFFER_USAGE);
    Buffer(const Buffer&) = delete;
    Buffer& operator=(const Buffer&) = delete;
    Buffer(Buffer&& o) noexcept;
    Buffer& operator=(Buffer&& o) noexcept;
    ~Buffer();

    VkBuffer handle() const { return m_buffer; }
    VkDeviceSize size() const { return m_size; }
    MemoryUse use() const { return m_use; }
    const std::string& label() const { return m_label; }
    /// Host pointer for Upload and Readback buffers, null for DeviceLocal ones.
    std::byte* mapped() const { return static_cast<std::byte*>(m_mapped); }
    /// Makes host writes visible to the device (no-op on coherent memory).
    void flush() const;
    /// Makes device writes visible to the host (no-op on coherent memory).
    void invalidate() const;

  private:
    void destroy();
    const Context* m_ctx = nullptr;
    VkBuffer m_buffer = VK_NULL_HANDLE;
    VkDeviceMemory m_memory = VK_NULL_HANDLE;
    VkDeviceSize m_size = 0;
    MemoryUse m_use = MemoryUse::DeviceLocal;
    void* m_mapped = nullptr;
    bool m_isCoherent = true;
    std::string m_label;
};

/// A device-local 2D image with one view of it (a renderer's depth buffer or offscreen colour target).
class Image {
  public:
    Image() = default;
    /// Errors: out of device memory or an unsupported format/usage (runtime), naming `label` and the size.
    static host::Result<Image> create(const Context& ctx, std::uint32_t width, std::uint32_t height, VkFormat format,
                                      VkImageUsageFlags usage, VkImageAspectFlags aspect, std::string_view label);
    Image(const Image&) = delete;
    Image& operator=(const Image&) = delete;
    Image(Image&& o) noexcept;
    Image& operator=(Image&& o) noexcept;
    ~Image();
    void reset();

    VkImage handle() const { return m_image; }
    VkImageView view() const { return m_view.get(); }

  private:
    const Context* m_ctx = nullptr;
    VkImage m_image = VK_NULL_HANDLE;
    VkDeviceMemory m_memory = VK_NULL_HANDLE;
    ImageView m_view;
};

/// A byte range of a buffer bound to one storage-buffer binding. `size` = VK_WHOLE_SIZE means "to the end".
struct BufferRange {
    const Buffer* buffer = nullptr;
    VkDeviceSize offset = 0;
    VkDeviceSize size = VK_WHOLE_SIZE;

    BufferRange() = default;
    BufferRange(const Buffer& b, VkDeviceSize off = 0, VkDeviceSize sz = VK_WHOLE_SIZE)
        : buffer(&b), offset(off), size(sz) {}
    VkDeviceSize bytes() const { return size == VK_WHOLE_SIZE ? buffer->size() - offset : size; }
};

/// What a compute pipeline looks like from the host: the pattern every kernel follows.
///   layout(set = 0, binding = 0 .. storageBuffers-1) buffer ... ;   // storage buffers only
///   layout(push_constant) uniform Push { <struct of pushConstantBytes> };
///   layout(local_size_x_id = 0, ...) in;                          // specialization constants 0..n-1, uint
struct ComputePipelineDesc {
    std::string_view shader;                   ///< embedded kernel name: the .comp file's base name
    std::uint32_t storageBuffers = 0;          ///< bindings 0 .. storageBuffers-1 in set 0
    std::uint32_t pushConstantBytes = 0;       ///< multiple of 4, at most the device's maxPushConstantsSize
    std::vector<std::uint32_t> specialization; ///< values of constant_id 0, 1, ...
};

/// A compute pipeline with its descriptor-set layout and pipeline layout.
class ComputePipeline {
  public:
    ComputePipeline() = default;
    /// Errors: unknown kernel name, limits exceeded, or the driver rejecting the SPIR-V; all name the kernel.
    static host::Result<ComputePipeline> create(const Context& ctx, const ComputePipelineDesc& desc);

    VkPipeline pipeline() const { return m_pipeline.get(); }
    VkPipelineLayout layout() const { return m_layout.get(); }
    VkDescriptorSetLayout setLayout() const { return m_setLayout.get(); }
    std::uint32_t storageBuffers() const { return m_storageBuffers; }
    std::uint32_t pushConstantBytes() const { return m_pushBytes; }
    const std::string& name() const { return m_name; }

  private:
    DescriptorSetLayout m_setLayout;
    PipelineLayout m_layout;
    Pipeline m_pipeline;
    std::uint32_t m_storageBuffers = 0;
    std::uint32_t m_pushBytes = 0;
    std::string m_name;
};

} // namespace gpu
