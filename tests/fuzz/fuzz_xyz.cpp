// libFuzzer harness of the text point readers: the input is read as an .xyz and as a .pts file (the PTS form has a
// leading point count), each as walkscan reads a scan (the reader, then the shift to a local origin).
#include "io/scan_reader.h"

#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    for (const char* name : {"input.xyz", "input.pts"}) {
        const auto path = fuzzsupport::writeScratch(name, data, size);
        host::ReadReport report;
        (void)host::readScan(path, &report);
    }
    return 0;
}
