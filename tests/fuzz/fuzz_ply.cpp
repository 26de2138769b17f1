// libFuzzer harness of the PLY reader: the input is a .ply file, read as walkscan reads a scan (the format reader,
// then the shift to a local origin that drops non-finite points).
#include "io/scan_reader.h"

#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const auto path = fuzzsupport::writeScratch("input.ply", data, size);
    host::ReadReport report;
    (void)host::readScan(path, &report);
    return 0;
}
