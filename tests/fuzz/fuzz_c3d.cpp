// libFuzzer harness of the C3D reader: the input is a C3D file's bytes.
#include "io/c3d_reader.h"

#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::vector<uint8_t> bytes(data, data + size);
    (void)host::parseC3d(bytes, "fuzz.c3d");
    return 0;
}
