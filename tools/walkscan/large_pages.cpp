// The walkscan program's operator new: large blocks (8 MB and up: the per-point arrays of a scan, the model's tables)
// are asked for in transparent huge pages, the rest as usual. On a virtual machine each first touch of a 4 KB page is
// a trap to the hypervisor: `walkscan model` on the 7M-point office touched ~850 MB in 217,000 page faults, and at
// 10-25 µs each under load they cost more than all its arithmetic (read 3.8 s, grid 1.5 s, of an 11.4 s run); in 2 MB
// pages they are a few hundred. The kernel grants the advice or ignores it (4 KB pages then); nothing else changes.
// Every block still comes from malloc and goes back through free, so new and delete stay one matched pair.
// Sanitized builds keep their runtime's own operator new (it tracks new/delete pairs itself).
#include <cstddef>
#include <cstdlib>
#include <new>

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

void* allocate(std::size_t n) noexcept {
    if (n >= LARGE) {
        const std::size_t rounded = (n + HUGE_PAGE - 1) / HUGE_PAGE * HUGE_PAGE;
        if (void* p = std::aligned_alloc(HUGE_PAGE, rounded)) {
            madvise(p, rounded, MADV_HUGEPAGE); // advice only
            return p;
        }
    }
    return std::malloc(n ? n : 1);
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
    std::free(p);
}
void operator delete[](void* p) noexcept {
    std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
    std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
    std::free(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
    std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
    std::free(p);
}

#endif
