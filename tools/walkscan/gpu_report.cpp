#include "gpu_report.h"

#include <cstdio>
#include <iostream>
#include <sstream>

namespace cli {

namespace {

nlohmann::json limitsJson(const gpu::DeviceLimits& l) {
    nlohmann::json j;
    j["max_storage_buffer_range_bytes"] = l.maxStorageBufferRange;
    j["max_compute_work_group_count"] = l.maxWorkGroupCount;
    j["max_compute_work_group_size"] = l.maxWorkGroupSize;
    j["max_compute_work_group_invocations"] = l.maxWorkGroupInvocations;
    j["subgroup_size"] = l.subgroupSize;
    j["timestamp_period_ns"] = l.timestampPeriod;
    j["timestamp_valid_bits"] = l.timestampValidBits;
    j["max_push_constants_bytes"] = l.maxPushConstantsSize;
    j["min_storage_buffer_offset_alignment_bytes"] = l.minStorageBufferOffsetAlignment;
    j["max_memory_allocation_bytes"] = l.maxMemoryAllocationSize;
    j["device_local_heap_bytes"] = l.deviceLocalHeapBytes;
    return j;
}

std::string mib(std::uint64_t bytes) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.0f MiB", double(bytes) / (1024.0 * 1024.0));
    return buf;
}

} // namespace

gpu::ContextOptions contextOptions(const std::optional<std::string>& device) {
    gpu::ContextOptions opt;
    opt.device = device;
    opt.onMessage = [](gpu::MessageSeverity, std::string_view text) { std::cerr << text << "\n"; };
    return opt;
}

nlohmann::json deviceReportJson(const gpu::Context& ctx) {
    nlohmann::json j;
    j["devices"] = nlohmann::json::array();
    for (const gpu::DeviceInfo& d : ctx.devices()) {
        nlohmann::json dj;
        dj["index"] = d.index;
        dj["name"] = d.name;
        dj["type"] = gpu::deviceTypeName(d.type);
        dj["api_version"] = d.apiVersion;
        dj["driver_name"] = d.driverName;
        dj["driver_info"] = d.driverInfo;
        dj["driver_version"] = d.driverVersion;
        dj["vendor_id"] = d.vendorId;
        dj["device_id"] = d.deviceId;
        dj["suitable"] = d.isSuitable;
        if (!d.isSuitable) dj["unsuitable_reason"] = d.unsuitableReason;
        j["devices"].push_back(dj);
    }
    j["chosen"] = {{"index", ctx.chosen().index}, {"name", ctx.chosen().name}, {"reason", ctx.selectionReason()}};
    j["limits"] = limitsJson(ctx.limits());
    j["validation"] = ctx.isValidationEnabled();
    return j;
}

std::string deviceReportText(const gpu::Context& ctx) {
    std::ostringstream s;
    s << "vulkan devices:\n";
    for (const gpu::DeviceInfo& d : ctx.devices()) {
        s << "  [" << d.index << "] " << d.name << " (" << gpu::deviceTypeName(d.type) << ", Vulkan " << d.apiVersion
          << ", driver " << (d.driverName.empty() ? "?" : d.driverName) << " "
          << (d.driverInfo.empty() ? d.driverVersion : d.driverInfo) << ")"
          << (d.isSuitable ? "" : " unsuitable: " + d.unsuitableReason)
          << (d.index == ctx.chosen().index ? "  <- chosen" : "") << "\n";
    }
    s << "chosen: " << ctx.chosen().name << "\n  why: " << ctx.selectionReason() << "\n";
    const gpu::DeviceLimits& l = ctx.limits();
    s << "limits:\n"
      << "  maxStorageBufferRange: " << l.maxStorageBufferRange << " bytes (" << mib(l.maxStorageBufferRange) << ")\n"
      << "  maxComputeWorkGroupCount: " << l.maxWorkGroupCount[0] << " x " << l.maxWorkGroupCount[1] << " x "
      << l.maxWorkGroupCount[2] << "\n"
      << "  maxComputeWorkGroupInvocations: " << l.maxWorkGroupInvocations << "\n"
      << "  subgroupSize: " << l.subgroupSize << "\n"
      << "  timestampPeriod: " << l.timestampPeriod << " ns (" << l.timestampValidBits << " valid bits)\n"
      << "  maxMemoryAllocationSize: " << mib(l.maxMemoryAllocationSize) << ", device-local heap "
      << mib(l.deviceLocalHeapBytes) << "\n"
      << "validation: " << (ctx.isValidationEnabled() ? "on" : "off") << "\n";
    return s.str();
}

nlohmann::json selfCheckJson(const gpu::SelfCheck& c) {
    nlohmann::json j;
    j["kernel"] = "exclusive prefix sum (uint32)";
    j["values"] = c.values;
    j["match"] = c.isMatch;
    j["mismatches"] = c.mismatches;
    if (!c.isMatch) j["first_mismatch"] = c.firstMismatch;
    j["gpu_kernel_seconds"] = c.gpuKernelSeconds;
    j["gpu_wall_seconds"] = c.gpuWallSeconds;
    j["cpu_seconds"] = c.cpuSeconds;
    j["dispatches"] = c.dispatches;
    return j;
}

std::string selfCheckText(const gpu::SelfCheck& c) {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "compute self-check: prefix sum of %zu values %s (%zu mismatches); GPU kernels %.4f s in %zu "
                  "dispatches, GPU with transfers %.4f s, CPU reference %.4f s\n",
                  c.values, c.isMatch ? "matches the CPU reference" : "DIFFERS from the CPU reference", c.mismatches,
                  c.gpuKernelSeconds, c.dispatches, c.gpuWallSeconds, c.cpuSeconds);
    return buf;
}

} // namespace cli
