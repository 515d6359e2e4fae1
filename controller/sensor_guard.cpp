#include "controller/sensor_guard.hpp"

#include <algorithm>

#include "core/checks.hpp"

namespace hil::control {

const char* sensor_fault_text(SensorFault f) noexcept {
  switch (f) {
    case SensorFault::kNone:
      return "valid sensor data";
    case SensorFault::kNoData:
      return "no sensor data yet: output 0 mA";
    case SensorFault::kWireError:
      return "wire error: output 0 mA";
    case SensorFault::kPlantLost:
      return "plant lost: output 0 mA and wait";
    case SensorFault::kNotANumber:
      return "sensor NaN: safe output 0 mA, estimator frozen";
    case SensorFault::kSaturated:
      return "sensor saturated: safe output 0 mA, estimator frozen";
    case SensorFault::kFrozen:
      return "sensor frozen: safe output 0 mA, estimator frozen";
    case SensorFault::kDropped:
      return "sensor updates dropped: estimator frozen";
  }
  return "?";
}

Expected<void> SensorGuardSettings::validate() const {
  return Checks("controller.guard")
      .range("frozen_samples", frozen_samples, 2, 1e6)
      .range("max_dropped_run", max_dropped_run, 0, 1e6)
      .result();
}

void SensorGuard::reset() noexcept {
  last_code_ = {};
  same_run_ = {};
  dropped_run_ = {};
  fit_run_ = 0;
}

SensorVerdict SensorGuard::assess(const SensorSample& in) noexcept {
  auto unfit = [](SensorFault f) { return SensorVerdict{f, false, false}; };
  if (in.status != ReadStatus::kOk) {
    fit_run_ = 0;
    return unfit(in.status == ReadStatus::kNoData ? SensorFault::kNoData : SensorFault::kWireError);
  }
  // The code history runs on every sample that was read, so a fault is seen however it began.
  bool nan = false, saturated = false, frozen = false, dropped = false;
  // The longest run that a fault declared on this sample reaches back over.
  int suspect = 0;
  const int n = std::clamp(in.count, 0, kMaxGuardedChannels);
  for (int i = 0; i < n; ++i) {
    const ChannelReading& c = in.channel[i];
    nan = nan || c.not_a_number;
    saturated = saturated || c.saturated;
    dropped_run_[i] = c.dropped ? dropped_run_[i] + 1 : 0;
    dropped = dropped || dropped_run_[i] > s_.max_dropped_run;
    // The held values before this one; the value they hold was a real sample.
    if (dropped_run_[i] == s_.max_dropped_run + 1) suspect = std::max(suspect, dropped_run_[i] - 1);
    if (!noisy_[i]) continue;
    same_run_[i] = c.code == last_code_[i] ? same_run_[i] + 1 : 0;
    last_code_[i] = c.code;
    frozen = frozen || same_run_[i] > s_.frozen_samples;
    // The run's first sample already carried the frozen code: same_run_ samples before this.
    if (same_run_[i] == s_.frozen_samples + 1) suspect = std::max(suspect, same_run_[i]);
  }
  SensorVerdict v = SensorVerdict::healthy();
  if (in.plant_lost) {
    v = unfit(SensorFault::kPlantLost);
  } else if (nan) {
    v = unfit(SensorFault::kNotANumber);
  } else if (saturated) {
    v = unfit(SensorFault::kSaturated);
  } else if (frozen) {
    v = unfit(SensorFault::kFrozen);
  } else if (dropped) {
    // A few held samples are still fit to control with; an estimator fed a staircase is not.
    v = {SensorFault::kDropped, true, false};
  }
  // Only the samples of the run the identifier was allowed to learn from are suspect: a
  // saturated or NaN channel repeats one code too, but it was unfit from its first sample.
  v.suspect_samples = std::min(suspect, fit_run_);
  fit_run_ = v.identify_ok ? fit_run_ + 1 : 0;
  return v;
}

}  // namespace hil::control
