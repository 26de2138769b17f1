// libFuzzer harness of the E57 reader: the input is an .e57 file, read as walkscan reads a scan. Each input is read
// twice: as it is (most mutations then stop at a page's CRC-32C, which is the check under test), and with the CRC of
// every whole page recomputed, so that mutations reach the header, the XML section and the compressed vectors.
#include "io/e57_pages.h"
#include "io/scan_reader.h"

#include "fuzz_support.h"

#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    host::ReadReport report;
    (void)host::readScan(fuzzsupport::writeScratch("input.e57", data, size), &report);
    std::vector<uint8_t> fixed(data, data + size);
    for (size_t p = 0; p + 1024 <= fixed.size(); p += 1024) {
        const uint32_t c = host::e57::crc32c(&fixed[p], 1020);
        for (int k = 0; k < 4; ++k) fixed[p + 1020 + size_t(k)] = uint8_t(c >> (24 - 8 * k));
    }
    host::ReadReport fixedReport;
    (void)host::readScan(fuzzsupport::writeScratch("fixed.e57", fixed.data(), fixed.size()), &fixedReport);
    return 0;
}
