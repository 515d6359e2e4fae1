// Helper process for the shm tests: opens the test segment created by the test and writes.
//   shm_peer ring NAME COUNT reject|overwrite   push COUNT frames (reject: retry when full)
//   shm_peer signal NAME COUNT                   publish COUNT frames on the latest-value channel
//   shm_peer beat NAME                           heartbeat and publish until killed
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/clock.hpp"
#include "tests/shm_test_layout.hpp"

using namespace hil;
using namespace hil::testing;

namespace {

// Writes frames 1..count into the ring, retrying while it is full.
template <typename Storage>
int write_ring(Storage* ring, std::uint64_t count) {
  shm::RingWriter<Storage> w(ring);
  for (std::uint64_t n = 1; n <= count;) {
    const auto st = w.try_push(make_frame(n));
    if (st == shm::ChannelStatus::kOk) {
      ++n;
    } else if (st == shm::ChannelStatus::kCorrupt) {
      return 4;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return 2;
  const std::string mode = argv[1];
  auto seg = shm::Segment::open(argv[2], test_layout_info());
  if (!seg) {
    std::fprintf(stderr, "shm_peer: %s\n", seg.error().message.c_str());
    return 3;
  }
  auto* layout = static_cast<TestLayout*>(seg->payload());
  if (mode == "ring" && argc == 5) {
    const auto count = std::strtoull(argv[3], nullptr, 10);
    return std::string(argv[4]) == "overwrite" ? write_ring(&layout->ring_overwrite, count)
                                               : write_ring(&layout->ring_reject, count);
  }
  if (mode == "signal" && argc == 4) {
    const auto count = std::strtoull(argv[3], nullptr, 10);
    shm::SampledSignalWriter<TestFrame, 4> w(&layout->signal);
    for (std::uint64_t n = 1; n <= count; ++n) w.write(make_frame(n));
    return 0;
  }
  if (mode == "beat") {
    shm::Liveness live(seg->header(), shm::Side::kPlant, 50'000'000);
    shm::SampledSignalWriter<TestFrame, 4> w(&layout->signal);
    for (std::uint64_t n = 1;; ++n) {
      w.write(make_frame(n));
      live.beat(n, monotonic_ns());
      timespec ts{0, 1'000'000};
      nanosleep(&ts, nullptr);
    }
  }
  return 2;
}
