#include "gpu/resources.h"

#include "shaders/embedded.h"

#include <cmath>
#include <cstdio>

namespace gpu {

namespace {

std::string mib(VkDeviceSize bytes) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.1f MiB", double(bytes) / (1024.0 * 1024.0));
    return buf;
}

} // namespace

host::Result<Fence> createFence(const Context& ctx, bool signalled) {
    VkFenceCreateInfo info{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    if (signalled) info.flags = VK_FENCE_CREATE_SIGNALED_BIT;
    VkFence f = VK_NULL_HANDLE;
    if (VkResult r = vkCreateFence(ctx.device(), &info, nullptr, &f); r != VK_SUCCESS)
        return vulkanError("fence", "vkCreateFence", r);
    return Fence(ctx, f);
}

host::Result<Semaphore> createSemaphore(const Context& ctx) {
    VkSemaphoreCreateInfo info{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
    VkSemaphore sem = VK_NULL_HANDLE;
    if (VkResult r = vkCreateSemaphore(ctx.device(), &info, nullptr, &sem); r != VK_SUCCESS)
        return vulkanError("semaphore", "vkCreateSemaphore", r);
    return Semaphore(ctx, sem);
}

host::Result<ShaderModule> createShaderModule(const Context& ctx, std::span<const std::uint32_t> spirv,
                                              std::string_view name) {
    const std::string what = "shader '" + std::string(name) + "'";
    if (spirv.empty()) return host::Error::runtime(what + ": not embedded in the build");
    VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    info.codeSize = spirv.size_bytes();
    info.pCode = spirv.data();
    VkShaderModule module = VK_NULL_HANDLE;
    if (VkResult r = vkCreateShaderModule(ctx.device(), &info, nullptr, &module); r != VK_SUCCESS)
        return vulkanError(what, "vkCreateShaderModule", r);
    return ShaderModule(ctx, module);
}

host::Result<QueryPool> createTimestampPool(const Context& ctx, std::uint32_t count) {
    VkQueryPoolCreateInfo info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    info.queryType = VK_QUERY_TYPE_TIMESTAMP;
    info.queryCount = count;
    VkQueryPool p = VK_NULL_HANDLE;
    if (VkResult r = vkCreateQueryPool(ctx.device(), &info, nullptr, &p); r != VK_SUCCESS)
        return vulkanError("timestamp query pool of " + std::to_string(count), "vkCreateQueryPool", r);
    return QueryPool(ctx, p);
}

host::Result<CommandPool> createCommandPool(const Context& ctx) {
    VkCommandPoolCreateInfo info{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    info.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    info.queueFamilyIndex = ctx.queueFamily();
    VkCommandPool p = VK_NULL_HANDLE;
    if (VkResult r = vkCreateCommandPool(ctx.device(), &info, nullptr, &p); r != VK_SUCCESS)
        return vulkanError("command pool", "vkCreateCommandPool", r);
    return CommandPool(ctx, p);
}

host::Result<DescriptorPool> createDescriptorPool(const Context& ctx, std::uint32_t sets,
                                                  std::uint32_t storageBuffers) {
    VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, std::max(storageBuffers, 1u)};
    VkDescriptorPoolCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    info.maxSets = std::max(sets, 1u);
    info.poolSizeCount = 1;
    info.pPoolSizes = &size;
    VkDescriptorPool p = VK_NULL_HANDLE;
    if (VkResult r = vkCreateDescriptorPool(ctx.device(), &info, nullptr, &p); r != VK_SUCCESS)
        return vulkanError("descriptor pool for " + std::to_string(sets) + " sets", "vkCreateDescriptorPool", r);
    return DescriptorPool(ctx, p);
}

// ---- CommandBuffer ----

host::Result<CommandBuffer> CommandBuffer::allocate(const Context& ctx, const CommandPool& pool) {
    VkCommandBufferAllocateInfo info{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    info.commandPool = pool.get();
    info.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    info.commandBufferCount = 1;
    CommandBuffer cb;
    if (VkResult r = vkAllocateCommandBuffers(ctx.device(), &info, &cb.m_cmd); r != VK_SUCCESS)
        return vulkanError("command buffer", "vkAllocateCommandBuffers", r);
    cb.m_ctx = &ctx;
    cb.m_pool = pool.get();
    return cb;
}

CommandBuffer::CommandBuffer(CommandBuffer&& o) noexcept
    : m_ctx(std::exchange(o.m_ctx, nullptr)), m_pool(std::exchange(o.m_pool, VK_NULL_HANDLE)),
      m_cmd(std::exchange(o.m_cmd, VK_NULL_HANDLE)) {}

CommandBuffer& CommandBuffer::operator=(CommandBuffer&& o) noexcept {
    if (this != &o) {
        release();
        m_ctx = std::exchange(o.m_ctx, nullptr);
        m_pool = std::exchange(o.m_pool, VK_NULL_HANDLE);
        m_cmd = std::exchange(o.m_cmd, VK_NULL_HANDLE);
    }
    return *this;
}

CommandBuffer::~CommandBuffer() {
    release();
}

void CommandBuffer::release() {
    if (m_cmd) vkFreeCommandBuffers(m_ctx->device(), m_pool, 1, &m_cmd);
    m_cmd = VK_NULL_HANDLE;
}

// ---- Buffer ----

host::Result<Buffer> Buffer::create(const Context& ctx, VkDeviceSize bytes, MemoryUse use, std::string label,
                                    VkBufferUsageFlags usage) {
    const DeviceLimits& lim = ctx.limits();
    const std::string what = "buffer '" + label + "' of " + std::to_string(bytes) + " bytes";
    if (bytes == 0) return host::Error::badInput(what + ": a buffer needs at least one byte");
    if (lim.maxMemoryAllocationSize && bytes > lim.maxMemoryAllocationSize) {
        return host::Error::badInput(what + " (" + mib(bytes) + ") exceeds the device's maxMemoryAllocationSize of " +
                                     mib(lim.maxMemoryAllocationSize) + "; split the data");
    }

    Buffer b;
    b.m_ctx = &ctx;
    b.m_size = bytes;
    b.m_use = use;
    b.m_label = std::move(label);

    VkBufferCreateInfo bi{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bi.size = bytes;
    bi.usage = usage;
    bi.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    if (VkResult r = vkCreateBuffer(ctx.device(), &bi, nullptr, &b.m_buffer); r != VK_SUCCESS) {
        b.m_buffer = VK_NULL_HANDLE;
        return vulkanError(what, "vkCreateBuffer", r);
    }
    ctx.setObjectName(VK_OBJECT_TYPE_BUFFER, std::uint64_t(b.m_buffer), b.m_label);

    VkMemoryRequirements req{};
    vkGetBufferMemoryRequirements(ctx.device(), b.m_buffer, &req);
    VkMemoryPropertyFlags required = 0, preferred = 0;
    switch (use) {
    case MemoryUse::DeviceLocal:
        preferred = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
        break;
    case MemoryUse::Upload:
        required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
        preferred = VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
        break;
    case MemoryUse::Readback:
        required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
        preferred = VK_MEMORY_PROPERTY_HOST_CACHED_BIT;
        break;
    }
    auto type = ctx.findMemoryType(req.memoryTypeBits, required, preferred);
    if (!type) return type.error().withContext(what);
    b.m_isCoherent = (ctx.memoryTypeFlags(*type) & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT) != 0;

    VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    ai.allocationSize = req.size;
    ai.memoryTypeIndex = *type;
    if (VkResult r = vkAllocateMemory(ctx.device(), &ai, nullptr, &b.m_memory); r != VK_SUCCESS) {
        b.m_memory = VK_NULL_HANDLE;
        std::string why = "cannot allocate " + what + " (" + mib(bytes) + "; the largest device-local heap has " +
                          mib(lim.deviceLocalHeapBytes) + ")";
        return vulkanError(why, "vkAllocateMemory", r);
    }
    if (VkResult r = vkBindBufferMemory(ctx.device(), b.m_buffer, b.m_memory, 0); r != VK_SUCCESS)
        return vulkanError(what, "vkBindBufferMemory", r);
    if (use != MemoryUse::DeviceLocal) {
        if (VkResult r = vkMapMemory(ctx.device(), b.m_memory, 0, VK_WHOLE_SIZE, 0, &b.m_mapped); r != VK_SUCCESS) {
            b.m_mapped = nullptr;
            return vulkanError(what, "vkMapMemory", r);
        }
    }
    return b;
}

Buffer::Buffer(Buffer&& o) noexcept
    : m_ctx(std::exchange(o.m_ctx, nullptr)), m_buffer(std::exchange(o.m_buffer, VK_NULL_HANDLE)),
      m_memory(std::exchange(o.m_memory, VK_NULL_HANDLE)), m_size(std::exchange(o.m_size, 0)), m_use(o.m_use),
      m_mapped(std::exchange(o.m_mapped, nullptr)), m_isCoherent(o.m_isCoherent), m_label(std::move(o.m_label)) {}

Buffer& Buffer::operator=(Buffer&& o) noexcept {
    if (this != &o) {
        destroy();
        m_ctx = std::exchange(o.m_ctx, nullptr);
        m_buffer = std::exchange(o.m_buffer, VK_NULL_HANDLE);
        m_memory = std::exchange(o.m_memory, VK_NULL_HANDLE);
        m_size = std::exchange(o.m_size, 0);
        m_use = o.m_use;
        m_mapped = std::exchange(o.m_mapped, nullptr);
        m_isCoherent = o.m_isCoherent;
        m_label = std::move(o.m_label);
    }
    return *this;
}

Buffer::~Buffer() {
    destroy();
}

void Buffer::destroy() {
    if (!m_ctx) return;
    if (m_mapped) vkUnmapMemory(m_ctx->device(), m_memory);
    if (m_buffer) vkDestroyBuffer(m_ctx->device(), m_buffer, nullptr);
    if (m_memory) vkFreeMemory(m_ctx->device(), m_memory, nullptr);
    m_mapped = nullptr;
    m_buffer = VK_NULL_HANDLE;
    m_memory = VK_NULL_HANDLE;
}

void Buffer::flush() const {
    if (!m_mapped || m_isCoherent) return;
    VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, m_memory, 0, VK_WHOLE_SIZE};
    vkFlushMappedMemoryRanges(m_ctx->device(), 1, &range);
}

void Buffer::invalidate() const {
    if (!m_mapped || m_isCoherent) return;
    VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, m_memory, 0, VK_WHOLE_SIZE};
    vkInvalidateMappedMemoryRanges(m_ctx->device(), 1, &range);
}

// ---- Image ----

host::Result<Image> Image::create(const Context& ctx, std::uint32_t width, std::uint32_t height, VkFormat format,
                                  VkImageUsageFlags usage, VkImageAspectFlags aspect, std::string_view label) {
    const std::string what =
        "image '" + std::string(label) + "' of " + std::to_string(width) + "x" + std::to_string(height);
    Image img;
    img.m_ctx = &ctx;
    VkImageCreateInfo ici{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    ici.imageType = VK_IMAGE_TYPE_2D;
    ici.format = format;
    ici.extent = {width, height, 1};
    ici.mipLevels = 1;
    ici.arrayLayers = 1;
    ici.samples = VK_SAMPLE_COUNT_1_BIT;
    ici.tiling = VK_IMAGE_TILING_OPTIMAL;
    ici.usage = usage;
    ici.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    if (VkResult r = vkCreateImage(ctx.device(), &ici, nullptr, &img.m_image); r != VK_SUCCESS) {
        img.m_image = VK_NULL_HANDLE;
        return vulkanError(what, "vkCreateImage", r);
    }
    VkMemoryRequirements req{};
    vkGetImageMemoryRequirements(ctx.device(), img.m_image, &req);
    auto type = ctx.findMemoryType(req.memoryTypeBits, 0, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    if (!type) return type.error().withContext(what);
    VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    ai.allocationSize = req.size;
    ai.memoryTypeIndex = *type;
    if (VkResult r = vkAllocateMemory(ctx.device(), &ai, nullptr, &img.m_memory); r != VK_SUCCESS) {
        img.m_memory = VK_NULL_HANDLE;
        return vulkanError(what + " (" + mib(req.size) + ")", "vkAllocateMemory", r);
    }
    if (VkResult r = vkBindImageMemory(ctx.device(), img.m_image, img.m_memory, 0); r != VK_SUCCESS)
        return vulkanError(what, "vkBindImageMemory", r);
    VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vci.image = img.m_image;
    vci.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vci.format = format;
    vci.subresourceRange = {aspect, 0, 1, 0, 1};
    VkImageView view = VK_NULL_HANDLE;
    if (VkResult r = vkCreateImageView(ctx.device(), &vci, nullptr, &view); r != VK_SUCCESS)
        return vulkanError(what, "vkCreateImageView", r);
    img.m_view = ImageView(ctx, view);
    ctx.setObjectName(VK_OBJECT_TYPE_IMAGE, std::uint64_t(img.m_image), std::string(label));
    return img;
}

Image::Image(Image&& o) noexcept
    : m_ctx(std::exchange(o.m_ctx, nullptr)), m_image(std::exchange(o.m_image, VK_NULL_HANDLE)),
      m_memory(std::exchange(o.m_memory, VK_NULL_HANDLE)), m_view(std::move(o.m_view)) {}

Image& Image::operator=(Image&& o) noexcept {
    if (this != &o) {
        reset();
        m_ctx = std::exchange(o.m_ctx, nullptr);
        m_image = std::exchange(o.m_image, VK_NULL_HANDLE);
        m_memory = std::exchange(o.m_memory, VK_NULL_HANDLE);
        m_view = std::move(o.m_view);
    }
    return *this;
}

Image::~Image() {
    reset();
}

void Image::reset() {
    m_view.reset();
    if (!m_ctx) return;
    if (m_image) vkDestroyImage(m_ctx->device(), m_image, nullptr);
    if (m_memory) vkFreeMemory(m_ctx->device(), m_memory, nullptr);
    m_image = VK_NULL_HANDLE;
    m_memory = VK_NULL_HANDLE;
}

// ---- ComputePipeline ----

host::Result<ComputePipeline> ComputePipeline::create(const Context& ctx, const ComputePipelineDesc& desc) {
    const std::string what = "kernel '" + std::string(desc.shader) + "'";
    const DeviceLimits& lim = ctx.limits();
    std::span<const std::uint32_t> spirv = shaders::findSpirv(desc.shader);
    if (spirv.empty()) return host::Error::runtime(what + ": no such embedded shader (shaders/*.comp)");
    if (desc.pushConstantBytes % 4 != 0 || desc.pushConstantBytes > lim.maxPushConstantsSize) {
        return host::Error::runtime(what + ": " + std::to_string(desc.pushConstantBytes) +
                                    " push-constant bytes; must be a multiple of 4 and at most " +
                                    std::to_string(lim.maxPushConstantsSize));
    }
    if (desc.storageBuffers > lim.maxStorageBuffersPerStage) {
        return host::Error::runtime(what + ": " + std::to_string(desc.storageBuffers) +
                                    " storage buffers exceed the device's maxPerStageDescriptorStorageBuffers of " +
                                    std::to_string(lim.maxStorageBuffersPerStage));
    }

    ComputePipeline p;
    p.m_name = std::string(desc.shader);
    p.m_storageBuffers = desc.storageBuffers;
    p.m_pushBytes = desc.pushConstantBytes;
    VkDevice dev = ctx.device();

    std::vector<VkDescriptorSetLayoutBinding> bindings(desc.storageBuffers);
    for (std::uint32_t i = 0; i < desc.storageBuffers; ++i) {
        bindings[i] = {i, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    }
    VkDescriptorSetLayoutCreateInfo dsl{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    dsl.bindingCount = desc.storageBuffers;
    dsl.pBindings = bindings.data();
    VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
    if (VkResult r = vkCreateDescriptorSetLayout(dev, &dsl, nullptr, &setLayout); r != VK_SUCCESS)
        return vulkanError(what, "vkCreateDescriptorSetLayout", r);
    p.m_setLayout = DescriptorSetLayout(ctx, setLayout);

    VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, desc.pushConstantBytes};
    VkPipelineLayoutCreateInfo pli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    pli.setLayoutCount = 1;
    pli.pSetLayouts = &setLayout;
    pli.pushConstantRangeCount = desc.pushConstantBytes ? 1 : 0;
    pli.pPushConstantRanges = &push;
    VkPipelineLayout layout = VK_NULL_HANDLE;
    if (VkResult r = vkCreatePipelineLayout(dev, &pli, nullptr, &layout); r != VK_SUCCESS)
        return vulkanError(what, "vkCreatePipelineLayout", r);
    p.m_layout = PipelineLayout(ctx, layout);

    auto moduleOwner = createShaderModule(ctx, spirv, desc.shader);
    if (!moduleOwner) return moduleOwner.error();
    VkShaderModule module = moduleOwner->get();

    std::vector<VkSpecializationMapEntry> entries;
    for (std::uint32_t i = 0; i < desc.specialization.size(); ++i) {
        entries.push_back({i, i * std::uint32_t(sizeof(std::uint32_t)), sizeof(std::uint32_t)});
    }
    VkSpecializationInfo spec{std::uint32_t(entries.size()), entries.data(),
                              desc.specialization.size() * sizeof(std::uint32_t), desc.specialization.data()};
    VkComputePipelineCreateInfo cpi{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    cpi.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    cpi.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    cpi.stage.module = module;
    cpi.stage.pName = "main";
    cpi.stage.pSpecializationInfo = entries.empty() ? nullptr : &spec;
    cpi.layout = layout;
    VkPipeline pipeline = VK_NULL_HANDLE;
    if (VkResult r = vkCreateComputePipelines(dev, VK_NULL_HANDLE, 1, &cpi, nullptr, &pipeline); r != VK_SUCCESS)
        return vulkanError(what, "vkCreateComputePipelines", r);
    p.m_pipeline = Pipeline(ctx, pipeline);
    ctx.setObjectName(VK_OBJECT_TYPE_PIPELINE, std::uint64_t(pipeline), p.m_name);
    return p;
}

} // namespace gpu
