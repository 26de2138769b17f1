# walkscan::gpu — the Vulkan compute core: context (instance, device choice, limits), resources (RAII buffers and
# pipelines), sequence (record → submit, timestamps), split helpers, and kernels/ (one class per compute shader).
add_library(walkscan_gpu STATIC
    context.cpp
    resources.cpp
    sequence.cpp
    split.cpp
    self_check.cpp
    kernels/prefix_sum.cpp
)
add_library(walkscan::gpu ALIAS walkscan_gpu)
target_include_directories(walkscan_gpu PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(walkscan_gpu
    PUBLIC walkscan::host walkscan::shaders Vulkan::Vulkan
    PRIVATE walkscan::warnings)
# Vulkan structs are initialised as `VkFooInfo info{VK_STRUCTURE_TYPE_FOO_INFO};` (the rest zeroed, which is what the
# API expects); -Wextra would flag every one of them.
target_compile_options(walkscan_gpu PRIVATE -Wno-missing-field-initializers)
