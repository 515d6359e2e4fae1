#pragma once
// Counts the allocations a piece of code makes on the calling thread: a binary that links
// hil::allocation_counter has every replaceable operator new counted while allocations_in runs
// (the tests and law_check). Other threads (the recorders' writers) may allocate meanwhile
// without being counted.
namespace hil::tools {

void begin_counting_allocations() noexcept;
long end_counting_allocations() noexcept;  ///< the count since begin_counting_allocations()

template <typename F>
long allocations_in(F&& fn) {
  begin_counting_allocations();
  fn();
  return end_counting_allocations();
}

}  // namespace hil::tools
