#pragma once
// The run's timing in nanoseconds, derived once from the experiment (experiment/config.hpp).
#include <cstdint>

#include "controller/control_settings.hpp"
#include "controller/plant_sample_tracker.hpp"

namespace hil::rig {

struct ExperimentSettings;

/// What the controller computer knows of the loop's timing, from the experiment, once: its
/// sampling phase counted from each of two reference points, and from them what the law's
/// timing compensation (control::LoopTiming) and the heartbeat's tracker (control::BeatTiming)
/// take. The phase after the plant's heartbeat edge as the controller sees it is the
/// configured one (rig.controller_phase of a period, or triggered wire.trigger_delay_us);
/// the phase after the plant's sample instant adds the line's own delay (over DDS the line
/// travels with the samples, wire.sensor_delay_us late; on a wire or a card it is at once).
struct ControllerTiming {
  double phase_after_edge_s = 0.0;    ///< controller instant - the heartbeat edge it sees
  double phase_after_sample_s = 0.0;  ///< controller instant - the plant's sample instant
  control::LoopTiming loop;           ///< the law's (compensate is the configuration's)
  control::BeatTiming beat;           ///< the heartbeat tracker's
  /// @nonrt
  static ControllerTiming of(const ExperimentSettings& cfg) noexcept;
};

/// The run's timing in nanoseconds, derived from the settings once, here, for both loops, the
/// wire and lock-step (each period rounded to the nearest nanosecond, and every other figure a
/// whole number of those periods, so that no two places round differently). It is also
/// lock-step's model of the controller's clock against the plant's sample clock, which both
/// loops share so that lock-step takes the samples two free clocks would take, in the same
/// order every run: the controller's instants are k of its own periods (with the rate error
/// under wire.sync = "free") plus its phase; each reads the plant's newest sample (now and then
/// the same one twice, or one after a missed one), and each plant sample applies the command
/// written last before it. @rt throughout.
struct SampleClocks {
  std::int64_t plant_period_ns = 1'000'000;       ///< plant.period_s
  std::int64_t period_ns = 1'000'000;             ///< experiment.period_s, the nominal period
  std::int64_t controller_period_ns = 1'000'000;  ///< its clock: with wire.clock_error_ppm (free)
  std::int64_t phase_ns = 0;  ///< controller instants after the plant's (the phase after the edge)
  std::int64_t watchdog_ns = 20'000'000;  ///< rig.watchdog_periods nominal periods
  std::int64_t attach_timeout_ns = 10'000'000'000;
  std::int64_t spin_ns = 150'000;        ///< rig.spin_us
  std::uint64_t plant_samples = 20'000;  ///< of the duration
  std::uint64_t controller_samples = 20'000;
  /// @nonrt
  static SampleClocks of(const ExperimentSettings& cfg) noexcept;
  /// Controller instant k on the plant's sample clock.
  [[nodiscard]] std::int64_t instant_ns(std::uint64_t k) const noexcept {
    return static_cast<std::int64_t>(k) * controller_period_ns + phase_ns;
  }
  /// The plant's newest frame at controller instant k (frames count from 1: x_0 is frame 1).
  [[nodiscard]] std::uint64_t plant_frame_at(std::uint64_t k) const noexcept {
    return static_cast<std::uint64_t>(instant_ns(k) / plant_period_ns) + 1;
  }
  /// The controller's frames written before plant sample j (0: no command yet).
  [[nodiscard]] std::uint64_t controller_frames_before(std::uint64_t j) const noexcept {
    const std::int64_t a = static_cast<std::int64_t>(j) * plant_period_ns - phase_ns;
    return a <= 0
               ? 0
               : static_cast<std::uint64_t>((a + controller_period_ns - 1) / controller_period_ns);
  }
};

}  // namespace hil::rig
