// E57 pages: CRC-32C, the checked page reader and the page writer.
#include "io/e57_pages.h"

#include <algorithm>
#include <array>
#include <cstring>

#if defined(__x86_64__)
#include <nmmintrin.h>
#endif

namespace host::e57 {

namespace {

constexpr size_t WINDOW_PAGES = 64; // 64 KiB read at a time: one data packet's worth

const std::array<uint32_t, 256>& crcTable() {
    static const std::array<uint32_t, 256> table = [] {
        std::array<uint32_t, 256> t{};
        for (uint32_t i = 0; i < 256; ++i) {
            uint32_t c = i;
            for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
            t[i] = c;
        }
        return t;
    }();
    return table;
}

uint32_t crc32cTable(const uint8_t* p, size_t n) {
    const auto& t = crcTable();
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) c = t[(c ^ p[i]) & 0xFF] ^ (c >> 8);
    return c ^ 0xFFFFFFFFu;
}

#if defined(__x86_64__)
// The SSE4.2 CRC32 instruction computes exactly CRC-32C; 8 bytes per instruction keeps page checks far below the
// cost of decoding the points they hold.
__attribute__((target("sse4.2"))) uint32_t crc32cHardware(const uint8_t* p, size_t n) {
    uint64_t c = 0xFFFFFFFFu;
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        uint64_t v;
        std::memcpy(&v, p + i, 8);
        c = _mm_crc32_u64(c, v);
    }
    uint32_t c32 = static_cast<uint32_t>(c);
    for (; i < n; ++i) c32 = _mm_crc32_u8(c32, p[i]);
    return c32 ^ 0xFFFFFFFFu;
}
#endif

uint32_t loadBigEndian32(const uint8_t* p) {
    return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}

void storeBigEndian32(uint8_t* p, uint32_t v) {
    p[0] = uint8_t(v >> 24);
    p[1] = uint8_t(v >> 16);
    p[2] = uint8_t(v >> 8);
    p[3] = uint8_t(v);
}

template <class T> T loadLittle(const uint8_t* p) {
    T v = 0;
    for (size_t i = 0; i < sizeof(T); ++i) v |= T(p[i]) << (8 * i);
    return v;
}

template <class T> void storeLittle(uint8_t* p, T v) {
    for (size_t i = 0; i < sizeof(T); ++i) p[i] = uint8_t(v >> (8 * i));
}

std::string pageWhere(uint64_t page) {
    return "page " + std::to_string(page) + " (bytes " + std::to_string(page * PAGE_SIZE) + "-" +
           std::to_string(page * PAGE_SIZE + PAGE_SIZE - 1) + ")";
}

} // namespace

uint32_t crc32c(const uint8_t* data, size_t n) {
#if defined(__x86_64__)
    static const bool hardware = __builtin_cpu_supports("sse4.2");
    if (hardware) return crc32cHardware(data, n);
#endif
    return crc32cTable(data, n);
}

// ---- reader ------------------------------------------------------------------------------------------------------

E57PageReader::~E57PageReader() {
    if (m_fp) std::fclose(m_fp);
}

Result<std::unique_ptr<E57PageReader>> E57PageReader::open(const std::filesystem::path& path) {
    const std::string file = path.string();
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) return Error::badInput(file + ": is a folder, not a file");
    if (!std::filesystem::is_regular_file(path, ec)) return Error::badInput(file + ": no such file");
    const uint64_t size = std::filesystem::file_size(path, ec);
    if (ec) return Error::runtime(file + ": cannot read its size: " + ec.message());
    std::unique_ptr<E57PageReader> r(new E57PageReader);
    r->m_file = file;
    r->m_fp = std::fopen(file.c_str(), "rb");
    if (!r->m_fp) return Error::badInput(file + ": cannot open");
    uint8_t head[FILE_HEADER_SIZE] = {};
    const size_t got = std::fread(head, 1, sizeof head, r->m_fp);
    if (got < 8 || std::memcmp(head, "ASTM-E57", 8) != 0)
        return Error::badInput(file + ": not an E57 file (no 'ASTM-E57' signature at its start)");
    if (size < PAGE_SIZE || got < FILE_HEADER_SIZE)
        return Error::badInput(file + ": too short for an E57 file (" + std::to_string(size) +
                               " bytes; the first page alone is 1024)");
    FileHeader& h = r->m_header;
    h.versionMajor = loadLittle<uint32_t>(head + 8);
    h.versionMinor = loadLittle<uint32_t>(head + 12);
    h.filePhysicalLength = loadLittle<uint64_t>(head + 16);
    h.xmlPhysicalOffset = loadLittle<uint64_t>(head + 24);
    h.xmlLogicalLength = loadLittle<uint64_t>(head + 32);
    h.pageSize = loadLittle<uint64_t>(head + 40);
    if (h.pageSize != PAGE_SIZE)
        return Error::badInput(file + ": E57 page size " + std::to_string(h.pageSize) + " (only 1024 exists)");
    if (h.versionMajor != 1)
        return Error::badInput(file + ": E57 version " + std::to_string(h.versionMajor) + "." +
                               std::to_string(h.versionMinor) + " is not supported (1.x is)");
    if (h.filePhysicalLength != size)
        return Error::badInput(file + ": the header says the file is " + std::to_string(h.filePhysicalLength) +
                               " bytes, but it is " + std::to_string(size) + " (truncated or appended to)");
    if (size % PAGE_SIZE != 0)
        return Error::badInput(file + ": " + std::to_string(size) + " bytes is not a whole number of 1024-byte pages");
    r->m_pages = size / PAGE_SIZE;
    r->m_logicalLength = r->m_pages * PAGE_DATA;
    // Page 0 holds the header: check its CRC before the header's offsets are trusted.
    WS_TRY(r->loadWindow(0));
    return r;
}

Status E57PageReader::loadWindow(uint64_t firstPage) {
    const uint64_t count = std::min<uint64_t>(WINDOW_PAGES, m_pages - firstPage);
    m_raw.resize(count * PAGE_SIZE);
    m_window.resize(count * PAGE_DATA);
    m_windowPages = 0; // invalid until every page is checked
    if (std::fseek(m_fp, static_cast<long>(firstPage * PAGE_SIZE), SEEK_SET) != 0 ||
        std::fread(m_raw.data(), 1, m_raw.size(), m_fp) != m_raw.size())
        return Error::badInput(m_file + ": cannot read " + pageWhere(firstPage) + " (file truncated while reading?)");
    for (uint64_t k = 0; k < count; ++k) {
        const uint8_t* page = m_raw.data() + k * PAGE_SIZE;
        const uint32_t stored = loadBigEndian32(page + PAGE_DATA);
        const uint32_t computed = crc32c(page, PAGE_DATA);
        if (stored != computed) {
            char buf[96];
            std::snprintf(buf, sizeof buf, ": bad CRC-32C (stored %08x, computed %08x): the file is corrupt", stored,
                          computed);
            return Error::badInput(m_file + ": " + pageWhere(firstPage + k) + buf);
        }
        std::memcpy(m_window.data() + k * PAGE_DATA, page, PAGE_DATA);
    }
    m_windowFirst = firstPage;
    m_windowPages = count;
    return Ok{};
}

Status E57PageReader::read(uint64_t logical, void* out, size_t n) {
    auto* dst = static_cast<uint8_t*>(out);
    if (logical > m_logicalLength || n > m_logicalLength - logical)
        return Error::badInput(m_file + ": a read of " + std::to_string(n) + " bytes at logical offset " +
                               std::to_string(logical) + " runs past the end of the file (" +
                               std::to_string(m_logicalLength) + " logical bytes)");
    while (n > 0) {
        const uint64_t page = logical / PAGE_DATA;
        if (page < m_windowFirst || page >= m_windowFirst + m_windowPages) WS_TRY(loadWindow(page));
        const uint64_t at = logical - m_windowFirst * PAGE_DATA;
        const size_t take = static_cast<size_t>(std::min<uint64_t>(n, m_window.size() - at));
        std::memcpy(dst, m_window.data() + at, take);
        dst += take;
        logical += take;
        n -= take;
    }
    return Ok{};
}

// ---- writer ------------------------------------------------------------------------------------------------------

E57PageWriter::~E57PageWriter() {
    if (m_fp) std::fclose(m_fp);
}

Result<std::unique_ptr<E57PageWriter>> E57PageWriter::create(const std::filesystem::path& path) {
    std::unique_ptr<E57PageWriter> w(new E57PageWriter);
    w->m_file = path.string();
    w->m_fp = std::fopen(w->m_file.c_str(), "w+b");
    if (!w->m_fp) return Error::runtime(w->m_file + ": cannot open for writing");
    w->m_page.assign(PAGE_SIZE, 0);
    // The header's place: zeros until finish() writes it.
    const uint8_t zeros[FILE_HEADER_SIZE] = {};
    WS_TRY(w->write(zeros, sizeof zeros));
    return w;
}

Status E57PageWriter::flushPage() {
    storeBigEndian32(m_page.data() + PAGE_DATA, crc32c(m_page.data(), PAGE_DATA));
    if (std::fwrite(m_page.data(), 1, PAGE_SIZE, m_fp) != PAGE_SIZE)
        return Error::runtime(m_file + ": write failed (disk full?)");
    std::fill(m_page.begin(), m_page.end(), uint8_t(0));
    ++m_pageIndex;
    return Ok{};
}

Status E57PageWriter::write(const void* data, size_t n) {
    const auto* src = static_cast<const uint8_t*>(data);
    while (n > 0) {
        const size_t at = static_cast<size_t>(m_logical % PAGE_DATA);
        const size_t take = std::min<size_t>(n, PAGE_DATA - at);
        std::memcpy(m_page.data() + at, src, take);
        src += take;
        n -= take;
        m_logical += take;
        if (m_logical % PAGE_DATA == 0) WS_TRY(flushPage());
    }
    return Ok{};
}

Status E57PageWriter::align(size_t alignment) {
    const uint8_t zeros[16] = {};
    while (m_logical % alignment != 0) WS_TRY(write(zeros, std::min<size_t>(16, alignment - m_logical % alignment)));
    return Ok{};
}

Status E57PageWriter::patch(uint64_t logical, const void* data, size_t n) {
    const auto* src = static_cast<const uint8_t*>(data);
    if (logical + n > m_logical) return Error::runtime(m_file + ": patch beyond the bytes written");
    std::vector<uint8_t> page(PAGE_SIZE);
    while (n > 0) {
        const uint64_t index = logical / PAGE_DATA;
        const size_t at = static_cast<size_t>(logical % PAGE_DATA);
        const size_t take = std::min<size_t>(n, PAGE_DATA - at);
        if (index == m_pageIndex) {
            std::memcpy(m_page.data() + at, src, take);
        } else {
            // A page already on disk: read it back, change it, checksum it again.
            if (std::fflush(m_fp) != 0 || std::fseek(m_fp, static_cast<long>(index * PAGE_SIZE), SEEK_SET) != 0 ||
                std::fread(page.data(), 1, PAGE_SIZE, m_fp) != PAGE_SIZE)
                return Error::runtime(m_file + ": cannot read back page " + std::to_string(index));
            std::memcpy(page.data() + at, src, take);
            storeBigEndian32(page.data() + PAGE_DATA, crc32c(page.data(), PAGE_DATA));
            if (std::fseek(m_fp, static_cast<long>(index * PAGE_SIZE), SEEK_SET) != 0 ||
                std::fwrite(page.data(), 1, PAGE_SIZE, m_fp) != PAGE_SIZE || std::fseek(m_fp, 0, SEEK_END) != 0)
                return Error::runtime(m_file + ": cannot rewrite page " + std::to_string(index));
        }
        src += take;
        n -= take;
        logical += take;
    }
    return Ok{};
}

Status E57PageWriter::finish(const FileHeader& header) {
    if (m_finished) return Error::runtime(m_file + ": finished twice");
    if (m_logical % PAGE_DATA != 0) WS_TRY(flushPage()); // the last page, padded with zeros
    FileHeader h = header;
    h.filePhysicalLength = m_pageIndex * PAGE_SIZE;
    h.pageSize = PAGE_SIZE;
    uint8_t head[FILE_HEADER_SIZE] = {};
    std::memcpy(head, "ASTM-E57", 8);
    storeLittle<uint32_t>(head + 8, h.versionMajor);
    storeLittle<uint32_t>(head + 12, h.versionMinor);
    storeLittle<uint64_t>(head + 16, h.filePhysicalLength);
    storeLittle<uint64_t>(head + 24, h.xmlPhysicalOffset);
    storeLittle<uint64_t>(head + 32, h.xmlLogicalLength);
    storeLittle<uint64_t>(head + 40, h.pageSize);
    WS_TRY(patch(0, head, sizeof head));
    m_finished = true;
    const bool ok = std::fflush(m_fp) == 0;
    std::fclose(m_fp);
    m_fp = nullptr;
    if (!ok) return Error::runtime(m_file + ": write failed (disk full?)");
    return Ok{};
}

} // namespace host::e57
