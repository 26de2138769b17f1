#pragma once
// The page layer of E57 files (ASTM E2807, internal to host/io): a file is pages of 1024 bytes, 1020 bytes of data
// followed by the CRC-32C of those bytes (stored big-endian). Offsets come in two kinds: physical (bytes from the
// start of the file, CRCs included) and logical (bytes of data only, CRCs skipped).
//
// E57PageReader reads logical bytes through a window of whole pages and checks the CRC of every page it loads, so a
// file is never held in memory whole and a corrupt page is an error naming the page. E57PageWriter writes logical
// bytes and appends each page's CRC as the page fills.

#include "core/result.h"

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace host::e57 {

constexpr uint64_t PAGE_SIZE = 1024;    ///< physical bytes per page
constexpr uint64_t PAGE_DATA = 1020;    ///< logical bytes per page (the rest is the CRC)
constexpr size_t FILE_HEADER_SIZE = 48; ///< the file header at logical offset 0

/// CRC-32C (Castagnoli, reflected, initial and final value 0xFFFFFFFF) of `n` bytes.
uint32_t crc32c(const uint8_t* data, size_t n);

inline uint64_t physicalToLogical(uint64_t physical) {
    return physical / PAGE_SIZE * PAGE_DATA + physical % PAGE_SIZE;
}
inline uint64_t logicalToPhysical(uint64_t logical) {
    return logical / PAGE_DATA * PAGE_SIZE + logical % PAGE_DATA;
}

/// The 48-byte file header.
struct FileHeader {
    uint32_t versionMajor = 1;
    uint32_t versionMinor = 0;
    uint64_t filePhysicalLength = 0;
    uint64_t xmlPhysicalOffset = 0;
    uint64_t xmlLogicalLength = 0;
    uint64_t pageSize = PAGE_SIZE;
};

class E57PageReader {
  public:
    /// Opens `path`, checks the signature, the header and that the file is whole pages of the stated length.
    /// Errors (BadInput) name the file.
    static Result<std::unique_ptr<E57PageReader>> open(const std::filesystem::path& path);
    ~E57PageReader();
    E57PageReader(const E57PageReader&) = delete;
    E57PageReader& operator=(const E57PageReader&) = delete;

    const FileHeader& header() const { return m_header; }
    const std::string& file() const { return m_file; }
    uint64_t logicalLength() const { return m_logicalLength; }

    /// Copies `n` logical bytes from `logical` into `out`, loading (and checking) pages as needed. Reading past the
    /// end of the file or a page with a bad CRC is BadInput naming the file and the page.
    Status read(uint64_t logical, void* out, size_t n);

  private:
    E57PageReader() = default;
    Status loadWindow(uint64_t firstPage);

    std::string m_file;
    std::FILE* m_fp = nullptr;
    FileHeader m_header;
    uint64_t m_pages = 0;
    uint64_t m_logicalLength = 0;
    std::vector<uint8_t> m_window; ///< logical bytes of pages [m_windowFirst, m_windowFirst + m_windowPages)
    std::vector<uint8_t> m_raw;    ///< physical bytes as read
    uint64_t m_windowFirst = 0;
    uint64_t m_windowPages = 0;
};

class E57PageWriter {
  public:
    /// Creates (truncates) `path`; the file header is written by finish(), into page 0.
    static Result<std::unique_ptr<E57PageWriter>> create(const std::filesystem::path& path);
    ~E57PageWriter();
    E57PageWriter(const E57PageWriter&) = delete;
    E57PageWriter& operator=(const E57PageWriter&) = delete;

    uint64_t logicalPosition() const { return m_logical; }
    /// Appends logical bytes.
    Status write(const void* data, size_t n);
    /// Appends zero bytes until the logical position is a multiple of `alignment`.
    Status align(size_t alignment);
    /// Overwrites bytes already written (reading back, changing and re-checksumming the pages they lie in).
    Status patch(uint64_t logical, const void* data, size_t n);
    /// Pads the last page, writes the header into page 0 and closes the file.
    Status finish(const FileHeader& header);
    const std::string& file() const { return m_file; }

  private:
    E57PageWriter() = default;
    Status flushPage();

    std::string m_file;
    std::FILE* m_fp = nullptr;
    uint64_t m_logical = 0;
    std::vector<uint8_t> m_page; ///< the page being filled: PAGE_SIZE bytes, the logical ones first
    uint64_t m_pageIndex = 0;    ///< index of m_page
    bool m_finished = false;
};

} // namespace host::e57
