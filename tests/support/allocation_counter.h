#pragma once
/// @file
/// Counts heap allocations made while a ScopedAllocationCount is alive.
///
/// Linking allocation_counter.cc into a test program replaces the global
/// operator new/delete (every form) and interposes glibc's malloc family
/// (malloc, calloc, realloc, aligned_alloc, posix_memalign, memalign; they
/// forward to glibc's __libc_* entry points). Counting happens at the malloc
/// level, so it sees both C++ allocations (operator new calls malloc) and
/// Eigen's, which call std::malloc directly and would escape an operator new
/// counter. Link it only into the suites that need it: it is a whole-program
/// replacement, and glibc-specific.

#include <cstdint>

namespace boptgmm::testing {

/// Counts allocations on any thread from construction to destruction (or to
/// Stop()). Not nestable: at most one alive at a time.
class ScopedAllocationCount {
 public:
  ScopedAllocationCount();
  ~ScopedAllocationCount();
  ScopedAllocationCount(const ScopedAllocationCount&) = delete;
  ScopedAllocationCount& operator=(const ScopedAllocationCount&) = delete;

  /// Stops counting early; count() keeps the value reached.
  void Stop();
  /// Allocations (malloc-family calls, including those behind operator new)
  /// counted so far.
  std::int64_t count() const;

 private:
  bool active_ = true;
};

/// Keeps the compiler from proving a pointer unused (and so from eliding the
/// allocation that produced it).
void KeepAlive(const void* pointer);

}  // namespace boptgmm::testing
