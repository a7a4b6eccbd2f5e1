#pragma once
// Counts global heap allocations (replacement operator new in allocation_counter.cpp), in the spirit of Drake's
// LimitMalloc: a per-sample control call must allocate nothing.
#include <cstddef>

namespace helitrack::test {

/// Number of calls to any global operator new since the program started.
std::size_t AllocationCount();

/// Allocations made while this object is alive.
class AllocationScope {
 public:
  AllocationScope() : start_(AllocationCount()) {}
  std::size_t Allocations() const { return AllocationCount() - start_; }

 private:
  std::size_t start_;
};

}  // namespace helitrack::test
