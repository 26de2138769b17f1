#include "ui/render/renderer.h"

#include "ui/platform/window.h"
#include "ui/render/ui_shaders.h"

#include <imgui.h>
#include <imgui_impl_vulkan.h>

#include <glm/gtc/constants.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace ui {
namespace {

struct MeshVertex {
    glm::vec3 position;
    glm::vec3 normal;
};

// Unit cylinder: radius 1, z in [0, 1], with caps.
std::vector<MeshVertex> cylinderMesh(int segments) {
    std::vector<MeshVertex> v;
    const float step = 2.f * glm::pi<float>() / static_cast<float>(segments);
    for (int i = 0; i < segments; ++i) {
        float a0 = step * static_cast<float>(i), a1 = step * static_cast<float>(i + 1);
        glm::vec3 n0{std::cos(a0), std::sin(a0), 0.f}, n1{std::cos(a1), std::sin(a1), 0.f};
        glm::vec3 p00 = n0, p10 = n1, p01 = n0 + glm::vec3(0, 0, 1), p11 = n1 + glm::vec3(0, 0, 1);
        v.insert(v.end(), {{p00, n0}, {p10, n1}, {p11, n1}, {p00, n0}, {p11, n1}, {p01, n0}});
        const glm::vec3 down{0, 0, -1}, up{0, 0, 1};
        v.insert(v.end(), {{{0, 0, 0}, down}, {p10, down}, {p00, down}});
        v.insert(v.end(), {{{0, 0, 1}, up}, {p01, up}, {p11, up}});
    }
    return v;
}

std::vector<MeshVertex> sphereMesh(int rings, int segments) {
    std::vector<MeshVertex> v;
    auto at = [&](int r, int s) {
        float theta = glm::pi<float>() * static_cast<float>(r) / static_cast<float>(rings);
        float phi = 2.f * glm::pi<float>() * static_cast<float>(s) / static_cast<float>(segments);
        glm::vec3 p{std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
        return MeshVertex{p, p};
    };
    for (int r = 0; r < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            MeshVertex a = at(r, s), b = at(r + 1, s), c = at(r + 1, s + 1), d = at(r, s + 1);
            v.insert(v.end(), {a, b, c, a, c, d});
        }
    return v;
}

/// The window as the context's surface factory.
class WindowSurface final : public gpu::SurfaceFactory {
  public:
    explicit WindowSurface(const Window& window) : m_window(&window) {}
    host::Result<VkSurfaceKHR> createSurface(VkInstance instance) const override {
        return m_window->createSurface(instance);
    }

  private:
    const Window* m_window;
};

struct ColourPush {
    glm::mat4 viewProj;
    glm::vec4 params;
};
struct ShapePush {
    glm::mat4 viewProj;
    glm::vec4 lightDir;
    glm::ivec4 shape;
};

} // namespace

host::Result<std::unique_ptr<Renderer>> Renderer::create(Window& window, const RendererOptions& options) {
    std::unique_ptr<Renderer> r(new Renderer(window));
    r->m_unthrottled = options.unthrottled;
    // 1. The context: the window's instance extensions and surface, a graphics queue presenting to it, swapchains,
    // large points where the device has them.
    gpu::ContextOptions co;
    co.device = options.device;
    co.validation = options.validation;
    co.applicationName = "walkscan-ui";
    co.instanceExtensions = Window::requiredInstanceExtensions();
    co.deviceExtensions = {VK_KHR_SWAPCHAIN_EXTENSION_NAME};
    co.isGraphicsQueueRequired = true;
    const WindowSurface surface(window);
    co.surface = &surface;
    VkPhysicalDeviceFeatures wanted{};
    wanted.largePoints = VK_TRUE;
    co.optionalFeatures = &wanted;
    auto ctx = gpu::Context::create(co);
    if (!ctx) return ctx.error().withContext("the viewer's Vulkan device");
    r->m_ctx = std::move(*ctx);
    const gpu::Context& d = *r->m_ctx;
    if (d.enabledFeatures().largePoints) {
        VkPhysicalDeviceProperties props{};
        vkGetPhysicalDeviceProperties(d.physicalDevice(), &props);
        r->m_maxPointSize = std::max(1.f, props.limits.pointSizeRange[1]);
    }
    r->m_layers.emplace(d);

    // 2. The swapchain, its passes, the pipelines and meshes, the frame's command buffer and sync objects.

    auto format = Swapchain::chooseFormat(d);
    if (!format) return format.error();
    r->m_format = *format;

    auto pass = r->makePass(false, false);
    if (!pass) return pass.error();
    r->m_pass = std::move(*pass);
    auto clearPass = r->makePass(true, false);
    if (!clearPass) return clearPass.error();
    r->m_accumClear = std::move(*clearPass);
    auto loadPass = r->makePass(true, true);
    if (!loadPass) return loadPass.error();
    r->m_accumLoad = std::move(*loadPass);

    WS_TRY(r->recreateSwapchain());
    WS_TRY(r->createPipelines());
    WS_TRY(r->createMeshes());

    auto pool = gpu::createCommandPool(d);
    if (!pool) return pool.error();
    r->m_commandPool = std::move(*pool);
    auto cmd = gpu::CommandBuffer::allocate(d, r->m_commandPool);
    if (!cmd) return cmd.error();
    r->m_cmd = std::move(*cmd);
    auto fence = gpu::createFence(d, true);
    if (!fence) return fence.error();
    r->m_frameFence = std::move(*fence);
    auto sem = gpu::createSemaphore(d);
    if (!sem) return sem.error();
    r->m_acquired = std::move(*sem);
    return r;
}

Renderer::~Renderer() {
    if (m_ctx) (void)m_ctx->waitIdle();
    shutdownImGui();
}

host::Result<gpu::RenderPass> Renderer::makePass(bool accumulate, bool load) const {
    VkAttachmentDescription att[2]{};
    for (auto& a : att) {
        a.samples = VK_SAMPLE_COUNT_1_BIT;
        a.stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
        a.stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    }
    att[0].format = m_format.format;
    att[1].format = Swapchain::depthFormat();
    if (accumulate) {
        // The offscreen point image: cleared (restart) or continued, and left ready to be copied from.
        for (auto& a : att) {
            a.loadOp = load ? VK_ATTACHMENT_LOAD_OP_LOAD : VK_ATTACHMENT_LOAD_OP_CLEAR;
            a.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
            a.initialLayout = load ? VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL : VK_IMAGE_LAYOUT_UNDEFINED;
            a.finalLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
        }
    } else {
        // The swapchain image, holding the copied points: drawn over, then presented (and perhaps read back).
        att[0].loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
        att[0].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        att[0].initialLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
        att[0].finalLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
        att[1].loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
        att[1].storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
        att[1].initialLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
        att[1].finalLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
    }
    VkAttachmentReference colourRef{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
    VkAttachmentReference depthRef{1, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
    VkSubpassDescription sub{};
    sub.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
    sub.colorAttachmentCount = 1;
    sub.pColorAttachments = &colourRef;
    sub.pDepthStencilAttachment = &depthRef;
    const VkPipelineStageFlags attachmentStages = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT |
                                                  VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT |
                                                  VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
    const VkAccessFlags attachmentAccess = VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT |
                                           VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT |
                                           VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
    VkSubpassDependency deps[2]{};
    // In: after the copies of the previous frame (reads of the point image) or of this one (writes into the
    // swapchain image and depth). The dependencies are the same in all three passes: render passes that differ in
    // their dependencies are not compatible, and the pipelines are shared between them.
    deps[0].srcSubpass = VK_SUBPASS_EXTERNAL;
    deps[0].dstSubpass = 0;
    deps[0].srcStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
    deps[0].srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    deps[0].dstStageMask = attachmentStages;
    deps[0].dstAccessMask = attachmentAccess;
    // Out: the point image is copied from; the swapchain image may be copied to a read-back buffer.
    deps[1].srcSubpass = 0;
    deps[1].dstSubpass = VK_SUBPASS_EXTERNAL;
    deps[1].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
    deps[1].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
    deps[1].dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
    deps[1].dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
    VkRenderPassCreateInfo rpci{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
    rpci.attachmentCount = 2;
    rpci.pAttachments = att;
    rpci.subpassCount = 1;
    rpci.pSubpasses = &sub;
    rpci.dependencyCount = 2;
    rpci.pDependencies = deps;
    VkRenderPass pass = VK_NULL_HANDLE;
    VkResult res = vkCreateRenderPass(m_ctx->device(), &rpci, nullptr, &pass);
    if (res != VK_SUCCESS) return gpu::vulkanError("render pass", "vkCreateRenderPass", res);
    return gpu::RenderPass(*m_ctx, pass);
}

size_t Renderer::pointsDrawn() const {
    size_t n = 0;
    for (size_t i = 0; i < LAYER_COUNT; ++i) {
        const auto& s = m_layers->slot(static_cast<Layer>(i));
        if (s.visible) n += std::min(s.pointCount, m_drawn[i]);
    }
    return n;
}

host::Status Renderer::recreateSwapchain() {
    int w = 0, h = 0;
    m_window->framebufferSize(w, h);
    if (w <= 0 || h <= 0) return host::Ok{};
    if (VkResult r = m_ctx->waitIdle(); r != VK_SUCCESS) return gpu::vulkanError("swapchain", "vkQueueWaitIdle", r);
    Swapchain old = std::move(m_swapchain);
    auto s = Swapchain::create(*m_ctx, m_pass.get(), m_format, static_cast<uint32_t>(w), static_cast<uint32_t>(h),
                               m_unthrottled, old.handle());
    if (!s) return s.error();
    m_swapchain = std::move(*s);
    if (m_imguiReady) ImGui_ImplVulkan_SetMinImageCount(m_swapchain.minImageCount());

    // The offscreen point image, the swapchain's size.
    const VkExtent2D e = m_swapchain.extent();
    m_accumFramebuffer.reset();
    auto colour = gpu::Image::create(*m_ctx, e.width, e.height, m_format.format,
                                     VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                                     VK_IMAGE_ASPECT_COLOR_BIT, "point colour");
    if (!colour) return colour.error();
    m_accumColour = std::move(*colour);
    auto depth = gpu::Image::create(*m_ctx, e.width, e.height, Swapchain::depthFormat(),
                                    VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                                    VK_IMAGE_ASPECT_DEPTH_BIT, "point depth");
    if (!depth) return depth.error();
    m_accumDepth = std::move(*depth);
    VkImageView views[2] = {m_accumColour.view(), m_accumDepth.view()};
    VkFramebufferCreateInfo fci{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
    fci.renderPass = m_accumClear.get();
    fci.attachmentCount = 2;
    fci.pAttachments = views;
    fci.width = e.width;
    fci.height = e.height;
    fci.layers = 1;
    VkFramebuffer fb = VK_NULL_HANDLE;
    VkResult r = vkCreateFramebuffer(m_ctx->device(), &fci, nullptr, &fb);
    if (r != VK_SUCCESS) return gpu::vulkanError("point framebuffer", "vkCreateFramebuffer", r);
    m_accumFramebuffer = gpu::Framebuffer(*m_ctx, fb);
    m_accumValid = false;
    return host::Ok{};
}

host::Status Renderer::createPipelines() {
    const gpu::Context& d = *m_ctx;
    auto module = [&](const char* name) { return gpu::createShaderModule(d, findShader(name), name); };
    auto colourVert = module("colour.vert");
    auto colourFrag = module("colour.frag");
    auto shapeVert = module("shape.vert");
    auto shapeFrag = module("shape.frag");
    for (auto* m : {&colourVert, &colourFrag, &shapeVert, &shapeFrag})
        if (!*m) return m->error();

    {
        VkPushConstantRange range{VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof(ColourPush)};
        VkPipelineLayoutCreateInfo ci{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
        ci.pushConstantRangeCount = 1;
        ci.pPushConstantRanges = &range;
        VkPipelineLayout layout = VK_NULL_HANDLE;
        VkResult r = vkCreatePipelineLayout(d.device(), &ci, nullptr, &layout);
        if (r != VK_SUCCESS) return gpu::vulkanError("colour pipeline layout", "vkCreatePipelineLayout", r);
        m_colourLayout = gpu::PipelineLayout(d, layout);
    }
    {
        VkPushConstantRange range{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(ShapePush)};
        VkPipelineLayoutCreateInfo ci{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
        ci.pushConstantRangeCount = 1;
        ci.pPushConstantRanges = &range;
        VkPipelineLayout layout = VK_NULL_HANDLE;
        VkResult r = vkCreatePipelineLayout(d.device(), &ci, nullptr, &layout);
        if (r != VK_SUCCESS) return gpu::vulkanError("shape pipeline layout", "vkCreatePipelineLayout", r);
        m_shapeLayout = gpu::PipelineLayout(d, layout);
    }

    auto build = [&](VkShaderModule vs, VkShaderModule fs, VkPrimitiveTopology topology, VkPipelineLayout layout,
                     const std::vector<VkVertexInputBindingDescription>& bindings,
                     const std::vector<VkVertexInputAttributeDescription>& attrs) -> host::Result<gpu::Pipeline> {
        VkPipelineShaderStageCreateInfo stages[2]{};
        stages[0] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
        stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
        stages[0].module = vs;
        stages[0].pName = "main";
        stages[1] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
        stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
        stages[1].module = fs;
        stages[1].pName = "main";
        VkPipelineVertexInputStateCreateInfo vi{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
        vi.vertexBindingDescriptionCount = static_cast<uint32_t>(bindings.size());
        vi.pVertexBindingDescriptions = bindings.data();
        vi.vertexAttributeDescriptionCount = static_cast<uint32_t>(attrs.size());
        vi.pVertexAttributeDescriptions = attrs.data();
        VkPipelineInputAssemblyStateCreateInfo ia{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
        ia.topology = topology;
        VkPipelineViewportStateCreateInfo vp{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
        vp.viewportCount = 1;
        vp.scissorCount = 1;
        VkPipelineRasterizationStateCreateInfo rs{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
        rs.polygonMode = VK_POLYGON_MODE_FILL;
        rs.cullMode = VK_CULL_MODE_NONE;
        rs.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
        rs.lineWidth = 1.f;
        VkPipelineMultisampleStateCreateInfo ms{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
        ms.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
        VkPipelineDepthStencilStateCreateInfo ds{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
        ds.depthTestEnable = VK_TRUE;
        ds.depthWriteEnable = VK_TRUE;
        ds.depthCompareOp = VK_COMPARE_OP_LESS_OR_EQUAL;
        VkPipelineColorBlendAttachmentState blend{};
        blend.colorWriteMask =
            VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT;
        VkPipelineColorBlendStateCreateInfo cb{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
        cb.attachmentCount = 1;
        cb.pAttachments = &blend;
        VkDynamicState dyn[2] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
        VkPipelineDynamicStateCreateInfo dy{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
        dy.dynamicStateCount = 2;
        dy.pDynamicStates = dyn;
        VkGraphicsPipelineCreateInfo ci{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
        ci.stageCount = 2;
        ci.pStages = stages;
        ci.pVertexInputState = &vi;
        ci.pInputAssemblyState = &ia;
        ci.pViewportState = &vp;
        ci.pRasterizationState = &rs;
        ci.pMultisampleState = &ms;
        ci.pDepthStencilState = &ds;
        ci.pColorBlendState = &cb;
        ci.pDynamicState = &dy;
        ci.layout = layout;
        ci.renderPass = m_pass.get();
        VkPipeline p = VK_NULL_HANDLE;
        VkResult r = vkCreateGraphicsPipelines(d.device(), VK_NULL_HANDLE, 1, &ci, nullptr, &p);
        if (r != VK_SUCCESS) return gpu::vulkanError("graphics pipeline", "vkCreateGraphicsPipelines", r);
        return gpu::Pipeline(d, p);
    };

    // Points and lines: positions (binding 0) and colours (binding 1) from one buffer, colours after positions.
    std::vector<VkVertexInputBindingDescription> colourBindings = {{0, sizeof(glm::vec3), VK_VERTEX_INPUT_RATE_VERTEX},
                                                                   {1, sizeof(uint32_t), VK_VERTEX_INPUT_RATE_VERTEX}};
    std::vector<VkVertexInputAttributeDescription> colourAttrs = {{0, 0, VK_FORMAT_R32G32B32_SFLOAT, 0},
                                                                  {1, 1, VK_FORMAT_R8G8B8A8_UNORM, 0}};
    auto points = build(colourVert->get(), colourFrag->get(), VK_PRIMITIVE_TOPOLOGY_POINT_LIST, m_colourLayout.get(),
                        colourBindings, colourAttrs);
    if (!points) return points.error();
    m_pointPipeline = std::move(*points);
    auto lines = build(colourVert->get(), colourFrag->get(), VK_PRIMITIVE_TOPOLOGY_LINE_LIST, m_colourLayout.get(),
                       colourBindings, colourAttrs);
    if (!lines) return lines.error();
    m_linePipeline = std::move(*lines);

    std::vector<VkVertexInputBindingDescription> shapeBindings = {
        {0, sizeof(MeshVertex), VK_VERTEX_INPUT_RATE_VERTEX},
        {1, sizeof(ShapeInstance), VK_VERTEX_INPUT_RATE_INSTANCE}};
    std::vector<VkVertexInputAttributeDescription> shapeAttrs = {
        {0, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(MeshVertex, position)},
        {1, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(MeshVertex, normal)},
        {2, 1, VK_FORMAT_R32G32B32A32_SFLOAT, offsetof(ShapeInstance, a)},
        {3, 1, VK_FORMAT_R32G32B32_SFLOAT, offsetof(ShapeInstance, b)},
        {4, 1, VK_FORMAT_R8G8B8A8_UNORM, offsetof(ShapeInstance, colour)}};
    auto shapes = build(shapeVert->get(), shapeFrag->get(), VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST, m_shapeLayout.get(),
                        shapeBindings, shapeAttrs);
    if (!shapes) return shapes.error();
    m_shapePipeline = std::move(*shapes);
    return host::Ok{};
}

host::Status Renderer::createMeshes() {
    auto upload = [&](const std::vector<MeshVertex>& v, gpu::Buffer& out, uint32_t& count) -> host::Status {
        auto b = gpu::Buffer::create(*m_ctx, v.size() * sizeof(MeshVertex), gpu::MemoryUse::Upload, "shape mesh",
                                     VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
        if (!b) return b.error();
        std::memcpy(b->mapped(), v.data(), v.size() * sizeof(MeshVertex));
        b->flush();
        out = std::move(*b);
        count = static_cast<uint32_t>(v.size());
        return host::Ok{};
    };
    WS_TRY(upload(cylinderMesh(16), m_cylinderMesh, m_cylinderVertices));
    WS_TRY(upload(sphereMesh(8, 16), m_sphereMesh, m_sphereVertices));
    return host::Ok{};
}

host::Status Renderer::initImGui() {
    const gpu::Context& d = *m_ctx;
    VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 16};
    VkDescriptorPoolCreateInfo pci{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    pci.flags = VK_DESCRIPTOR_POOL_CREATE_FREE_DESCRIPTOR_SET_BIT;
    pci.maxSets = 16;
    pci.poolSizeCount = 1;
    pci.pPoolSizes = &size;
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VkResult r = vkCreateDescriptorPool(d.device(), &pci, nullptr, &pool);
    if (r != VK_SUCCESS) return gpu::vulkanError("ImGui descriptor pool", "vkCreateDescriptorPool", r);
    m_imguiPool = gpu::DescriptorPool(d, pool);

    ImGui_ImplVulkan_InitInfo info{};
    info.Instance = d.instance();
    info.PhysicalDevice = d.physicalDevice();
    info.Device = d.device();
    info.QueueFamily = d.queueFamily();
    info.Queue = d.queue();
    info.DescriptorPool = pool;
    info.MinImageCount = m_swapchain.minImageCount();
    info.ImageCount = std::max(m_swapchain.imageCount(), info.MinImageCount);
    info.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
    if (!ImGui_ImplVulkan_Init(&info, m_pass.get()))
        return host::Error::runtime("ImGui's Vulkan backend failed to start");
    m_imguiReady = true;
    WS_TRY(submitNow([](VkCommandBuffer cmd) { ImGui_ImplVulkan_CreateFontsTexture(cmd); }));
    ImGui_ImplVulkan_DestroyFontUploadObjects();
    return host::Ok{};
}

void Renderer::shutdownImGui() {
    if (!m_imguiReady) return;
    (void)m_ctx->waitIdle();
    ImGui_ImplVulkan_Shutdown();
    m_imguiReady = false;
    m_imguiPool.reset();
}

host::Status Renderer::waitFrame() {
    VkFence fence = m_frameFence.get();
    VkResult r = vkWaitForFences(m_ctx->device(), 1, &fence, VK_TRUE, UINT64_MAX);
    if (r != VK_SUCCESS) return gpu::vulkanError("frame", "vkWaitForFences", r);
    return host::Ok{};
}

host::Status Renderer::submitNow(const std::function<void(VkCommandBuffer)>& record) const {
    auto cmd = gpu::CommandBuffer::allocate(*m_ctx, m_commandPool);
    if (!cmd) return cmd.error();
    auto fence = gpu::createFence(*m_ctx);
    if (!fence) return fence.error();
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    VkCommandBuffer c = cmd->get();
    vkBeginCommandBuffer(c, &bi);
    record(c);
    vkEndCommandBuffer(c);
    VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.commandBufferCount = 1;
    si.pCommandBuffers = &c;
    if (VkResult r = m_ctx->submit(si, fence->get()); r != VK_SUCCESS)
        return gpu::vulkanError("one-off upload", "vkQueueSubmit", r);
    VkFence f = fence->get();
    if (VkResult r = vkWaitForFences(m_ctx->device(), 1, &f, VK_TRUE, UINT64_MAX); r != VK_SUCCESS)
        return gpu::vulkanError("one-off upload", "vkWaitForFences", r);
    return host::Ok{};
}

bool Renderer::recordPoints(VkCommandBuffer cmd, const FrameView& view) {
    const SceneLayers& L = *m_layers;
    size_t remaining = 0;
    for (size_t i = 0; i < LAYER_COUNT; ++i) {
        const auto& s = L.slot(static_cast<Layer>(i));
        if (s.visible && s.pointCount > m_drawn[i]) remaining += s.pointCount - m_drawn[i];
    }
    if (remaining == 0) return false;
    const size_t budget = std::max<size_t>(1, view.pointBudget);
    ColourPush cp{view.viewProj, glm::vec4(std::clamp(view.pointSize, 1.f, m_maxPointSize), view.clipHeight, 0, 0)};
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, m_pointPipeline.get());
    for (size_t i = 0; i < LAYER_COUNT; ++i) {
        const auto& s = L.slot(static_cast<Layer>(i));
        if (!s.visible || s.pointCount <= m_drawn[i]) continue;
        const size_t left = s.pointCount - m_drawn[i];
        // Each layer gets its share of this frame's budget, so all layers refine at the same pace.
        const size_t chunk =
            budget >= remaining
                ? left
                : std::max<size_t>(1, static_cast<size_t>(static_cast<double>(budget) * static_cast<double>(left) /
                                                          static_cast<double>(remaining)));
        const uint32_t count = static_cast<uint32_t>(std::min(left, chunk));
        VkBuffer bufs[2] = {s.points.handle(), s.points.handle()};
        VkDeviceSize offs[2] = {0, VkDeviceSize(s.pointCount) * sizeof(glm::vec3)};
        vkCmdBindVertexBuffers(cmd, 0, 2, bufs, offs);
        // Walk surfaces are drawn a little larger so they read over the model points they coincide with.
        ColourPush p = cp;
        if (static_cast<Layer>(i) == Layer::WalkSurfaces)
            p.params.x = std::clamp(view.pointSize + 1.f, 1.f, m_maxPointSize);
        vkCmdPushConstants(cmd, m_colourLayout.get(), VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof(p), &p);
        vkCmdDraw(cmd, count, 1, m_drawn[i], 0);
        m_drawn[i] += count;
    }
    return true;
}

void Renderer::recordOverlay(VkCommandBuffer cmd, const FrameView& view) {
    const SceneLayers& L = *m_layers;
    ColourPush cp{view.viewProj, glm::vec4(1.f, 1e30f, 0, 0)};
    ShapePush sp{view.viewProj, glm::vec4(view.lightDir, 0.f), glm::ivec4(0)};
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, m_linePipeline.get());
    vkCmdPushConstants(cmd, m_colourLayout.get(), VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof(cp), &cp);
    for (size_t i = 0; i < LAYER_COUNT; ++i) {
        const auto& s = L.slot(static_cast<Layer>(i));
        if (!s.visible || s.lineVertexCount == 0) continue;
        VkBuffer bufs[2] = {s.lines.handle(), s.lines.handle()};
        // Colours follow all the positions the buffer was filled with (16 bytes per vertex in all).
        VkDeviceSize offs[2] = {0, s.lines.size() / 16 * sizeof(glm::vec3)};
        vkCmdBindVertexBuffers(cmd, 0, 2, bufs, offs);
        vkCmdDraw(cmd, s.lineVertexCount, 1, 0, 0);
    }
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, m_shapePipeline.get());
    for (size_t i = 0; i < LAYER_COUNT; ++i) {
        const auto& s = L.slot(static_cast<Layer>(i));
        if (!s.visible || s.cylinderCount + s.sphereCount == 0) continue;
        VkBuffer inst = s.shapes.handle();
        if (s.cylinderCount) {
            sp.shape.x = 0;
            vkCmdPushConstants(cmd, m_shapeLayout.get(), VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                               sizeof(sp), &sp);
            VkBuffer bufs[2] = {m_cylinderMesh.handle(), inst};
            VkDeviceSize offs[2] = {0, 0};
            vkCmdBindVertexBuffers(cmd, 0, 2, bufs, offs);
            vkCmdDraw(cmd, m_cylinderVertices, s.cylinderCount, 0, 0);
        }
        if (s.sphereCount) {
            sp.shape.x = 1;
            vkCmdPushConstants(cmd, m_shapeLayout.get(), VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                               sizeof(sp), &sp);
            VkBuffer bufs[2] = {m_sphereMesh.handle(), inst};
            VkDeviceSize offs[2] = {0, VkDeviceSize(s.cylinderCount) * sizeof(ShapeInstance)};
            vkCmdBindVertexBuffers(cmd, 0, 2, bufs, offs);
            vkCmdDraw(cmd, m_sphereVertices, s.sphereCount, 0, 0);
        }
    }
}

void Renderer::recordPointPass(VkCommandBuffer cmd, const FrameView& view, VkExtent2D ext) {
    const VkViewport viewport{0.f, 0.f, static_cast<float>(ext.width), static_cast<float>(ext.height), 0.f, 1.f};
    const VkRect2D scissor{{0, 0}, ext};
    const AccumKey key{view.viewProj, view.pointSize, view.clipHeight, m_layers->pointsVersion(),
                       ext.width,     ext.height};
    const bool restart = !m_accumValid || !(key == m_accumKey);
    if (restart) m_drawn.fill(0);
    VkClearValue clears[2]{};
    clears[0].color = {{view.clearColour.r, view.clearColour.g, view.clearColour.b, view.clearColour.a}};
    clears[1].depthStencil = {1.f, 0};
    VkRenderPassBeginInfo rbi{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
    rbi.renderPass = restart ? m_accumClear.get() : m_accumLoad.get();
    rbi.framebuffer = m_accumFramebuffer.get();
    rbi.renderArea = {{0, 0}, ext};
    rbi.clearValueCount = 2;
    rbi.pClearValues = clears;
    size_t remaining = pointsTotal() - std::min(pointsTotal(), pointsDrawn());
    if (restart || remaining > 0) {
        vkCmdBeginRenderPass(cmd, &rbi, VK_SUBPASS_CONTENTS_INLINE);
        vkCmdSetViewport(cmd, 0, 1, &viewport);
        vkCmdSetScissor(cmd, 0, 1, &scissor);
        recordPoints(cmd, view);
        vkCmdEndRenderPass(cmd);
    }
    m_accumKey = key;
    m_accumValid = true;
}

void Renderer::recordCopyToSwapchain(VkCommandBuffer cmd, uint32_t index, VkExtent2D ext) {
    VkImageMemoryBarrier toDst[2]{};
    for (auto& b : toDst) {
        b.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER;
        b.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
        b.newLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
        b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
        b.dstAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    }
    toDst[0].image = m_swapchain.image(index);
    toDst[0].subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    toDst[1].image = m_swapchain.depthImage();
    toDst[1].srcAccessMask = VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT; // the previous frame's overlay
    toDst[1].subresourceRange = {VK_IMAGE_ASPECT_DEPTH_BIT, 0, 1, 0, 1};
    vkCmdPipelineBarrier(cmd,
                         VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT |
                             VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
                         VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0, nullptr, 2, toDst);
    VkImageCopy colourCopy{};
    colourCopy.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    colourCopy.dstSubresource = colourCopy.srcSubresource;
    colourCopy.extent = {ext.width, ext.height, 1};
    vkCmdCopyImage(cmd, m_accumColour.handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, m_swapchain.image(index),
                   VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &colourCopy);
    VkImageCopy depthCopy = colourCopy;
    depthCopy.srcSubresource.aspectMask = depthCopy.dstSubresource.aspectMask = VK_IMAGE_ASPECT_DEPTH_BIT;
    vkCmdCopyImage(cmd, m_accumDepth.handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, m_swapchain.depthImage(),
                   VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &depthCopy);
}

void Renderer::recordScreenshotCopy(VkCommandBuffer cmd, uint32_t index, VkExtent2D ext) {
    VkImageMemoryBarrier toSrc{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
    toSrc.srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
    toSrc.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
    toSrc.oldLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
    toSrc.newLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    toSrc.srcQueueFamilyIndex = toSrc.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    toSrc.image = m_swapchain.image(index);
    toSrc.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0,
                         nullptr, 0, nullptr, 1, &toSrc);
    VkBufferImageCopy copy{};
    copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    copy.imageExtent = {ext.width, ext.height, 1};
    vkCmdCopyImageToBuffer(cmd, toSrc.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, m_readback.handle(), 1, &copy);
    VkImageMemoryBarrier back = toSrc;
    back.srcAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
    back.dstAccessMask = 0;
    back.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    back.newLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
    VkBufferMemoryBarrier host{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER};
    host.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    host.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    host.srcQueueFamilyIndex = host.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    host.buffer = m_readback.handle();
    host.size = VK_WHOLE_SIZE;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT | VK_PIPELINE_STAGE_HOST_BIT, 0, 0, nullptr, 1, &host, 1,
                         &back);
}

VkResult Renderer::submitAndPresent(VkCommandBuffer cmd, uint32_t index, VkFence fence, VkResult& presented) {
    const gpu::Context& d = *m_ctx;
    VkSemaphore wait = m_acquired.get();
    VkSemaphore signal = m_swapchain.renderDone(index);
    // The swapchain image is first written by the copy, then by the overlay pass.
    VkPipelineStageFlags waitStage = VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
    VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.waitSemaphoreCount = 1;
    si.pWaitSemaphores = &wait;
    si.pWaitDstStageMask = &waitStage;
    si.commandBufferCount = 1;
    si.pCommandBuffers = &cmd;
    si.signalSemaphoreCount = 1;
    si.pSignalSemaphores = &signal;
    if (VkResult r = d.submit(si, fence); r != VK_SUCCESS) return r;

    VkSwapchainKHR sc = m_swapchain.handle();
    VkPresentInfoKHR pi{VK_STRUCTURE_TYPE_PRESENT_INFO_KHR};
    pi.waitSemaphoreCount = 1;
    pi.pWaitSemaphores = &signal;
    pi.swapchainCount = 1;
    pi.pSwapchains = &sc;
    pi.pImageIndices = &index;
    presented = d.present(pi);
    return VK_SUCCESS;
}

host::Status Renderer::readScreenshot(VkExtent2D ext, host::Image& screenshot) {
    WS_TRY(waitFrame());
    screenshot = host::Image(static_cast<int>(ext.width), static_cast<int>(ext.height));
    m_readback.invalidate();
    const auto* src = reinterpret_cast<const uint8_t*>(m_readback.mapped());
    const bool bgra = m_swapchain.format() == VK_FORMAT_B8G8R8A8_UNORM;
    for (size_t i = 0; i < screenshot.pixels.size(); ++i) {
        const uint8_t* p = src + i * 4;
        screenshot.pixels[i] = bgra ? host::Rgba{p[2], p[1], p[0], 255} : host::Rgba{p[0], p[1], p[2], 255};
    }
    return host::Ok{};
}

host::Result<bool> Renderer::render(const FrameView& view, ImDrawData* ui, host::Image* screenshot) {
    const gpu::Context& d = *m_ctx;
    VkCommandBuffer cmd = m_cmd.get();
    int w = 0, h = 0;
    m_window->framebufferSize(w, h);
    if (w <= 0 || h <= 0) return false;
    if (!m_swapchain.handle() || static_cast<uint32_t>(w) != m_swapchain.extent().width ||
        static_cast<uint32_t>(h) != m_swapchain.extent().height) {
        WS_TRY(recreateSwapchain());
        if (!m_swapchain.handle()) return false;
    }

    uint32_t index = 0;
    VkResult r =
        vkAcquireNextImageKHR(d.device(), m_swapchain.handle(), UINT64_MAX, m_acquired.get(), VK_NULL_HANDLE, &index);
    if (r == VK_ERROR_OUT_OF_DATE_KHR) {
        WS_TRY(recreateSwapchain());
        return false;
    }
    if (r != VK_SUCCESS && r != VK_SUBOPTIMAL_KHR) return gpu::vulkanError("frame", "vkAcquireNextImageKHR", r);

    const VkExtent2D ext = m_swapchain.extent();
    if (screenshot) {
        VkDeviceSize bytes = VkDeviceSize(ext.width) * ext.height * 4;
        if (!m_readback.handle() || m_readback.size() < bytes) {
            auto b =
                gpu::Buffer::create(d, bytes, gpu::MemoryUse::Readback, "screenshot", VK_BUFFER_USAGE_TRANSFER_DST_BIT);
            if (!b) return b.error();
            m_readback = std::move(*b);
        }
    }

    VkFence fence = m_frameFence.get();
    vkResetFences(d.device(), 1, &fence);
    vkResetCommandBuffer(cmd, 0);
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vkBeginCommandBuffer(cmd, &bi);

    // 1. Points: restart when the view or the point layers changed, else continue with the next chunk.
    recordPointPass(cmd, view, ext);
    // 2. Copy the point image and its depth into this frame's swapchain image and depth.
    recordCopyToSwapchain(cmd, index, ext);
    // 3. Lines, shapes and the panels over the points, with the points' depth.
    const VkViewport viewport{0.f, 0.f, static_cast<float>(ext.width), static_cast<float>(ext.height), 0.f, 1.f};
    const VkRect2D scissor{{0, 0}, ext};
    VkRenderPassBeginInfo rbi{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
    rbi.renderPass = m_pass.get();
    rbi.framebuffer = m_swapchain.framebuffer(index);
    rbi.renderArea = {{0, 0}, ext};
    vkCmdBeginRenderPass(cmd, &rbi, VK_SUBPASS_CONTENTS_INLINE);
    vkCmdSetViewport(cmd, 0, 1, &viewport);
    vkCmdSetScissor(cmd, 0, 1, &scissor);
    recordOverlay(cmd, view);
    if (ui && m_imguiReady) ImGui_ImplVulkan_RenderDrawData(ui, cmd);
    vkCmdEndRenderPass(cmd);

    // 4. The presented image into the read-back buffer, for a screenshot.
    if (screenshot) recordScreenshotCopy(cmd, index, ext);
    vkEndCommandBuffer(cmd);

    // 5. Submit and present; then the screenshot's pixels.
    VkResult pr = VK_SUCCESS;
    if (VkResult sr = submitAndPresent(cmd, index, fence, pr); sr != VK_SUCCESS)
        return gpu::vulkanError("frame", "vkQueueSubmit", sr);
    if (screenshot) WS_TRY(readScreenshot(ext, *screenshot));
    if (pr == VK_ERROR_OUT_OF_DATE_KHR || pr == VK_SUBOPTIMAL_KHR) {
        WS_TRY(waitFrame());
        WS_TRY(recreateSwapchain());
    } else if (pr != VK_SUCCESS) {
        return gpu::vulkanError("frame", "vkQueuePresentKHR", pr);
    }
    return true;
}

} // namespace ui
