#include "controller/sensor_guard.hpp"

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
}

SensorVerdict SensorGuard::assess(const SensorSample& in) noexcept {
  auto unfit = [](SensorFault f) { return SensorVerdict{f, false, false}; };
  if (in.status == ReadStatus::kNoData) return unfit(SensorFault::kNoData);
  if (in.status == ReadStatus::kError) return unfit(SensorFault::kWireError);
  // The code history runs on every sample that was read, so a fault is seen however it began.
  bool nan = false, saturated = false, frozen = false, dropped = false;
  for (int i = 0; i < kSensorChannels; ++i) {
    const ChannelReading& c = in.channel[i];
    nan = nan || c.not_a_number;
    saturated = saturated || c.saturated;
    dropped_run_[i] = c.dropped ? dropped_run_[i] + 1 : 0;
    dropped = dropped || dropped_run_[i] > s_.max_dropped_run;
    if (!noisy_[i]) continue;
    same_run_[i] = c.code == last_code_[i] ? same_run_[i] + 1 : 0;
    last_code_[i] = c.code;
    frozen = frozen || same_run_[i] > s_.frozen_samples;
  }
  if (in.plant_lost) return unfit(SensorFault::kPlantLost);
  if (nan) return unfit(SensorFault::kNotANumber);
  if (saturated) return unfit(SensorFault::kSaturated);
  if (frozen) return unfit(SensorFault::kFrozen);
  // A few held samples are still fit to control with; an estimator fed a staircase is not.
  if (dropped) return {SensorFault::kDropped, true, false};
  return SensorVerdict::healthy();
}

}  // namespace hil::control
