// The rings under ThreadSanitizer: two threads in one process, both policies and the
// latest-value channel. Built with -fsanitize=thread; exits non-zero on any lost or torn frame
// (TSan itself fails the run on a data race: halt_on_error).
#include <cstdio>
#include <memory>
#include <thread>

#include "tests/shm_test_layout.hpp"

using namespace hil;
using namespace hil::shm;
using namespace hil::testing;

namespace {

constexpr std::uint64_t kCount = 200'000;

// A producer thread and this thread as consumer on one ring of the given policy.
template <FullPolicy Policy>
int ring_failures() {
  using Storage = SpscRingStorage<TestFrame, 64, Policy>;
  int failures = 0;
  auto s = std::make_unique<Storage>();
  std::thread producer([&] {
    RingWriter<Storage> w(s.get());
    for (std::uint64_t n = 1; n <= kCount;) {
      if (w.try_push(make_frame(n)) == ChannelStatus::kOk) ++n;
    }
  });
  RingReader<Storage> r(s.get());
  std::uint64_t last = 0;
  Stamped<TestFrame> f{};
  while (last < kCount) {
    if (r.try_pop(f) != ChannelStatus::kOk) continue;
    if (checksum_of(f.payload) != f.payload.checksum || f.seq <= last) ++failures;
    last = f.seq;
  }
  producer.join();
  return failures;
}

}  // namespace

int main() {
  int failures =
      ring_failures<FullPolicy::kReject>() + ring_failures<FullPolicy::kOverwriteOldest>();
  auto sig = std::make_unique<SampledSignalStorage<TestFrame, 4>>();
  std::thread writer([&] {
    SampledSignalWriter<TestFrame, 4> w(sig.get());
    for (std::uint64_t n = 1; n <= kCount; ++n) w.write(make_frame(n));
  });
  SampledSignalReader<TestFrame, 4> r(sig.get());
  TestFrame f{};
  for (std::uint64_t seen = 0; seen < kCount;) {
    const auto i = r.read(f);
    if (i.status != ChannelStatus::kOk) continue;
    if (checksum_of(f) != f.checksum) ++failures;
    seen = i.seq;
  }
  writer.join();
  std::printf("ring tsan: %d failures\n", failures);
  return failures == 0 ? 0 : 1;
}
