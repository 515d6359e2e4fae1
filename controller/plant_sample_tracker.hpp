#pragma once
// Which plant sample a read found, from what a controller computer has: the plant's heartbeat
// line, which toggles once a beat (one controller period), so that its level says whether an
// odd or an even number of beats came since the last read; and its own clock, which says how
// many should have come (the configured phase and rate error, as in LoopTiming). A level that
// did not change is then either the same sample again (a plant stall, or the clocks slipped)
// or two new ones (the sampling phase is crossing the plant's instants and this read came
// late, or the last one found the plant late); a read one beat behind the clock's count found
// a sample the plant wrote after our instant (its wake-up late), a period older than the
// timing says. An unchanged level is not simply "the same sample": while a slow phase crosses
// the plant's instants that reading would hold half the samples (docs/benchmarks.md).
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace hil::control {

/// The heartbeat's timing as the controller knows it.
struct BeatTiming {
  double beat_s = 1e-3;         ///< the plant's time between heartbeat edges
  double first_age_s = 0.0;     ///< at own time 0, the time since the newest beat's instant
  double clock_error = 0.0;     ///< our period is beat_s (1 + clock_error) of the plant's
  double sensor_delay_s = 0.0;  ///< a sample reaches our input this long after its instant
  double late_once_s = 0.0;     ///< a plant this late now and then is jitter; later, a stall
  double late_always_s = 0.0;   ///< a plant late read after read is at most this late
};

/// @rt throughout.
class PlantSampleTracker {
 public:
  struct Read {
    int new_samples = 0;  ///< beats since the last read's sample (0: the same sample again)
    int behind = 0;       ///< beats the sample is older than the clock's count says
  };

  explicit PlantSampleTracker(const BeatTiming& b) noexcept : b_(b) {}

  /// A read at own time t_s, late_s after that instant (the wake-up's lateness), whose line
  /// changed level since the last read (toggled) or not.
  Read read(double t_s, double late_s, bool toggled) noexcept {
    const double at =
        b_.first_age_s + t_s * (1.0 + b_.clock_error) + std::fmax(0.0, late_s) - b_.sensor_delay_s;
    // A read exactly at a plant instant finds its sample (as lock-step has it): the count
    // rounds up across a rounding error's width.
    const auto expected = static_cast<std::int64_t>(std::floor(at / b_.beat_s + 1e-9));
    const double since_s = at - static_cast<double>(expected) * b_.beat_s;
    if (!started_) {
      started_ = true;
      expected_ = expected;
      return {1, 0};
    }
    // Beats behind the count if no sample came; the level's change says the parity of those
    // that did, which leaves 0 or 1 behind.
    const std::int64_t none = behind_ + (expected - expected_);
    expected_ = expected;
    std::int64_t came = 0;
    if (toggled) {
      came = std::max<std::int64_t>(1, none % 2 != 0 ? none : none - 1);  // 1: our count lagged
    } else {
      const std::int64_t even = none % 2 == 0 ? none : none - 1;
      came = !stalled_ && even >= 2 ? even : 0;  // a stalled plant's silence is not two edges
    }
    behind_ = std::max<std::int64_t>(0, none - came);
    behind_run_ = behind_ == 1 && toggled ? behind_run_ + 1 : 0;
    const bool late_beyond_jitter = behind_ == 1 && since_s > b_.late_once_s;
    // A line that keeps toggling is a plant that keeps up: a beat "behind" it by more than its
    // jitter, or by more than its usual write latency read after read, is our count ahead of
    // it (a stall's catch-up seen half-way, which one bit cannot tell; unchecked, such a
    // count stayed a beat ahead for 0.56 s: |e| 0.14 mm from aiming a period off).
    if (toggled &&
        (late_beyond_jitter || (behind_run_ >= kBehindRun && since_s > b_.late_always_s))) {
      behind_ = 0;
      behind_run_ = 0;
    }
    stalled_ = behind_ > 1 || (behind_ == 1 && late_beyond_jitter);
    return {static_cast<int>(came), static_cast<int>(behind_)};
  }

 private:
  BeatTiming b_;
  bool started_ = false;
  std::int64_t expected_ = 0;  // the clock's count of beats at the last read
  std::int64_t behind_ = 0;    // how far the last read's sample was behind it
  int behind_run_ = 0;         // toggled reads in a row one behind
  bool stalled_ = false;
  static constexpr int kBehindRun = 3;
};

}  // namespace hil::control
