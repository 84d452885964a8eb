// Included by relative path so that the benchmark program can compile this
// file too.
#include "allocation_counter.h"

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

// glibc's own allocator entry points, which an interposed malloc forwards to.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* pointer, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* pointer);
}

namespace boptgmm::testing {
namespace {

// Plain globals with constant initialisation: the allocator can run before
// any dynamic initialiser.
std::atomic<bool> g_counting{false};
std::atomic<std::int64_t> g_count{0};

void Count() {
  if (g_counting.load(std::memory_order_relaxed)) g_count.fetch_add(1, std::memory_order_relaxed);
}

#if !defined(BOPTGMM_SANITIZE)
void* NewOrThrow(std::size_t size) {
  // malloc(0) may return nullptr; operator new must return a unique pointer.
  void* pointer = std::malloc(size == 0 ? 1 : size);
  if (pointer == nullptr) throw std::bad_alloc();
  return pointer;
}

void* NewAlignedOrThrow(std::size_t size, std::align_val_t alignment) {
  void* pointer = nullptr;
  if (posix_memalign(&pointer, static_cast<std::size_t>(alignment), size == 0 ? 1 : size) != 0) {
    throw std::bad_alloc();
  }
  return pointer;
}
#endif

}  // namespace

ScopedAllocationCount::ScopedAllocationCount() {
  g_count.store(0);
  g_counting.store(true);
}

ScopedAllocationCount::~ScopedAllocationCount() { Stop(); }

void ScopedAllocationCount::Stop() {
  if (active_) g_counting.store(false);
  active_ = false;
}

std::int64_t ScopedAllocationCount::count() const { return g_count.load(); }

void KeepAlive(const void* pointer) {
  // An empty asm that claims to read the pointer and clobber memory.
  asm volatile("" : : "g"(pointer) : "memory");
}

}  // namespace boptgmm::testing

#if defined(BOPTGMM_SANITIZE)
// Under AddressSanitizer the allocator belongs to the sanitizer runtime, and
// replacing malloc crashes its start-up; it reports every allocation (the
// malloc family and operator new alike) to a hook instead.
// Declared here: GCC ships the runtime (libasan) but not its headers.
extern "C" int __sanitizer_install_malloc_and_free_hooks(
    void (*malloc_hook)(const volatile void*, std::size_t),
    void (*free_hook)(const volatile void*));

namespace {
void OnAllocation(const volatile void* /*pointer*/, std::size_t /*size*/) {
  boptgmm::testing::Count();
}
void OnRelease(const volatile void* /*pointer*/) {}
[[maybe_unused]] const int g_hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(OnAllocation, OnRelease);
}  // namespace

#else
// The malloc family (glibc supports replacing it in the executable). glibc
// declares these noexcept in C++, so the definitions must say so too.
extern "C" {
void* malloc(std::size_t size) noexcept {
  boptgmm::testing::Count();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  boptgmm::testing::Count();
  return __libc_calloc(count, size);
}
void* realloc(void* pointer, std::size_t size) noexcept {
  boptgmm::testing::Count();
  return __libc_realloc(pointer, size);
}
void free(void* pointer) noexcept { __libc_free(pointer); }
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  boptgmm::testing::Count();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  boptgmm::testing::Count();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** result, std::size_t alignment, std::size_t size) noexcept {
  // A power of two and a multiple of sizeof(void*), as POSIX requires.
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  boptgmm::testing::Count();
  void* pointer = __libc_memalign(alignment, size);
  if (pointer == nullptr) return ENOMEM;
  *result = pointer;
  return 0;
}
}

using boptgmm::testing::NewAlignedOrThrow;
using boptgmm::testing::NewOrThrow;

void* operator new(std::size_t size) { return NewOrThrow(size); }
void* operator new[](std::size_t size) { return NewOrThrow(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new(std::size_t size, std::align_val_t alignment) {
  return NewAlignedOrThrow(size, alignment);
}
void* operator new[](std::size_t size, std::align_val_t alignment) {
  return NewAlignedOrThrow(size, alignment);
}
void* operator new(std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  void* pointer = nullptr;
  return posix_memalign(&pointer, static_cast<std::size_t>(alignment), size == 0 ? 1 : size) == 0
             ? pointer
             : nullptr;
}
void* operator new[](std::size_t size, std::align_val_t alignment,
                     const std::nothrow_t&) noexcept {
  void* pointer = nullptr;
  return posix_memalign(&pointer, static_cast<std::size_t>(alignment), size == 0 ? 1 : size) == 0
             ? pointer
             : nullptr;
}

void operator delete(void* pointer) noexcept { std::free(pointer); }
void operator delete[](void* pointer) noexcept { std::free(pointer); }
void operator delete(void* pointer, std::size_t) noexcept { std::free(pointer); }
void operator delete[](void* pointer, std::size_t) noexcept { std::free(pointer); }
void operator delete(void* pointer, const std::nothrow_t&) noexcept { std::free(pointer); }
void operator delete[](void* pointer, const std::nothrow_t&) noexcept { std::free(pointer); }
void operator delete(void* pointer, std::align_val_t) noexcept { std::free(pointer); }
void operator delete[](void* pointer, std::align_val_t) noexcept { std::free(pointer); }
void operator delete(void* pointer, std::size_t, std::align_val_t) noexcept { std::free(pointer); }
void operator delete[](void* pointer, std::size_t, std::align_val_t) noexcept {
  std::free(pointer);
}
void operator delete(void* pointer, std::align_val_t, const std::nothrow_t&) noexcept {
  std::free(pointer);
}
void operator delete[](void* pointer, std::align_val_t, const std::nothrow_t&) noexcept {
  std::free(pointer);
}

#endif  // BOPTGMM_SANITIZE
