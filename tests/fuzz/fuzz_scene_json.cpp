// libFuzzer harness of the scene file reader (walkscan scene FILE.json): the input is a scene file, read as
// loadSceneFile reads one (parse, then the range and reference checks).
#include "scenes/scene.h"

#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const auto path = fuzzsupport::writeScratch("scene.json", data, size);
    (void)scenes::loadSceneFile(path);
    return 0;
}
