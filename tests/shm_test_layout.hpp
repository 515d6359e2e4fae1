#pragma once
// The payload used by the shm tests and their helper process: a ring and a latest-value
// channel of 64-byte frames that carry their own checksum, so a torn copy is detectable.
#include <cstdint>
#include <cstring>

#include "shm/sampled_signal.hpp"
#include "shm/segment.hpp"
#include "shm/spsc_ring.hpp"

namespace hil::testing {

struct TestFrame {
  std::uint64_t n;         ///< writer's count
  std::uint64_t checksum;  ///< over n and data
  std::uint64_t data[6];
};
static_assert(sizeof(TestFrame) == 64);

inline std::uint64_t checksum_of(const TestFrame& f) {
  std::uint64_t h = 0xcbf29ce484222325ULL ^ f.n;
  for (auto d : f.data) h = (h ^ d) * 0x100000001b3ULL;
  return h;
}
inline TestFrame make_frame(std::uint64_t n) {
  TestFrame f{n, 0, {n * 3, n * 5, n * 7, ~n, n ^ 0xABCDEFULL, n << 3}};
  f.checksum = checksum_of(f);
  return f;
}

inline constexpr std::size_t kTestRing = 1024;
using RejectRing = shm::SpscRingStorage<TestFrame, kTestRing, shm::FullPolicy::kReject>;
using OverwriteRing = shm::SpscRingStorage<TestFrame, kTestRing, shm::FullPolicy::kOverwriteOldest>;
struct TestLayout {
  RejectRing ring_reject;
  OverwriteRing ring_overwrite;
  shm::SampledSignalStorage<TestFrame, 4> signal;
};

inline shm::LayoutInfo test_layout_info() {
  shm::LayoutInfo l;
  l.layout_id = 0x54455354;  // "TEST"
  l.layout_version = 1;
  l.payload_size = sizeof(TestLayout);
  l.capacity = kTestRing;
  l.frame_size = sizeof(shm::Stamped<TestFrame>);
  l.type_sizes = {sizeof(TestFrame), sizeof(shm::SegmentHeader), 0, 0, 0, 0, 0, 0};
  return l;
}

}  // namespace hil::testing
