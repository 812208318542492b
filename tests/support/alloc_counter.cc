// Interposes the heap entry points of this test binary and counts them.
//
// Without ASan: malloc & co. are defined here and forward to glibc's __libc_* entry points,
// so every call from any library (libstdc++, Eigen, ...) in this process is counted.
// With ASan: the sanitizer runtime owns malloc; its allocator hooks count the same calls.
// operator new/delete are replaced in both cases (a replaceable function by the standard).
#include "alloc_counter.h"

#include <stdlib.h>

#include <atomic>
#include <new>

namespace {

std::atomic<uint64_t> g_allocations{0};
std::atomic<uint64_t> g_deallocations{0};

void count_allocation() { g_allocations.fetch_add(1, std::memory_order_relaxed); }
void count_deallocation(const void* p) {
  if (p != nullptr) g_deallocations.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

#if defined(__SANITIZE_ADDRESS__)
#define XD_ALLOC_COUNTER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define XD_ALLOC_COUNTER_ASAN 1
#endif
#endif

#if defined(XD_ALLOC_COUNTER_ASAN)
// Declared here: GCC's packages do not ship <sanitizer/allocator_interface.h>.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, size_t),
                                                         void (*free_hook)(const volatile void*));

namespace {
void on_malloc(const volatile void*, size_t) { count_allocation(); }
void on_free(const volatile void* p) { count_deallocation(const_cast<const void*>(p)); }
struct InstallHooks {
  InstallHooks() { __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free); }
} g_install_hooks;
}  // namespace
#else

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);

void* malloc(size_t size) {
  count_allocation();
  return __libc_malloc(size);
}
void* calloc(size_t count, size_t size) {
  count_allocation();
  return __libc_calloc(count, size);
}
void* realloc(void* p, size_t size) {
  count_allocation();
  return __libc_realloc(p, size);
}
void free(void* p) {
  count_deallocation(p);
  __libc_free(p);
}
void* aligned_alloc(size_t alignment, size_t size) {
  count_allocation();
  return __libc_memalign(alignment, size);
}
void* memalign(size_t alignment, size_t size) {
  count_allocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, size_t alignment, size_t size) {
  count_allocation();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}  // extern "C"
#endif

// operator new/delete forward to malloc/free, so they are counted exactly once either way.
void* operator new(size_t size) {
  void* p = malloc(size == 0 ? 1 : size);
  if (p == nullptr) abort();
  return p;
}
void* operator new[](size_t size) { return operator new(size); }
void* operator new(size_t size, const std::nothrow_t&) noexcept { return malloc(size == 0 ? 1 : size); }
void* operator new[](size_t size, const std::nothrow_t&) noexcept { return malloc(size == 0 ? 1 : size); }
void* operator new(size_t size, std::align_val_t align) {
  void* p = nullptr;
  if (posix_memalign(&p, static_cast<size_t>(align), size == 0 ? 1 : size) != 0) abort();
  return p;
}
void* operator new[](size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p) noexcept { free(p); }
void operator delete[](void* p) noexcept { free(p); }
void operator delete(void* p, size_t) noexcept { free(p); }
void operator delete[](void* p, size_t) noexcept { free(p); }
void operator delete(void* p, std::align_val_t) noexcept { free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { free(p); }
void operator delete(void* p, size_t, std::align_val_t) noexcept { free(p); }
void operator delete[](void* p, size_t, std::align_val_t) noexcept { free(p); }

namespace xd::test {

AllocCounter::AllocCounter()
    : allocations_at_start_(g_allocations.load()), deallocations_at_start_(g_deallocations.load()) {}
AllocCounter::~AllocCounter() = default;
uint64_t AllocCounter::allocations() const { return g_allocations.load() - allocations_at_start_; }
uint64_t AllocCounter::deallocations() const { return g_deallocations.load() - deallocations_at_start_; }

}  // namespace xd::test
