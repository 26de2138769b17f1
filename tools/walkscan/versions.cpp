#include "versions.h"

#include "walkscan/version.h"

#include <embree3/rtcore_config.h>
#include <glm/detail/setup.hpp>
#include <openvdb/version.h>
#include <tbb/version.h>
#include <vulkan/vulkan_core.h>

#include <string>

namespace cli {

nlohmann::json libraryVersions() {
    auto ver = [](int a, int b, int c) {
        return std::to_string(a) + "." + std::to_string(b) + "." + std::to_string(c);
    };
    nlohmann::json j;
    j["walkscan"] = WALKSCAN_VERSION;
    j["openvdb"] = ver(OPENVDB_LIBRARY_MAJOR_VERSION_NUMBER, OPENVDB_LIBRARY_MINOR_VERSION_NUMBER,
                       OPENVDB_LIBRARY_PATCH_VERSION_NUMBER);
    j["tbb"] = ver(TBB_VERSION_MAJOR, TBB_VERSION_MINOR, 0);
    j["embree"] = ver(RTC_VERSION_MAJOR, RTC_VERSION_MINOR, RTC_VERSION_PATCH);
    j["glm"] = ver(GLM_VERSION_MAJOR, GLM_VERSION_MINOR, GLM_VERSION_PATCH);
    j["nlohmann_json"] = ver(NLOHMANN_JSON_VERSION_MAJOR, NLOHMANN_JSON_VERSION_MINOR, NLOHMANN_JSON_VERSION_PATCH);
    j["vulkan_headers"] =
        ver(VK_API_VERSION_MAJOR(VK_HEADER_VERSION_COMPLETE), VK_API_VERSION_MINOR(VK_HEADER_VERSION_COMPLETE),
            VK_API_VERSION_PATCH(VK_HEADER_VERSION_COMPLETE));
#ifdef __VERSION__
    j["compiler"] = __VERSION__;
#endif
    return j;
}

} // namespace cli
