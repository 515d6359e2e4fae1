#pragma once
// Counts the allocations a piece of code makes on the calling thread: the test binary that links
// allocation_counter.cpp has every replaceable operator new counted while allocations_in runs.
// Other threads (the recorders' writers) may allocate meanwhile without being counted.
namespace hil::test {

void begin_counting_allocations() noexcept;
long end_counting_allocations() noexcept;  ///< the count since begin_counting_allocations()

template <typename F>
long allocations_in(F&& fn) {
  begin_counting_allocations();
  fn();
  return end_counting_allocations();
}

}  // namespace hil::test
