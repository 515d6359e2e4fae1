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

}  // namespace hil::rig
