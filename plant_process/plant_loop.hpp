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
  void cycle(std::uint64_t k, std::int64_t deadline_ns, std::int64_t wake_ns) noexcept {
    const double t = sim_.time_s();
    apply_changes(t);
    daq::InputFrame in;
    const daq::IoStatus st = io_.io->read_inputs(in, t, wake_ns);
    const bool have = st == daq::IoStatus::kOk && std::isfinite(in.value[0]);
    if (st == daq::IoStatus::kOk) heartbeat_.sample(in.heartbeat, wake_ns);
    // No command, garbage, or a controller whose heartbeat stopped: the valve is centred.
    switch (watchdog_.update(have, heartbeat_.silent_ns(wake_ns))) {
      case WatchdogTransition::kNone:
        break;
      case WatchdogTransition::kWaiting:
        rec_.event(rig::make_event(rig::Event::kWarn, t,
                                   "waiting for the controller: valve centred (u = 0)", 0.0));
        break;
      case WatchdogTransition::kSilent:
        rec_.event(rig::make_event(rig::Event::kWarn, t,
                                   "controller silent: safe state, valve centred (u = 0)",
                                   static_cast<double>(heartbeat_.silent_ns(wake_ns)) / 1e6));
        break;
      case WatchdogTransition::kResumed:
        rec_.event(rig::make_event(rig::Event::kInfo, t, "controller commands resumed", 0.0));
        break;
    }
    if (st == daq::IoStatus::kError && !io_error_logged_) {
      io_error_logged_ = true;
      rec_.event(
          rig::make_event(rig::Event::kError, t, "wire read error (corrupt frame or driver)", 0.0));
    }
    const double u = watchdog_.applied(in.value[0]);
    const std::int64_t now = write_sensors(k, monotonic_ns());
    // The row of sample k, of x_k and what was true at t_k (built before the step); its timing
    // columns once the cycle is done.
    const bool recorded = k % static_cast<std::uint64_t>(cfg_.rig.telemetry_decimation) == 0;
    PlantRecord r{};
    if (recorded) r = record_of(k, t, now, deadline_ns, in, have, u, watchdog_.safe());
    const std::size_t changes_before = sim_.changes_applied();
    advance(u);
    if (sim_.changes_applied() != changes_before) {
      rec_.event(rig::make_event(rig::Event::kInfo, sim_.time_s(),
                                 "scheduled parameter change applied",
                                 static_cast<double>(sim_.changes_applied())));
    }
    const std::int64_t done = monotonic_ns();
    stats_.record(wake_ns - deadline_ns, done - wake_ns, period_ns_);
    if (recorded) {
      r.command_age_us = static_cast<double>(in.age_ns) / 1e3;
      r.latency_us = static_cast<double>(wake_ns - deadline_ns) / 1e3;
      r.exec_us = static_cast<double>(done - wake_ns) / 1e3;
      rec_.try_push(r);
    }
  }

  int run() override {
    log_start();
    rec_.event(
        rig::make_event(rig::Event::kInfo, 0.0, "plant loop started", static_cast<double>(total_)));
    const int rc = cfg_.mode == rig::RunMode::kLockstep ? run_lockstep() : run_realtime();
    rec_.event(rig::make_event(rig::Event::kInfo, sim_.time_s(), "plant loop stopped",
                               static_cast<double>(cycles_)));
    log_.info("plant done: {} cycles, safe-state events {}", cycles_, watchdog_.safe_events());
    return rc;
  }

  const rig::TimingStats& stats() const override { return stats_; }
  std::uint64_t safe_events() const override { return watchdog_.safe_events(); }
  rig::LiveInbox& inbox() override { return inbox_; }

  void summarize(rig::Json& j) const override {
    j.value("duration_s", sim_.time_s()).value("period_s", cfg_.plant.period_s);
    if (diverged_at_s_ >= 0.0) {
      j.value("ending", sim_.failure());
      j.value("diverged_at_s", diverged_at_s_);
    }
    j.value("tail_s",
            static_cast<double>(cycles_ > total_ ? cycles_ - total_ : 0) * cfg_.plant.period_s);
    j.begin_object("theta_true");
    for (int i = 0; i < kThetaCount; ++i) j.value(kThetaNames[i], sim_.theta_true()[i]);
    j.end_object();
    if (summary_) summary_(j);
    j.value("write_errors", static_cast<unsigned long long>(write_errors_));
  }

 private:
  void log_start() const {
    log_.info("experiment '{}' mode {} period {} s duration {} s seed {}; wire {}", cfg_.name,
              rig::mode_name(cfg_.mode), cfg_.plant.period_s, cfg_.duration_s, cfg_.seed,
              io_.io->where().empty() ? cfg_.wire.device : io_.io->where());
  }

  // @rt One period of the plant; its messages (an FMU's log) to the event ring.
  void advance(double u) noexcept {
    sim_.advance(u);
    for (PlantMessage m; sim_.take_message(m);) {
      rec_.event(rig::make_event(m.error ? rig::Event::kError : rig::Event::kWarn, sim_.time_s(),
                                 m.text, 0.0));
    }
  }

  // @rt The plant failed (its integration diverged, its FMU returned an error): an event and an
  // exit code of its own; the summary says why. The valve input is no longer stepped: the
  // state is not physics any more, so the run ends rather than drive a controller with it.
  int diverged_exit() noexcept {
    const double t = sim_.time_s();
    rec_.event(rig::make_event(rig::Event::kError, t, sim_.failure(), 0.0));
    diverged_at_s_ = t;
    return kDivergedExit;
  }

  // @rt The changes due at this sample boundary (scheduled, or live from the console): the
  // load profile to the model, the valve current's noise and faults to our ADC.
  void apply_changes(double t) noexcept {
    for (auto due = inbox_.take(t); due.settings != nullptr; due = inbox_.take(t)) {
      sim_.set_load(due.settings->load);
      if (!rig::retune_inputs(*io_.io, due.settings->command, adc_)) {
        rec_.event(rig::make_event(rig::Event::kWarn, t,
                                   "ADC noise and faults cannot change on this backend", 0.0));
      }
      rec_.event(rig::make_event(rig::Event::kInfo, t,
                                 due.live ? "live change applied" : "scheduled change applied",
                                 static_cast<double>(due.number)));
    }
  }

  // @rt The row of sample k at time t: the state x_k, F_L and theta there, what the wire
  // delivered for it (have: a command; u: the current applied), the wire's counters, an FMU's
  // recorded variables. The write's stamp and the sample instant; the timing columns are 0
  // (real time sets them when the cycle is done).
  PlantRecord record_of(std::uint64_t k, double t, std::int64_t stamp_ns, std::int64_t instant_ns,
                        const daq::InputFrame& in, bool have, double u, bool safe) const noexcept {
    const auto& x = sim_.state();
    PlantRecord r{
        .k = k,
        .t_s = t,
        .stamp_ns = stamp_ns,
        .x = {x[0], x[1], x[2], x[3]},
        .load_force_n = sim_.load_force_n(),
        .u_command_ma = have ? in.value[0] : NAN,
        .u_applied_ma = u,
        .command_seq = in.seq,
        .command_age_us = 0.0,
        .latency_us = 0.0,
        .exec_us = 0.0,
        .safe = static_cast<std::uint8_t>(safe),
        .loop_latency_us = have ? static_cast<double>(instant_ns - in.source_stamp_ns) / 1e3 : NAN,
        .theta_true = sim_.theta_true(),
        .tail = rig::RecordTail::of(io_.io->counters(), inbox_.applied_count(), instant_ns),
    };
    const auto v = sim_.recorded();
    r.fmu_count = static_cast<std::uint8_t>(std::min(v.size(), r.fmu.size()));
    for (std::size_t i = 0; i < r.fmu_count; ++i) r.fmu[i] = v[i];
    return r;
  }

  // @rt The sensor signals of the current state and the heartbeat line (toggling once per
  // controller period, so that a controller sampling slower still sees every edge) onto the
  // wire, stamped now (CLOCK_MONOTONIC; the sample clock in lock-step); returns now.
  std::int64_t write_sensors(std::uint64_t k, std::int64_t now) noexcept {
    const auto& x = sim_.state();
    std::array<double, daq::kMaxChannels> out{};
    out[rig::kPosition] = x[0];
    out[rig::kVelocity] = x[1];
    out[rig::kLoadPressure] = x[2];
    out[rig::kSpoolPosition] = x[3];
    out[rig::kLoadForce] = sim_.load_force_n();
    const bool beat = ((k / per_beat_) & 1u) != 0;
    if (io_.io->write_outputs(out, beat, now) != daq::IoStatus::kOk && write_errors_++ == 0) {
      rec_.event(
          rig::make_event(rig::Event::kError, sim_.time_s(), "wire write error (driver)", 0.0));
    }
    return now;
  }

  // Each sample k is due at start + k h, on the plant's own clock. After a stall the missed
  // samples run back to back, so plant time keeps up with real time; each records its own
  // lateness. Past the experiment's duration the plant keeps running while the controller's
  // heartbeat lives (it started later on its own clock), for at most rig.attach_timeout_s.
  int run_realtime() {
    const std::int64_t start = monotonic_ns() + 1'000'000;
    const auto tail_max =
        static_cast<std::uint64_t>(cfg_.rig.attach_timeout_s / cfg_.plant.period_s);
    for (std::uint64_t k = 0; !rig::stop_requested(); ++k) {
      if (k >= total_ && (watchdog_.safe() || k >= total_ + tail_max)) break;
      const std::int64_t deadline = start + static_cast<std::int64_t>(k) * period_ns_;
      rig::wait_until(deadline, spin_ns_);
      cycle(k, deadline, monotonic_ns());
      cycles_ = k + 1;
      if (sim_.failed()) return diverged_exit();
    }
    return 0;
  }

  // Lock-step keeps the two computers' timing, deterministically: at t_k = k h the plant puts
  // x_k out, reads the valve current on the wire (the controller's last command written before
  // t_k: without a rate error its answer to x_k-1; rig::SampleClocks) and integrates
  // [t_k, t_k+1) with it while the controller computes its answer to x_k, which is on the wire
  // for t_k+1. Sample instants are the plant's sample clock on both sides. x_k
  // goes out first (it depends only on the past) and the wire wakes the controller with it, so
  // that the two processes overlap instead of taking turns; the bookkeeping of sample k-1
  // (its record, its timing) is done while the controller computes.
  int run_lockstep() {
    const std::int64_t timeout = clocks_.attach_timeout_ns;
    const auto decimation = static_cast<std::uint64_t>(cfg_.rig.telemetry_decimation);
    PlantRecord last{};
    bool last_pending = false;  // built, not yet queued
    std::int64_t last_wall = 0;
    for (std::uint64_t k = 0; k < total_ && !rig::stop_requested(); ++k) {
      const auto sample_ns = static_cast<std::int64_t>(k) * period_ns_;
      // The controller's commands written before this sample: the newest is on the wire now.
      const std::uint64_t commands = clocks_.controller_frames_before(k);
      const double t = sim_.time_s();
      apply_changes(t);  // before x_k goes out, as in real time (the load force sensor)
      write_sensors(k, sample_ns);
      const std::int64_t wall = monotonic_ns();
      if (k > 0) {
        stats_.record(0, wall - last_wall, period_ns_);  // sample k-1, from x_k-1 out to x_k out
        if ((k - 1) % decimation == 0) rec_.push_waiting(last);
        last_pending = false;
        if (!io_.io->await_peer_frame(commands, timeout, [] { return rig::stop_requested(); })) {
          rec_.event(rig::make_event(rig::Event::kError, t,
                                     "lock-step: no answer from the controller, giving up",
                                     cfg_.rig.attach_timeout_s));
          return 3;
        }
        if (rig::stop_requested()) break;
      }
      last_wall = wall;
      // Before the controller's first instant no answer exists yet (one that came in since
      // x_0 went out belongs to a later sample).
      daq::InputFrame in;
      const bool have = commands > 0 &&
                        io_.io->read_inputs(in, t, sample_ns) == daq::IoStatus::kOk &&
                        std::isfinite(in.value[0]);
      const double u = have ? in.value[0] : 0.0;
      // Lock-step telemetry is a pure function of the seed: sample time, no timing columns.
      last = record_of(k, t, sample_ns, sample_ns, in, have, u, !have);
      last_pending = true;
      advance(u);
      cycles_ = k + 1;
      if (sim_.failed()) {
        rec_.push_waiting(last);
        return diverged_exit();
      }
    }
    if (last_pending) {  // the last sample's bookkeeping (a stop may have come before it)
      stats_.record(0, monotonic_ns() - last_wall, period_ns_);
      if (last.k % decimation == 0) rec_.push_waiting(last);
    }
    return 0;
  }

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
