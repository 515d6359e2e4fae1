// The controller's re-attaching wire under a sanitizer (ThreadSanitizer or AddressSanitizer,
// chosen at build time): the loop thread reads and writes without pause while this thread
// restarts the plant's side of the wire many times and the helper thread re-opens each new
// segment. The helper deletes the wires the loop hands back and reads the wire in use: with
// the hand-back done before the wire in use moved on, it could read a freed wire. Exits
// non-zero if a re-attachment does not come or the loop reads a wrong frame; the sanitizer
// fails the run on a race or a use after free (halt_on_error).
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "core/clock.hpp"
#include "daq/reattaching_wire.hpp"

using namespace hil;
using namespace hil::daq;

namespace {

constexpr int kRestarts = 150;

ChannelSettings channel(const char* name) {
  ChannelSettings c;
  c.name = name;
  c.unit = "V";
  c.eng_min = -10.0;
  c.eng_max = 10.0;
  c.noise_lsb = 0.0;
  return c;
}

}  // namespace

int main() {
  const std::string name = "ehs-hil-reattach-test-" + std::to_string(::getpid());
  const std::vector<ChannelSettings> sensors(5, channel("sensor"));
  const std::vector<ChannelSettings> command(1, channel("command"));
  auto plant = VirtualWire::create(name, shm::Side::kPlant, command, sensors, 1);
  if (!plant) {
    std::fprintf(stderr, "cannot create the wire: %s\n", plant.error().message.c_str());
    return 1;
  }
  auto opened = VirtualWire::open(name, shm::Side::kController, sensors, command, 2);
  if (!opened) {
    std::fprintf(stderr, "cannot open the wire: %s\n", opened.error().message.c_str());
    return 1;
  }
  ReattachingWire wire(std::move(*opened), name, sensors, command, 2);
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> reattached{0};
  std::atomic<int> bad_frames{0};
  std::thread loop([&] {
    bool beat = false;
    std::array<double, kMaxChannels> cmd{};
    for (std::uint64_t k = 0; !stop.load(); ++k) {
      InputFrame in;
      if (wire.read_inputs(in, 0.0, monotonic_ns()) == IoStatus::kOk &&
          std::abs(in.value[0] - 1.5) > 0.01) {
        bad_frames.fetch_add(1);
      }
      // A live change now and then: it is kept for the re-opened wires.
      if (k % 4096 == 0) (void)wire.retune_input(1, 0.0, ChannelFaults{});
      cmd[0] = static_cast<double>(k % 7);
      beat = !beat;
      (void)wire.write_outputs(cmd, beat, monotonic_ns());
      reattached.store(wire.reattachments());
    }
  });
  std::array<double, kMaxChannels> x{};
  x[0] = 1.5;
  int missing = 0;
  for (int r = 1; r <= kRestarts && missing == 0; ++r) {
    plant->reset();  // the plant exits: its slot released, its segment removed
    plant = VirtualWire::create(name, shm::Side::kPlant, command, sensors, 1);
    if (!plant) {
      std::fprintf(stderr, "restart %d: %s\n", r, plant.error().message.c_str());
      missing = 1;
      break;
    }
    // The new plant writes until the controller's side has moved to its segment.
    const std::int64_t give_up = monotonic_ns() + 5'000'000'000;
    bool beat = false;
    while (reattached.load() < static_cast<std::uint64_t>(r) && monotonic_ns() < give_up) {
      beat = !beat;
      (void)(*plant)->write_outputs(x, beat, monotonic_ns());
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    if (reattached.load() < static_cast<std::uint64_t>(r)) {
      std::fprintf(stderr, "restart %d: not re-attached within 5 s\n", r);
      missing = 1;
    }
  }
  stop = true;
  loop.join();
  std::printf("%llu re-attachments of %d restarts, %d wrong frames\n",
              static_cast<unsigned long long>(reattached.load()), kRestarts, bad_frames.load());
  return missing == 0 && bad_frames.load() == 0 ? 0 : 1;
}
