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
  /// The wire channel of each of the paper's signals (Measurement's order, rig::kSensorNames),
  /// found in the signal table by name; -1 where the table has none (Measurement holds 0, the
  /// record NaN).
  std::array<int, kSensorChannels> measured{0, 1, 2, 3, 4};
  /// The channels the sensor guard judges: those the laws read (ControlSettings::wiring).
  std::vector<std::size_t> guarded{0, 1, 2, 3, 4};
  /// The table's other sensor signals' channels and names: sensor_<name> columns.
  std::vector<std::size_t> other_sensors;
  std::vector<std::string> other_sensor_names;
  std::size_t sensor_count = kSensorChannels;  ///< the table's sensors (the wire's frame)
  std::size_t command_count = 1;               ///< the table's commands
  int valve_channel = 0;  ///< the command channel of valve_current (u_ma; -1: none)
  /// The table's other commands' channels and names: command_<name> columns.
  std::vector<std::size_t> other_commands;
  std::vector<std::string> other_command_names;

  /// @nonrt From the experiment: the controller computer's part of it.
  static ControllerLoopSettings of(const rig::ExperimentSettings& cfg);
};

/// @rt Which judged channels carry ADC noise (only those can be judged frozen).
[[nodiscard]] inline std::array<bool, kMaxGuardedChannels> noisy_channels(
    const rig::LiveSettings::Adc& adc, const std::vector<std::size_t>& guarded) noexcept {
  std::array<bool, kMaxGuardedChannels> noisy{};
  for (std::size_t i = 0; i < guarded.size() && i < noisy.size(); ++i) {
    noisy[i] = adc.noise_lsb[guarded[i]] > 0.0;
  }
  return noisy;
}

}  // namespace hil::control
