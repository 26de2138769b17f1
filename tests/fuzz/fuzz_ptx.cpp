// libFuzzer harness of the PTX reader: the input is a .ptx file, read as walkscan reads a scan (the format reader,
// then the shift to a local origin).
#include "io/scan_reader.h"

#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const auto path = fuzzsupport::writeScratch("input.ptx", data, size);
    host::ReadReport report;
    (void)host::readScan(path, &report);
    return 0;
}
