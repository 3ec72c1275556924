// Included by src/parryd_main.cpp only (not a library member: defining malloc in libparryd.a
// would pull it into every test binary that links the library).
#include "daemon/alloc_guard.hpp"

#include <atomic>
#include <cerrno>
#include <cstddef>

// glibc's own entry points, so the interposer needs no dlsym (which itself allocates). Under
// AddressSanitizer or ThreadSanitizer (make test's build/asan and build/tsan) the sanitizer's
// allocator must serve every block, since its free() receives them: forward to its interceptors.
// The interposer itself stays uninstrumented: the sanitizer runtime calls malloc while it is
// still setting itself up (TSan crashed in its function-entry hook there).
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define PARRY_UNDERLYING(name) __interceptor_##name
#define PARRY_INTERPOSER __attribute__((no_sanitize("address", "thread", "undefined")))
#else
#define PARRY_UNDERLYING(name) __libc_##name
#define PARRY_INTERPOSER
#endif
extern "C" {
void* PARRY_UNDERLYING(malloc)(std::size_t size);
void* PARRY_UNDERLYING(calloc)(std::size_t count, std::size_t size);
void* PARRY_UNDERLYING(realloc)(void* pointer, std::size_t size);
void* PARRY_UNDERLYING(memalign)(std::size_t alignment, std::size_t size);
}

namespace {
thread_local bool t_in_loop = false;
std::atomic<std::uint64_t> g_loop_allocations{0};
PARRY_INTERPOSER inline void note() {
    if (t_in_loop) g_loop_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
PARRY_INTERPOSER void* malloc(std::size_t size) {
    note();
    return PARRY_UNDERLYING(malloc)(size);
}
PARRY_INTERPOSER void* calloc(std::size_t count, std::size_t size) {
    note();
    return PARRY_UNDERLYING(calloc)(count, size);
}
PARRY_INTERPOSER void* realloc(void* pointer, std::size_t size) {
    note();
    return PARRY_UNDERLYING(realloc)(pointer, size);
}
PARRY_INTERPOSER void* memalign(std::size_t alignment, std::size_t size) {
    note();
    return PARRY_UNDERLYING(memalign)(alignment, size);
}
PARRY_INTERPOSER void* aligned_alloc(std::size_t alignment, std::size_t size) {
    note();
    return PARRY_UNDERLYING(memalign)(alignment, size);
}
PARRY_INTERPOSER int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
    note();
    void* p = PARRY_UNDERLYING(memalign)(alignment, size);
    if (p == nullptr) return ENOMEM;
    *out = p;
    return 0;
}
}

namespace parry::daemon {
void alloc_guard_enter_loop() { t_in_loop = true; }
std::uint64_t alloc_guard_count() { return g_loop_allocations.load(std::memory_order_relaxed); }
bool alloc_guard_active() { return true; }
}  // namespace parry::daemon
