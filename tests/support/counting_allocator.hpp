#pragma once
// A heap-allocation counter for tests that prove a code path does not allocate. The executable
// that uses it links tests/support/counting_allocator.cpp (the CMake object library
// otsimu_test_counting_allocator), which replaces every form of the global operator new and
// delete: plain, array, nothrow, aligned, and sized. Replacing only some of them makes
// AddressSanitizer report an alloc-dealloc mismatch.
//
//   otsimu::testing::AllocationCounter count;   // starts counting
//   ... code under test ...
//   CHECK(count.stop() == 0);                   // allocations since construction
#include <cstdint>

namespace otsimu::testing {

// Allocations counted so far (all threads) and whether counting is on.
std::int64_t allocations_counted();
void set_allocation_counting(bool on);
void reset_allocation_count();

// Counts from construction until stop() (or destruction). Not nestable.
class AllocationCounter {
 public:
  AllocationCounter() {
    reset_allocation_count();
    set_allocation_counting(true);
  }
  ~AllocationCounter() { set_allocation_counting(false); }
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  // Stops counting; returns the number of allocations since construction.
  std::int64_t stop() {
    set_allocation_counting(false);
    return allocations_counted();
  }
};

}  // namespace otsimu::testing
