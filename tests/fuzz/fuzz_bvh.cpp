// libFuzzer harness of the BVH reader: the input is BVH text, parsed with the default configuration and with the up
// axis found from the skeleton (a second code path over the parsed hierarchy).
#include "io/bvh_reader.h"

#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    (void)host::parseBvh(text, "fuzz.bvh");
    host::BvhReadConfig cfg;
    cfg.upAxis = host::BvhUpAxis::Auto;
    cfg.dropCalibrationFrame = false;
    (void)host::parseBvh(text, "fuzz.bvh", cfg);
    return 0;
}
