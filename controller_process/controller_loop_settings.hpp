#pragma once
// What the controller's loop is given: what the controller computer knows - its law's
// settings, its own timing, the wire's kind and sync, and the plant's sample period as a
// configured fact of the wire (a card's sample clock is configured, not measured). Never the
// plant's parameters: it learns the plant through the wire.
#include <array>
#include <string>
#include <vector>

#include "controller/control_settings.hpp"
#include "controller/plant_sample_tracker.hpp"
#include "controller/sensor_guard.hpp"
#include "experiment/config.hpp"
#include "experiment/live_settings.hpp"

namespace hil::control {

struct ControllerLoopSettings {
  ControlSettings control{};
  rig::RunMode mode = rig::RunMode::kRealtime;
  rig::SyncMode sync = rig::SyncMode::kFree;
  bool network_wire = false;     ///< the wire crosses a network (DDS): edges carry its jitter
  double period_s = 1e-3;        ///< our sample period
  double plant_period_s = 1e-3;  ///< the plant's, as the wire is configured
  double clock_error_ppm = 0.0;  ///< our clock's rate error (telemetry)
  int telemetry_decimation = 1;
  rig::SampleClocks clocks{};  ///< the run's timing in nanoseconds
  BeatTiming beat{};           ///< the plant's heartbeat as we know it
  std::vector<rig::ScheduledChange> schedule;
  rig::LiveSettings::Adc adc{};  ///< our ADC's noise and faults at the start
  /// The wire channel of each measured signal (Measurement's order, rig::kSensorNames), found
  /// in the signal table by name; the sensor guard judges these channels only.
  std::array<std::size_t, kSensorChannels> measured{0, 1, 2, 3, 4};
  /// The table's other sensor signals' channels and names: sensor_<name> columns.
  std::vector<std::size_t> other_sensors;
  std::vector<std::string> other_sensor_names;

  /// @nonrt From the experiment: the controller computer's part of it.
  static ControllerLoopSettings of(const rig::ExperimentSettings& cfg);
};

/// @rt Which measured signals' channels carry ADC noise (only those can be judged frozen).
[[nodiscard]] inline std::array<bool, kSensorChannels> noisy_channels(
    const rig::LiveSettings::Adc& adc,
    const std::array<std::size_t, kSensorChannels>& measured) noexcept {
  std::array<bool, kSensorChannels> noisy{};
  for (int i = 0; i < kSensorChannels; ++i) noisy[i] = adc.noise_lsb[measured[i]] > 0.0;
  return noisy;
}

}  // namespace hil::control
