#include "experiment/sample_clocks.hpp"

#include <cmath>

#include "experiment/config.hpp"

namespace hil::rig {

SampleClocks SampleClocks::of(const ExperimentSettings& cfg) noexcept {
  const bool triggered = cfg.wire.sync == SyncMode::kTriggered;
  SampleClocks c;
  c.plant_period_ns = std::llround(cfg.plant.period_s * 1e9);
  c.period_ns = std::llround(cfg.period_s * 1e9);
  // Triggered, the controller follows the plant's sample pulse: no rate error of its own.
  c.controller_period_ns =
      std::llround(cfg.period_s * 1e9 * (triggered ? 1.0 : 1.0 + cfg.wire.clock_error_ppm * 1e-6));
  c.phase_ns = std::llround(triggered ? cfg.wire.trigger_delay_us * 1e3
                                      : cfg.rig.controller_phase * cfg.period_s * 1e9);
  c.watchdog_ns = c.period_ns * cfg.rig.watchdog_periods;
  c.attach_timeout_ns = std::llround(cfg.rig.attach_timeout_s * 1e9);
  c.spin_ns = std::llround(cfg.rig.spin_us * 1e3);
  c.plant_samples = static_cast<std::uint64_t>(std::llround(cfg.duration_s / cfg.plant.period_s));
  c.controller_samples = static_cast<std::uint64_t>(std::llround(cfg.duration_s / cfg.period_s));
  return c;
}

ControllerTiming ControllerTiming::of(const ExperimentSettings& cfg) noexcept {
  const bool triggered = cfg.wire.sync == SyncMode::kTriggered;
  ControllerTiming t;
  t.phase_after_edge_s =
      triggered ? cfg.wire.trigger_delay_us * 1e-6 : cfg.rig.controller_phase * cfg.period_s;
  const double line_delay_s =
      cfg.wire.kind == WireKind::kDds ? cfg.wire.sensor_delay_us * 1e-6 : 0.0;
  t.phase_after_sample_s = line_delay_s + t.phase_after_edge_s;
  // The newest plant sample is phase_after_sample_s old, modulo the plant's period; the
  // heartbeat's edge, one a controller period, modulo that; the plant applies the command
  // from its next sample.
  t.loop = cfg.control.timing;  // keeps compensate
  t.loop.sample_age_s = std::fmod(t.phase_after_sample_s, cfg.plant.period_s);
  t.loop.beat_age_s = std::fmod(t.phase_after_sample_s, cfg.period_s);
  t.loop.apply_after_s = cfg.plant.period_s;
  t.loop.clock_error = triggered ? 0.0 : cfg.wire.clock_error_ppm * 1e-6;
  t.loop.sensor_delay_s = cfg.wire.sensor_delay_us * 1e-6;
  t.loop.command_delay_s = cfg.wire.command_delay_us * 1e-6;
  // A plant sample written up to a quarter period late now and then is jitter (later, a
  // stall), and up to a twentieth read after read (docs/benchmarks.md, "Which plant sample a
  // read found").
  t.beat = {cfg.period_s,          t.loop.beat_age_s,   t.loop.clock_error,
            t.loop.sensor_delay_s, 0.25 * cfg.period_s, 0.05 * cfg.period_s};
  return t;
}

}  // namespace hil::rig
