#pragma once
// walkscan::gpu — the Vulkan compute core, headless, Vulkan 1.2+.
//
//   context.h    instance, device choice (discrete > integrated > CPU; WALKSCAN_DEVICE forces one), limits,
//                validation messages
//   resources.h  move-only owners: Buffer, ComputePipeline, command pool/buffer, fence, query pool
//   sequence.h   record → submit → wait: upload, dispatch, barrier, download, with per-dispatch GPU times
//   split.h      chunking so bindings and dispatches stay within the device limits
//   kernels/     one class per compute shader (prefix_sum.h is the worked example)
//   self_check.h the prefix sum against its CPU reference, for `walkscan demo`
//
// Adding a kernel:
//   1. shaders/<name>.comp: storage buffers at set 0, bindings 0..n-1; one push-constant struct; workgroup size as
//      specialization constant 0 if the host should choose it. Shared structs and binding numbers go in
//      shaders/shared/<name>.h (dual C++/GLSL, see shaders/shared/types.h). The build compiles and embeds it.
//   2. gpu/kernels/<name>.{h,cpp}: a class holding ComputePipeline(s), created with
//      ComputePipeline::create(ctx, {"<name>", n, sizeof(Push), {workgroupSize}}), and a record(Sequence&, ...)
//      that splits work with gpu/split.h and calls seq.dispatch(...). Add the .cpp to gpu/CMakeLists.txt.
//   3. A CPU reference and a test comparing both (label gpu).

#include "gpu/context.h"
#include "gpu/device_info.h"
#include "gpu/kernels/prefix_sum.h"
#include "gpu/resources.h"
#include "gpu/self_check.h"
#include "gpu/sequence.h"
#include "gpu/split.h"
