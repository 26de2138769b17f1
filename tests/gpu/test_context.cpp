// Device choice, limits and validation on the test machine's pinned lavapipe ICD.
#include "gpu/context.h"
#include "gpu/resources.h"

#include "gpu_test.h"

#include <gtest/gtest.h>

#include <cstdlib>

namespace {

using testsupport::GpuTest;

TEST_F(GpuTest, ChoosesTheCpuDeviceAndSaysWhy) {
    // The test environment pins the lavapipe ICD, so the only device is the CPU one.
    EXPECT_EQ(ctx().chosen().type, gpu::DeviceType::Cpu);
    EXPECT_TRUE(ctx().chosen().isSuitable);
    EXPECT_NE(ctx().selectionReason().find(ctx().chosen().name), std::string::npos) << ctx().selectionReason();
    EXPECT_FALSE(ctx().chosen().driverName.empty());
}

TEST_F(GpuTest, LimitsAreQueriedFromTheDevice) {
    const gpu::DeviceLimits& lim = ctx().limits();
    // Vulkan guarantees these minimums on every device; lavapipe reports 128 MiB, 65535 and 8.
    EXPECT_GE(lim.maxStorageBufferRange, 1u << 27);
    for (std::uint32_t c : lim.maxWorkGroupCount) EXPECT_GE(c, 65535u);
    EXPECT_GE(lim.maxWorkGroupInvocations, 128u);
    EXPECT_GE(lim.subgroupSize, 1u);
    EXPECT_GT(lim.timestampPeriod, 0.0f);
    EXPECT_GT(lim.maxMemoryAllocationSize, 0u);
}

TEST_F(GpuTest, ValidationIsOnAndCountsMessages) {
    ASSERT_TRUE(ctx().isValidationEnabled()) << "tests must run with WALKSCAN_VALIDATION=1";
    // A deliberate misuse (a buffer with no usage flags) must be reported, or the zero-count checks prove nothing.
    VkBufferCreateInfo bi{
        VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO, nullptr, 0, 16, 0, VK_SHARING_MODE_EXCLUSIVE, 0, nullptr};
    VkBuffer b = VK_NULL_HANDLE;
    if (vkCreateBuffer(ctx().device(), &bi, nullptr, &b) == VK_SUCCESS) vkDestroyBuffer(ctx().device(), b, nullptr);
    EXPECT_GE(ctx().validationMessageCount(), 1u);
    ASSERT_FALSE(ctx().validationMessages().empty());
    EXPECT_NE(ctx().validationMessages()[0].find("usage"), std::string::npos) << ctx().validationMessages()[0];
    ctx().resetValidationMessages();
}

TEST_F(GpuTest, BufferTooLargeIsAReadableError) {
    auto b = gpu::Buffer::create(ctx(), ctx().limits().maxMemoryAllocationSize + 1, gpu::MemoryUse::DeviceLocal,
                                 "huge grid");
    ASSERT_FALSE(b);
    EXPECT_NE(b.error().message.find("huge grid"), std::string::npos) << b.error().message;
    EXPECT_NE(b.error().message.find("maxMemoryAllocationSize"), std::string::npos) << b.error().message;
    auto empty = gpu::Buffer::create(ctx(), 0, gpu::MemoryUse::Upload, "nothing");
    ASSERT_FALSE(empty);
    EXPECT_EQ(empty.error().code, host::ErrorCode::BadInput);
}

TEST_F(GpuTest, BuffersMoveWithoutDoubleFree) {
    auto a = gpu::Buffer::create(ctx(), 256, gpu::MemoryUse::Upload, "a");
    ASSERT_TRUE(a) << a.error().message;
    gpu::Buffer moved = std::move(a).value();
    EXPECT_NE(moved.handle(), VK_NULL_HANDLE);
    ASSERT_NE(moved.mapped(), nullptr);
    gpu::Buffer other;
    other = std::move(moved);
    EXPECT_EQ(moved.handle(), VK_NULL_HANDLE); // NOLINT(bugprone-use-after-move): moved-from owners are empty
    EXPECT_EQ(other.size(), 256u);
}

TEST_F(GpuTest, UnknownKernelNameIsAnError) {
    auto p = gpu::ComputePipeline::create(ctx(), {"no_such_kernel", 1, 0, {}});
    ASSERT_FALSE(p);
    EXPECT_NE(p.error().message.find("no_such_kernel"), std::string::npos);
}

// Options forcing `device`. Out of line: GCC 12 inlines the assignment of a fresh std::optional<std::string> into the
// loops below and reports it as a read of an uninitialised string (-Wmaybe-uninitialized at -O3).
[[gnu::noinline]] gpu::ContextOptions forcing(const char* device) {
    gpu::ContextOptions opt;
    opt.device = device;
    return opt;
}

// The forcing rules, each on its own context (a context per case is cheap on lavapipe).
TEST(GpuContext, ForcedByNameSubstringOrType) {
    for (const char* request : {"cpu", "auto", "LLVMPIPE"}) {
        gpu::ContextOptions opt = forcing(request);
        opt.validation = true;
        auto ctx = gpu::Context::create(opt);
        ASSERT_TRUE(ctx) << request << ": " << ctx.error().message;
        EXPECT_EQ((*ctx)->chosen().type, gpu::DeviceType::Cpu) << request;
        EXPECT_EQ((*ctx)->validationMessageCount(), 0u)
            << ((*ctx)->validationMessages().empty() ? std::string() : (*ctx)->validationMessages()[0]);
    }
}

TEST(GpuContext, SharedWithARendererGetsAGraphicsAndComputeQueue) {
    // lavapipe's single queue family does both, as the interactive viewer will need.
    gpu::ContextOptions opt;
    opt.isGraphicsQueueRequired = true;
    auto ctx = gpu::Context::create(opt);
    ASSERT_TRUE(ctx) << ctx.error().message;
    EXPECT_EQ((*ctx)->validationMessageCount(), 0u);
}

TEST(GpuContext, AbsentDeviceIsAnErrorListingWhatWasFound) {
    for (const char* request : {"discrete", "gpu", "no-such-card"}) {
        const gpu::ContextOptions opt = forcing(request);
        auto ctx = gpu::Context::create(opt);
        ASSERT_FALSE(ctx) << request;
        EXPECT_NE(ctx.error().message.find(request), std::string::npos) << ctx.error().message;
        EXPECT_NE(ctx.error().message.find("devices found"), std::string::npos) << ctx.error().message;
        EXPECT_NE(ctx.error().message.find("cpu"), std::string::npos) << ctx.error().message;
    }
}

TEST(GpuContext, EnvironmentVariableForcesTheDevice) {
    ::setenv("WALKSCAN_DEVICE", "integrated", 1);
    auto forced = gpu::Context::create();
    ::unsetenv("WALKSCAN_DEVICE");
    ASSERT_FALSE(forced);
    EXPECT_NE(forced.error().message.find("WALKSCAN_DEVICE=integrated"), std::string::npos) << forced.error().message;
    // An explicit option wins over the environment.
    ::setenv("WALKSCAN_DEVICE", "integrated", 1);
    gpu::ContextOptions opt;
    opt.device = "cpu";
    auto chosen = gpu::Context::create(opt);
    ::unsetenv("WALKSCAN_DEVICE");
    EXPECT_TRUE(chosen) << chosen.error().message;
}

TEST(GpuContext, MissingExtensionsAreNamed) {
    gpu::ContextOptions opt;
    opt.instanceExtensions = {"VK_WALKSCAN_not_an_extension"};
    auto a = gpu::Context::create(opt);
    ASSERT_FALSE(a);
    EXPECT_NE(a.error().message.find("VK_WALKSCAN_not_an_extension"), std::string::npos) << a.error().message;

    gpu::ContextOptions dev;
    dev.deviceExtensions = {"VK_WALKSCAN_not_a_device_extension"};
    auto b = gpu::Context::create(dev);
    ASSERT_FALSE(b);
    EXPECT_NE(b.error().message.find("VK_WALKSCAN_not_a_device_extension"), std::string::npos) << b.error().message;
}

// A renderer's surface is made from the new instance; its failure is create()'s, with the renderer's own reason.
TEST(GpuContext, SurfaceThatCannotBeMadeFailsCreationWithItsReason) {
    struct NoWindow final : gpu::SurfaceFactory {
        mutable bool sawInstance = false;
        host::Result<VkSurfaceKHR> createSurface(VkInstance instance) const override {
            sawInstance = instance != VK_NULL_HANDLE;
            return host::Error::runtime("cannot create a Vulkan surface for the window: test");
        }
    } window;
    gpu::ContextOptions opt;
    opt.surface = &window;
    auto ctx = gpu::Context::create(opt);
    ASSERT_FALSE(ctx);
    EXPECT_TRUE(window.sawInstance);
    EXPECT_NE(ctx.error().message.find("surface for the window: test"), std::string::npos) << ctx.error().message;
}

// Optional features are turned on exactly where the device has them, and a device lacking one is still chosen.
TEST(GpuContext, OptionalFeaturesAreOnWhereTheDeviceHasThem) {
    VkPhysicalDeviceFeatures wanted{};
    wanted.largePoints = VK_TRUE;
    wanted.sparseBinding = VK_TRUE; // lavapipe has no sparse resources
    gpu::ContextOptions opt;
    opt.optionalFeatures = &wanted;
    auto ctx = gpu::Context::create(opt);
    ASSERT_TRUE(ctx) << ctx.error().message;
    VkPhysicalDeviceFeatures has{};
    vkGetPhysicalDeviceFeatures((*ctx)->physicalDevice(), &has);
    EXPECT_EQ((*ctx)->enabledFeatures().largePoints, has.largePoints);
    EXPECT_EQ((*ctx)->enabledFeatures().sparseBinding, has.sparseBinding);
    EXPECT_EQ((*ctx)->enabledFeatures().geometryShader, VK_FALSE) << "a feature not asked for stays off";
    EXPECT_EQ((*ctx)->validationMessageCount(), 0u);
}

} // namespace
