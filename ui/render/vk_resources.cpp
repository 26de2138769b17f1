#include "ui/render/vk_resources.h"

namespace ui {

host::Result<Buffer> Buffer::create(const VulkanDevice& dev, VkDeviceSize size, VkBufferUsageFlags usage) {
    Buffer b;
    b.m_dev = &dev;
    b.m_size = size;
    VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bci.size = size;
    bci.usage = usage;
    bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    VkResult r = vkCreateBuffer(dev.device(), &bci, nullptr, &b.m_buffer);
    if (r != VK_SUCCESS) return vkError("vkCreateBuffer", r);
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(dev.device(), b.m_buffer, &req);
    uint32_t type = dev.findMemoryType(req.memoryTypeBits,
                                       VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
    if (type == UINT32_MAX) return host::Error::runtime("no host-visible coherent memory type for a vertex buffer");
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = type;
    r = vkAllocateMemory(dev.device(), &mai, nullptr, &b.m_memory);
    if (r != VK_SUCCESS)
        return vkError(("vkAllocateMemory (" + std::to_string(req.size >> 20) + " MiB buffer)").c_str(), r);
    vkBindBufferMemory(dev.device(), b.m_buffer, b.m_memory, 0);
    r = vkMapMemory(dev.device(), b.m_memory, 0, VK_WHOLE_SIZE, 0, &b.m_mapped);
    if (r != VK_SUCCESS) return vkError("vkMapMemory", r);
    return b;
}

Buffer& Buffer::operator=(Buffer&& o) noexcept {
    if (this != &o) {
        reset();
        m_dev = std::exchange(o.m_dev, nullptr);
        m_buffer = std::exchange(o.m_buffer, VK_NULL_HANDLE);
        m_memory = std::exchange(o.m_memory, VK_NULL_HANDLE);
        m_size = std::exchange(o.m_size, 0);
        m_mapped = std::exchange(o.m_mapped, nullptr);
    }
    return *this;
}

void Buffer::reset() {
    if (!m_dev) return;
    if (m_buffer) vkDestroyBuffer(m_dev->device(), m_buffer, nullptr);
    if (m_memory) vkFreeMemory(m_dev->device(), m_memory, nullptr); // unmaps implicitly
    m_buffer = VK_NULL_HANDLE;
    m_memory = VK_NULL_HANDLE;
    m_mapped = nullptr;
    m_size = 0;
}

host::Result<Image> Image::create(const VulkanDevice& dev, uint32_t width, uint32_t height, VkFormat format,
                                  VkImageUsageFlags usage, VkImageAspectFlags aspect) {
    Image img;
    img.m_dev = &dev;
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
    VkResult r = vkCreateImage(dev.device(), &ici, nullptr, &img.m_image);
    if (r != VK_SUCCESS) return vkError("vkCreateImage", r);
    VkMemoryRequirements req;
    vkGetImageMemoryRequirements(dev.device(), img.m_image, &req);
    uint32_t type = dev.findMemoryType(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    if (type == UINT32_MAX) type = dev.findMemoryType(req.memoryTypeBits, 0);
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = type;
    r = vkAllocateMemory(dev.device(), &mai, nullptr, &img.m_memory);
    if (r != VK_SUCCESS) return vkError("vkAllocateMemory (image)", r);
    vkBindImageMemory(dev.device(), img.m_image, img.m_memory, 0);
    VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vci.image = img.m_image;
    vci.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vci.format = format;
    vci.subresourceRange = {aspect, 0, 1, 0, 1};
    r = vkCreateImageView(dev.device(), &vci, nullptr, &img.m_view);
    if (r != VK_SUCCESS) return vkError("vkCreateImageView", r);
    return img;
}

Image& Image::operator=(Image&& o) noexcept {
    if (this != &o) {
        reset();
        m_dev = std::exchange(o.m_dev, nullptr);
        m_image = std::exchange(o.m_image, VK_NULL_HANDLE);
        m_memory = std::exchange(o.m_memory, VK_NULL_HANDLE);
        m_view = std::exchange(o.m_view, VK_NULL_HANDLE);
    }
    return *this;
}

void Image::reset() {
    if (!m_dev) return;
    if (m_view) vkDestroyImageView(m_dev->device(), m_view, nullptr);
    if (m_image) vkDestroyImage(m_dev->device(), m_image, nullptr);
    if (m_memory) vkFreeMemory(m_dev->device(), m_memory, nullptr);
    m_view = VK_NULL_HANDLE;
    m_image = VK_NULL_HANDLE;
    m_memory = VK_NULL_HANDLE;
}

host::Result<ShaderModule> createShaderModule(const VulkanDevice& dev, std::span<const uint32_t> spirv,
                                              const char* name) {
    if (spirv.empty()) return host::Error::runtime(std::string("shader ") + name + " was not embedded in the build");
    VkShaderModuleCreateInfo ci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    ci.codeSize = spirv.size() * sizeof(uint32_t);
    ci.pCode = spirv.data();
    VkShaderModule m = VK_NULL_HANDLE;
    VkResult r = vkCreateShaderModule(dev.device(), &ci, nullptr, &m);
    if (r != VK_SUCCESS) return vkError("vkCreateShaderModule", r);
    return ShaderModule(dev, m);
}

host::Result<Semaphore> createSemaphore(const VulkanDevice& dev) {
    VkSemaphoreCreateInfo ci{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
    VkSemaphore s = VK_NULL_HANDLE;
    VkResult r = vkCreateSemaphore(dev.device(), &ci, nullptr, &s);
    if (r != VK_SUCCESS) return vkError("vkCreateSemaphore", r);
    return Semaphore(dev, s);
}

host::Result<Fence> createFence(const VulkanDevice& dev, bool signalled) {
    VkFenceCreateInfo ci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    if (signalled) ci.flags = VK_FENCE_CREATE_SIGNALED_BIT;
    VkFence f = VK_NULL_HANDLE;
    VkResult r = vkCreateFence(dev.device(), &ci, nullptr, &f);
    if (r != VK_SUCCESS) return vkError("vkCreateFence", r);
    return Fence(dev, f);
}

} // namespace ui
