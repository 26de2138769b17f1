// The walkscan program's operator new: large blocks (8 MB and up: the per-point arrays of a scan, the model's tables)
// are asked for in transparent huge pages, the rest as usual. On a virtual machine each first touch of a 4 KB page is
// a trap to the hypervisor: `walkscan model` on the 7M-point office touched ~850 MB in 217,000 page faults, and at
// 10-25 µs each under load they cost more than all its arithmetic; in 2 MB pages they are a few hundred.
// A few large blocks are kept after delete for the next large new they fit (up to 1.5 times its size): the kernel
// zeroes every fresh page, and at 30 M points that zeroing (the scan's doubles freed, the grid's scratch asked for
// next) was 40 % of the CPU time. The kept blocks are let go whenever a large new finds none that fits, so they never
// add to the memory a stage asks for at once; out of core (--max-memory, whose budget counts what the stages hold),
// none are kept (cli::keepLargeBlocks).
// Every block still comes from malloc and goes back through free, so new and delete stay one matched pair.
// Sanitized builds keep their runtime's own operator new (it tracks new/delete pairs itself).
#include "stages.h"

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <mutex>
#include <new>

#include <malloc.h>
#include <sys/mman.h>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define WALKSCAN_OWN_NEW 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define WALKSCAN_OWN_NEW 0
#endif
#endif
#ifndef WALKSCAN_OWN_NEW
#define WALKSCAN_OWN_NEW 1
#endif

#if WALKSCAN_OWN_NEW && defined(MADV_HUGEPAGE)

namespace {

constexpr std::size_t HUGE_PAGE = std::size_t(2) << 20;
constexpr std::size_t LARGE = 4 * HUGE_PAGE;
constexpr std::size_t KEPT_BLOCKS = 8;
constexpr std::size_t KEPT_BYTES = std::size_t(2) << 30;

struct Kept {
    void* p;
    std::size_t size;
};
struct KeptBlocks {
    std::mutex mutex;
    Kept blocks[KEPT_BLOCKS];
    std::size_t count = 0, bytes = 0;
};
std::atomic<bool> keepBlocks{true};

KeptBlocks& kept() {
    static KeptBlocks* k = new (std::malloc(sizeof(KeptBlocks))) KeptBlocks; // never destroyed: used until exit
    return *k;
}

void* allocate(std::size_t n) noexcept {
    if (n >= LARGE) {
        const std::size_t rounded = (n + HUGE_PAGE - 1) / HUGE_PAGE * HUGE_PAGE;
        void* stale[KEPT_BLOCKS];
        std::size_t releaseCount = 0;
        {
            KeptBlocks& k = kept();
            std::lock_guard lock(k.mutex);
            std::size_t best = k.count;
            for (std::size_t i = 0; i < k.count; ++i)
                if (k.blocks[i].size >= rounded && k.blocks[i].size <= rounded + rounded / 2 &&
                    (best == k.count || k.blocks[i].size < k.blocks[best].size))
                    best = i;
            if (best < k.count) {
                void* p = k.blocks[best].p;
                k.bytes -= k.blocks[best].size;
                k.blocks[best] = k.blocks[--k.count];
                return p;
            }
            for (std::size_t i = 0; i < k.count; ++i) stale[releaseCount++] = k.blocks[i].p;
            k.count = k.bytes = 0;
        }
        for (std::size_t i = 0; i < releaseCount; ++i) std::free(stale[i]);
        if (void* p = std::aligned_alloc(HUGE_PAGE, rounded)) {
            madvise(p, rounded, MADV_HUGEPAGE); // advice only
            return p;
        }
    }
    return std::malloc(n ? n : 1);
}

void release(void* p) noexcept {
    if (!p) return;
    const std::size_t size = malloc_usable_size(p);
    if (size >= LARGE && keepBlocks.load(std::memory_order_relaxed)) {
        KeptBlocks& k = kept();
        std::lock_guard lock(k.mutex);
        if (k.count < KEPT_BLOCKS && k.bytes + size <= KEPT_BYTES) {
            k.blocks[k.count++] = {p, size};
            k.bytes += size;
            return;
        }
    }
    std::free(p);
}

void* allocateOrThrow(std::size_t n) {
    for (;;) {
        if (void* p = allocate(n)) return p;
        std::new_handler h = std::get_new_handler();
        if (!h) throw std::bad_alloc();
        h();
    }
}

} // namespace

void cli::keepLargeBlocks(bool on) noexcept {
    keepBlocks = on;
    if (on) return;
    KeptBlocks& k = kept();
    std::lock_guard lock(k.mutex);
    for (std::size_t i = 0; i < k.count; ++i) std::free(k.blocks[i].p);
    k.count = k.bytes = 0;
}

void* operator new(std::size_t n) {
    return allocateOrThrow(n);
}
void* operator new[](std::size_t n) {
    return allocateOrThrow(n);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
    return allocate(n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
    return allocate(n);
}
void operator delete(void* p) noexcept {
    release(p);
}
void operator delete[](void* p) noexcept {
    release(p);
}
void operator delete(void* p, std::size_t) noexcept {
    release(p);
}
void operator delete[](void* p, std::size_t) noexcept {
    release(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
    release(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
    release(p);
}

#else

void cli::keepLargeBlocks(bool) noexcept {}

#endif
