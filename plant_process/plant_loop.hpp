#pragma once
// The plant-simulator process's loop: each period read the valve current from the wire,
// integrate one period, write the sensor signals; watchdog on the controller; telemetry out
// through the recorder ring. Real-time mode keeps its own clock; lock-step alternates with the
// controller over the wire's doorbells.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <utility>

#include "daq/heartbeat.hpp"
#include "plant_process/plant_record.hpp"
#include "plant_sim/command_watchdog.hpp"
#include "plant_sim/plant.hpp"
#include "rig/process.hpp"
#include "rig/process_skeleton.hpp"
#include "rig/recorder.hpp"

namespace hil::plant {

class PlantLoop final : public rig::SideLoop {
 public:
  /// summary: what the plant adds to the summary's plant object (its validity, its FMU).
  PlantLoop(const rig::ProcessContext& ctx, Plant& sim, rig::SideIo& io,
            rig::Recorder<PlantRecord>& rec, std::function<void(rig::Json&)> summary = {})
      : cfg_(ctx.cfg),
        log_(*ctx.log),
        sim_(sim),
        io_(io),
        rec_(rec),
        clocks_(rig::SampleClocks::of(cfg_)),
        period_ns_(clocks_.plant_period_ns),
        // The watchdog counts the controller's periods, whatever the plant's own period.
        watchdog_(clocks_.watchdog_ns),
        total_(clocks_.plant_samples),
        per_beat_(cfg_.plant_samples_per_period()),
        spin_ns_(clocks_.spin_ns),
        inbox_(cfg_.schedule),
        adc_(rig::live_settings_of(cfg_).command),
        summary_(std::move(summary)) {}

  // @rt One sample instant t_k = k h: read the valve current held on the wire, watchdog on the
  // controller's heartbeat, put the state x(t_k) on the wire, then integrate [t_k, t_k+1).
  void cycle(std::uint64_t k, std::int64_t deadline_ns, std::int64_t wake_ns) noexcept;

  int run() override;

  const rig::TimingStats& stats() const override { return stats_; }
  std::uint64_t safe_events() const override { return watchdog_.safe_events(); }
  rig::LiveInbox& inbox() override { return inbox_; }

  void summarize(rig::Json& j) const override;

 private:
  // This period's read and sensor values, kept between periods: a frame of 32 channels
  // cleared every period costs the loop more than it reads.
  daq::InputFrame in_{};
  std::array<double, daq::kMaxCommandChannels> other_commands_{};
  std::array<double, daq::kMaxChannels> out_{};
  void log_start() const;

  // @rt One period of the plant; its messages (an FMU's log) to the event ring.
  void advance(double u) noexcept;
  // The command channels as the plant takes them: all finite (else no command this period),
  // the valve current's (0 without one), and the others handed to the plant (0 when safe).
  [[nodiscard]] bool commands_finite(const daq::InputFrame& in) const noexcept {
    for (std::size_t c = 0; c < cfg_.wire.command.size(); ++c) {
      if (!std::isfinite(in.value[c])) return false;
    }
    return true;
  }
  [[nodiscard]] double valve_of(const daq::InputFrame& in) const noexcept {
    return cfg_.plant.valve_channel >= 0 ? in.value[cfg_.plant.valve_channel] : 0.0;
  }
  void hand_commands(const daq::InputFrame& in, bool safe) noexcept {
    const auto& channels = cfg_.plant.command_channels;
    if (channels.empty()) return;
    for (std::size_t i = 0; i < channels.size() && i < other_commands_.size(); ++i) {
      other_commands_[i] = safe ? 0.0 : in.value[channels[i]];
    }
    sim_.set_commands(std::span<const double>(other_commands_.data(), channels.size()));
  }

  // @rt The plant failed (its integration diverged, its FMU returned an error): an event and an
  // exit code of its own; the summary says why. The valve input is no longer stepped: the
  // state is not physics any more, so the run ends rather than drive a controller with it.
  int diverged_exit() noexcept;

  // @rt The changes due at this sample boundary (scheduled, or live from the console): the
  // load profile to the model, the valve current's noise and faults to our ADC.
  void apply_changes(double t) noexcept;

  // @rt The row of sample k at time t: the state x_k, F_L and theta there, what the wire
  // delivered for it (have: a command; u: the current applied), the wire's counters, an FMU's
  // recorded variables. The write's stamp and the sample instant; the timing columns are 0
  // (real time sets them when the cycle is done).
  PlantRecord record_of(std::uint64_t k, double t, std::int64_t stamp_ns, std::int64_t instant_ns,
                        const daq::InputFrame& in, bool have, double u, bool safe) const noexcept;

  // @rt The sensor signals of the current state and the heartbeat line (toggling once per
  // controller period, so that a controller sampling slower still sees every edge) onto the
  // wire, stamped now (CLOCK_MONOTONIC; the sample clock in lock-step); returns now.
  std::int64_t write_sensors(std::uint64_t k, std::int64_t now) noexcept;

  // Each sample k is due at start + k h, on the plant's own clock. After a stall the missed
  // samples run back to back, so plant time keeps up with real time; each records its own
  // lateness. Past the experiment's duration the plant keeps running while the controller's
  // heartbeat lives (it started later on its own clock), for at most rig.attach_timeout_s.
  int run_realtime();

  // Lock-step keeps the two computers' timing, deterministically: at t_k = k h the plant puts
  // x_k out, reads the valve current on the wire (the controller's last command written before
  // t_k: without a rate error its answer to x_k-1; rig::SampleClocks) and integrates
  // [t_k, t_k+1) with it while the controller computes its answer to x_k, which is on the wire
  // for t_k+1. Sample instants are the plant's sample clock on both sides. x_k
  // goes out first (it depends only on the past) and the wire wakes the controller with it, so
  // that the two processes overlap instead of taking turns; the bookkeeping of sample k-1
  // (its record, its timing) is done while the controller computes.
  int run_lockstep();

  const rig::ExperimentSettings& cfg_;
  spdlog::logger& log_;
  Plant& sim_;
  rig::SideIo& io_;
  rig::Recorder<PlantRecord>& rec_;
  rig::SampleClocks clocks_;  // the run's timing, derived once
  std::int64_t period_ns_;
  CommandWatchdog watchdog_;
  daq::HeartbeatMonitor heartbeat_;
  std::uint64_t total_;
  std::uint64_t per_beat_;  // plant samples per heartbeat edge
  std::int64_t spin_ns_;
  rig::LiveInbox inbox_;
  rig::LiveSettings::Adc adc_;  // the valve current's ADC noise and faults in force
  std::function<void(rig::Json&)> summary_;
  rig::TimingStats stats_;
  bool io_error_logged_ = false;
  double diverged_at_s_ = -1.0;  // plant time of a divergence, -1 if none
  static constexpr int kDivergedExit = 4;
  std::uint64_t write_errors_ = 0;
  std::uint64_t cycles_ = 0;
};

/// @nonrt Runs the whole process after set-up; returns the exit code.
int run_plant(rig::ProcessContext& ctx);

/// The executable: its name, role and help text, and run_plant.
extern const rig::ProcessRole kRole;

}  // namespace hil::plant
