#pragma once
// What the controller decides about one read, from what a controller computer knows: its own
// clock (the period count and its wake-up's lateness) and which plant sample the read found
// (PlantSampleTracker). A read is clean when it came on time, one period after the last, and
// found exactly one new plant sample that the plant did not write late: the instant of that
// sample is then what the timing says. It is timely when the read before it was clean too (a
// plant catching up after a stall, which ours often coincides with, may not have caught up at
// the first read, so that read's sample is older than its timing says): the identifier learns
// only from timely samples and bridges the time between them.
#include <cstdint>

#include "controller/plant_sample_tracker.hpp"

namespace hil::control {

/// The decisions about one read.
struct ReadJudgement {
  bool fresh = false;   ///< a new plant sample (or the first read): the law acts on it
  bool acted = false;   ///< the law runs this period: fresh, or unfit to control with (safe)
  bool clean = false;   ///< on time, one period after the last, one new sample, not written late
  bool timely = false;  ///< clean, and the read before clean too: the identifier may learn
};

/// @rt throughout.
class ReadJudge {
 public:
  /// period_ns: our own sample period; a wake-up later than half of it is our own stall.
  explicit ReadJudge(std::int64_t period_ns) noexcept : half_period_ns_(period_ns / 2) {}

  /// Read k of our own clock, late_ns after its instant; first: the first read that found the
  /// plant; found: which plant sample it was; control_ok: the sensor guard lets it control.
  ReadJudgement judge(std::uint64_t k, std::int64_t late_ns, bool first,
                      const PlantSampleTracker::Read& found, bool control_ok) noexcept {
    ReadJudgement j;
    j.fresh = first || found.new_samples > 0;
    j.acted = j.fresh || !control_ok;
    const bool own_stall = late_ns > half_period_ns_ || (k > 0 && k != last_k_ + 1);
    j.clean = (first || (found.new_samples == 1 && found.behind == 0)) && !own_stall;
    j.timely = j.clean && last_clean_;
    last_clean_ = j.clean;
    last_k_ = k;
    return j;
  }

 private:
  std::int64_t half_period_ns_;
  std::uint64_t last_k_ = 0;
  bool last_clean_ = true;  // the last read was clean
};

}  // namespace hil::control
