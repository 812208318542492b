// Counts heap calls made by this test process, to prove that real-time calls allocate nothing.
//
// malloc/calloc/realloc/free/aligned_alloc/posix_memalign and every operator new/delete are
// interposed in the test binary (see alloc_counter.cc). Under AddressSanitizer, which owns
// malloc itself, the C functions are counted through the sanitizer allocator hooks instead.
//
// Use: AllocCounter counter; <real-time calls>; EXPECT_EQ(counter.allocations(), 0u);
// Counting is per process and not thread-aware: keep other threads idle inside the scope.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace xd::test {

class AllocCounter {
 public:
  AllocCounter();
  ~AllocCounter();
  AllocCounter(const AllocCounter&) = delete;
  AllocCounter& operator=(const AllocCounter&) = delete;

  // Calls that obtain memory (malloc, calloc, realloc, aligned_alloc, posix_memalign, new).
  uint64_t allocations() const;
  // Calls that give memory back (free with a non-null pointer, delete).
  uint64_t deallocations() const;

 private:
  uint64_t allocations_at_start_;
  uint64_t deallocations_at_start_;
};

}  // namespace xd::test
