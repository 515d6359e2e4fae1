#pragma once
// The receiving bridge's jitter buffer, as a clock: each sample from the network is put on the
// local wire stamped with its source instant on our clock, and the local wire holds it until
// that stamp plus the configured delay (wire.sensor_delay_us / command_delay_us), as the
// virtual wire delays every frame. So a sample reaches the loop exactly the configured delay
// after its instant whatever the network's jitter, and the controller's compensation, which
// knows that delay, is exact; only a sample later than the delay arrives late (at once).
//
// Synchronized clocks (one host, network namespaces, PTP): the source stamp is already ours.
// Independent clocks: the offset is estimated as the smallest transit (arrival - stamp) seen
// in the last two windows of samples (100 each: at 1 kHz a rate error of 50 ppm then moves the
// estimate by at most 10 us); the delay then counts from the fastest transit, which the
// compensation does not see.
#include <algorithm>
#include <cstdint>
#include <limits>

namespace hil::daq {

class PlayoutClock {
 public:
  /// @nonrt delay_ns: how long after its source instant the local wire plays a sample out.
  PlayoutClock(bool synchronized, std::int64_t delay_ns, int window = 100) noexcept
      : synchronized_(synchronized), delay_ns_(delay_ns), window_(std::max(1, window)) {}

  /// What to do with one arriving sample.
  struct Verdict {
    bool take = false;          ///< false: older than one already played (out of order)
    bool late = false;          ///< it arrived after its playout instant: played at once
    std::int64_t stamp_ns = 0;  ///< its stamp on the local wire (source instant, our clock)
  };

  /// source_ns: the sample's stamp on the sender's clock; arrived_ns: its arrival on ours.
  Verdict accept(std::int64_t source_ns, std::int64_t arrived_ns) noexcept {
    Verdict v;
    if (!synchronized_) {
      const std::int64_t transit = arrived_ns - source_ns;
      window_min_ = std::min(window_min_, transit);
      if (++in_window_ >= window_) {
        previous_min_ = window_min_;
        window_min_ = kNone;
        in_window_ = 0;
      }
      v.stamp_ns =
          source_ns + std::min(previous_min_, window_min_ == kNone ? transit : window_min_);
    } else {
      v.stamp_ns = source_ns;
    }
    // A restarted sender's clock goes on (monotonic): only a reordered sample goes back.
    if (have_last_ && source_ns <= last_source_ns_) return v;
    have_last_ = true;
    last_source_ns_ = source_ns;
    v.take = true;
    v.late = arrived_ns > v.stamp_ns + delay_ns_;
    return v;
  }

  [[nodiscard]] std::int64_t delay_ns() const noexcept { return delay_ns_; }

 private:
  static constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::max();
  bool synchronized_;
  std::int64_t delay_ns_;
  int window_;
  int in_window_ = 0;
  std::int64_t window_min_ = kNone, previous_min_ = kNone;
  bool have_last_ = false;
  std::int64_t last_source_ns_ = 0;
};

}  // namespace hil::daq
