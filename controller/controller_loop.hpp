#pragma once
// The controller process's loop: each period read the sensors from the wire, run the control
// law, write the valve current; plant liveness (0 mA and wait when the plant is gone, re-attach
// when it returns); telemetry out through the recorder ring.
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <optional>
#include <thread>

#include "core/cpu_relax.hpp"
#include "controller/control_law.hpp"
#include "controller/edge_phase_lock.hpp"
#include "controller/plant_sample_tracker.hpp"
#include "controller/sensor_guard.hpp"
#include "controller/trigger_grid.hpp"
#include "daq/heartbeat.hpp"
#include "daq/reattaching_wire.hpp"
#include "rig/process.hpp"
#include "rig/process_skeleton.hpp"
#include "rig/recorder.hpp"

namespace hil::control {

/// One row of controller.csv.
struct ControllerRecord {
  std::uint64_t k;
  double t_s;
  std::int64_t stamp_ns;
  std::uint64_t sensor_seq;
  double sensor_age_us;
  std::array<double, 5> meas;  ///< position, velocity, load pressure, spool position, load force
  double x_d;                  ///< reference
  double error_measured_m;     ///< x_d at the measurement's instant - measured x1
  double u_ma;
  std::uint8_t phase;  ///< Phase
  std::uint8_t trusted;
  std::uint8_t flags;  ///< OR of the sensor channels' ChannelFlag bits
  Theta theta;
  std::array<double, 3> condition;
  double latency_us;
  double exec_us;
  // The wire's counters so far (telemetry, for the scope): held reads, frames overwritten
  // unread, backend errors.
  std::uint64_t wire_stale_reads = 0, wire_lost_frames = 0, wire_errors = 0;
  std::uint64_t changes = 0;  ///< scheduled and live changes applied so far
  /// CLOCK_MONOTONIC of this sample instant (the deadline; own time t_s is of it), before the
  /// wake-up's lateness and the law's time that stamp_ns includes (lock-step: the same).
  std::int64_t instant_ns = 0;
};

// Which sensor channels carry ADC noise (only those can be judged frozen).
inline std::array<bool, kSensorChannels> noisy_channels(const rig::ExperimentSettings& cfg) {
  std::array<bool, kSensorChannels> noisy{};
  for (int i = 0; i < kSensorChannels; ++i) noisy[i] = cfg.wire.sensors[i].noise_lsb > 0.0;
  return noisy;
}

// The plant's heartbeat as the controller knows it: an edge each of our periods, at the
// configured phase and rate error. A plant writes late by a quarter period now and then (a
// stall beyond), by a twentieth read after read: the bounds that counted the most samples
// right in the telemetry of two 20 s runs at 100 ppm (8 and 10 of 12165 and 14102 reads
// outside stall windows miscounted, 4 and 6 mis-aged; by the line's level alone 20 and 878,
// 13 and 540).
inline BeatTiming beat_timing(const rig::ExperimentSettings& cfg) {
  const LoopTiming& tm = cfg.control.timing;
  return {cfg.period_s,      tm.beat_age_s,       tm.clock_error,
          tm.sensor_delay_s, 0.25 * cfg.period_s, 0.05 * cfg.period_s};
}

// The sensor guard's view of one read: per channel its code and flags.
inline SensorSample sensor_sample(daq::IoStatus st, const daq::InputFrame& in,
                                  bool plant_lost) noexcept {
  SensorSample s;
  s.status = st == daq::IoStatus::kOk       ? ReadStatus::kOk
             : st == daq::IoStatus::kNoData ? ReadStatus::kNoData
                                            : ReadStatus::kError;
  s.plant_lost = plant_lost;
  for (int i = 0; i < kSensorChannels; ++i) {
    s.channel[i] = {in.code[i], (in.flags[i] & daq::kSaturated) != 0,
                    (in.flags[i] & daq::kNotANumber) != 0, (in.flags[i] & daq::kDropped) != 0};
  }
  return s;
}

class ControllerLoop final : public rig::SideLoop {
 public:
  ControllerLoop(const rig::ExperimentSettings& cfg, ControlLaw& law, rig::SideIo& io,
                 rig::Recorder<ControllerRecord>& rec)
      : cfg_(cfg),
        law_(law),
        io_(io),
        rec_(rec),
        guard_(cfg.control.guard, noisy_channels(cfg)),
        tracker_(beat_timing(cfg)),
        clocks_(rig::SampleClocks::of(cfg)),
        period_ns_(clocks_.period_ns),
        // This computer's clock: the configured rate error against the plant's.
        own_period_ns_(clocks_.controller_period_ns),
        stall_ns_(clocks_.watchdog_ns),
        // After the plant's sample instant: a phase of our own clock, or the trigger's delay.
        phase_ns_(clocks_.phase_ns),
        total_(clocks_.controller_samples),
        inbox_(cfg.schedule),
        adc_(rig::live_settings_of(cfg).sensors) {}

  int run() override {
    rec_.event(rig::make_event(rig::Event::kInfo, 0.0, "controller loop started",
                               static_cast<double>(total_)));
    const int rc = cfg_.mode == rig::RunMode::kLockstep          ? run_lockstep()
                   : cfg_.wire.sync == rig::SyncMode::kTriggered ? run_triggered()
                                                                 : run_realtime();
    rec_.event(rig::make_event(rig::Event::kInfo, t_last_, "controller loop stopped",
                               static_cast<double>(k_)));
    return rc;
  }
  const rig::TimingStats& stats() const override { return stats_; }
  std::uint64_t safe_events() const override { return safe_events_; }
  rig::LiveInbox& inbox() override { return inbox_; }

  void summarize(rig::Json& j) const override {
    j.value("controller_mode", control_mode_name(cfg_.control.mode));
    const Theta& th = law_.identifier().theta();
    j.begin_object("theta_estimate");
    for (int i = 0; i < kThetaCount; ++i) j.value(kThetaNames[i], th[i]);
    j.end_object();
    const auto& c = law_.identifier().condition();
    j.begin_object("identification")
        .value("updates", static_cast<long long>(law_.identifier().updates()))
        .value("trusted", law_.identifier().trusted())
        .value("cond2", c[0])
        .value("cond3", c[1])
        .value("cond4", c[2])
        .end_object();
    j.value("write_errors", static_cast<unsigned long long>(write_errors_))
        .value("held_samples", static_cast<unsigned long long>(held_samples_))
        .value("clock_error_ppm", cfg_.wire.clock_error_ppm)
        .value("phase_lock_spread_us", static_cast<double>(lock_spread_ns_) * 1e-3)
        .value("phase_lock_attempts", lock_attempts_);
  }

  // @rt One sample instant of this computer: read the sensors and the plant's heartbeat line,
  // judge the sample, run the law (or hold the output on a sample the heartbeat says is not
  // new), write the valve current and our heartbeat, record. t: own time; wake_ns: own clock.
  void cycle(double t, std::int64_t deadline_ns, std::int64_t wake_ns) noexcept {
    const bool lockstep = cfg_.mode == rig::RunMode::kLockstep;
    // Lock-step times one cycle in kTimedEvery (its telemetry has no wall-clock columns).
    const bool timed = !lockstep || k_ % rig::TimingStats::kTimedEvery == 0;
    const std::int64_t entered_ns = !lockstep ? wake_ns : timed ? monotonic_ns() : 0;
    apply_changes(t);
    daq::InputFrame in;
    const daq::IoStatus st = io_.io->read_inputs(in, t, wake_ns);
    Measurement m{in.value[0], in.value[1], in.value[2], in.value[3], in.value[4]};
    std::uint8_t flags = 0;
    for (int i = 0; i < rig::kSensorCount; ++i) flags |= in.flags[i];
    const bool toggled = st == daq::IoStatus::kOk && heartbeat_.sample(in.heartbeat, wake_ns);
    const bool first = st == daq::IoStatus::kOk && !sampled_;
    const double late_s = static_cast<double>(wake_ns - deadline_ns) * 1e-9;
    // Which plant sample this is, from the line's level and our clock: new or the same again,
    // and whether the plant wrote it late.
    const PlantSampleTracker::Read found =
        st == daq::IoStatus::kOk ? tracker_.read(t, late_s, toggled) : PlantSampleTracker::Read{};
    const bool fresh = first || found.new_samples > 0;
    sampled_ = sampled_ || st == daq::IoStatus::kOk;
    // Plant gone or stalled: its heartbeat stopped. 0 mA and wait.
    const bool plant_lost = st == daq::IoStatus::kOk && heartbeat_.silent_ns(wake_ns) > stall_ns_;
    const SensorVerdict verdict = guard_.assess(sensor_sample(st, in, plant_lost));
    // When this sample was taken is known only when neither side stalled around it: our read
    // on time one period after the last, one new plant sample that the plant did not write
    // late, and the same for the read before (a plant catching up after a stall, which ours often
    // coincides with, may not have caught up at the first read: a read 9 ms late saw a 9 ms old
    // sample and moved theta22 by 18 %). The identifier learns only from such samples and bridges
    // between them.
    const bool own_stall = wake_ns - deadline_ns > period_ns_ / 2 || (k_ > 0 && k_ != last_k_ + 1);
    const bool clean = (first || (found.new_samples == 1 && found.behind == 0)) && !own_stall;
    const bool timely = clean && last_clean_;
    last_clean_ = clean;
    last_k_ = k_;
    ControlOutput out;
    const bool acted = fresh || !verdict.control_ok;
    if (acted) {
      out = law_.update(t, m, verdict,
                        {late_s, static_cast<double>(found.behind) * cfg_.plant.period_s, timely});
    } else {
      // The same plant sample again (the clocks slipped, or the plant stalled). Hold the
      // output rather than act, or learn, twice on one sample.
      if (verdict.suspect_samples > 0) law_.forget_run(t, verdict.suspect_samples);
      out = last_out_;
      out.reference = law_.reference().evaluate(t);
      out.measured_error_m = law_.measured_error(
          t, m, {late_s, static_cast<double>(found.behind) * cfg_.plant.period_s, false});
      ++held_samples_;
    }
    std::array<double, daq::kMaxChannels> cmd{};
    cmd[0] = out.u_ma;
    // The write's stamp: our clock, or in lock-step the sample clock (a pure function of k).
    const std::int64_t now = lockstep ? deadline_ns : monotonic_ns();
    beat_ = !beat_;
    const bool written = io_.io->write_outputs(cmd, beat_, now) == daq::IoStatus::kOk;
    // The command is out: the learning it did not need, then the record of what happened.
    if (acted) {
      law_.finish(out);
      last_out_ = out;
    }
    if (!written && write_errors_++ == 0) {
      rec_.event(rig::make_event(rig::Event::kError, t, "wire write error (driver)", 0.0));
    }
    record_transitions(t, out, verdict, flags);
    const std::int64_t done = timed ? monotonic_ns() : 0;
    // Lock-step passes the sample clock as wake_ns: its execution time starts at entered_ns.
    if (timed) {
      stats_.record(wake_ns - deadline_ns, done - entered_ns, period_ns_);
    } else {
      stats_.record_untimed(wake_ns - deadline_ns, period_ns_);
    }
    if (k_ % static_cast<std::uint64_t>(cfg_.rig.telemetry_decimation) == 0) {
      ControllerRecord r{k_,
                         t,
                         now,
                         in.seq,
                         static_cast<double>(in.age_ns) / 1e3,
                         {m.position_m, m.velocity_m_per_s, m.load_pressure_pa, m.spool_position_m,
                          m.load_force_n},
                         out.reference[0],
                         out.measured_error_m,
                         out.u_ma,
                         static_cast<std::uint8_t>(out.phase),
                         static_cast<std::uint8_t>(out.trusted),
                         flags,
                         out.theta,
                         {out.condition[0], out.condition[1], out.condition[2]},
                         static_cast<double>(wake_ns - deadline_ns) / 1e3,
                         static_cast<double>(done - wake_ns) / 1e3};
      const daq::WireCounters& wc = io_.io->counters();
      r.wire_stale_reads = wc.stale_reads;
      r.wire_lost_frames = wc.lost_frames;
      r.wire_errors = wc.errors;
      r.changes = inbox_.applied_count();
      r.instant_ns = deadline_ns;
      if (lockstep) {
        // Lock-step telemetry is a pure function of the seed: no wall-clock columns.
        r.stamp_ns = deadline_ns;  // the sample instant on the plant's sample clock
        r.sensor_age_us = r.latency_us = r.exec_us = 0.0;
        rec_.push_waiting(r);
      } else {
        rec_.try_push(r);
      }
    }
    t_last_ = t;
    ++k_;
  }

 private:
  // @rt The changes due at this sample boundary (scheduled, or live from the console): the
  // reference and the gains go to the law, the sensors' noise and faults to our ADC.
  void apply_changes(double t) noexcept {
    for (auto due = inbox_.take(t); due.settings != nullptr; due = inbox_.take(t)) {
      const rig::LiveSettings& s = *due.settings;
      law_.retune(s.reference, s.pid, s.gains);
      if (!rig::retune_inputs(*io_.io, s.sensors, adc_)) {
        rec_.event(rig::make_event(rig::Event::kWarn, t,
                                   "ADC noise and faults cannot change on this backend", 0.0));
      }
      std::array<bool, kSensorChannels> noisy{};
      for (int i = 0; i < kSensorChannels; ++i) noisy[i] = adc_.noise_lsb[i] > 0.0;
      guard_.set_noisy(noisy);
      rec_.event(rig::make_event(rig::Event::kInfo, t,
                                 due.live ? "live change applied" : "scheduled change applied",
                                 static_cast<double>(due.number)));
    }
  }

  // @rt Events for the changes of this period: safe state, trust, hand-over, estimator.
  void record_transitions(double t, const ControlOutput& out, const SensorVerdict& v,
                          std::uint8_t flags) noexcept {
    const bool safe = out.phase == Phase::kSafe;
    if (safe != safe_) {
      safe_ = safe;
      if (safe) {
        ++safe_events_;
        const char* why = v.fault == SensorFault::kNone ? "non-finite state: safe output 0 mA"
                                                        : sensor_fault_text(v.fault);
        rec_.event(
            rig::make_event(v.fault == SensorFault::kNoData ? rig::Event::kInfo : rig::Event::kWarn,
                            t, why, static_cast<double>(flags)));
      } else {
        rec_.event(
            rig::make_event(rig::Event::kInfo, t, "valid sensor data: control resumed", 0.0));
      }
    } else if (!safe && v.fault != SensorFault::kNone && v.fault != last_fault_) {
      // Fit to control with, not to identify from (dropped updates).
      rec_.event(rig::make_event(rig::Event::kWarn, t, sensor_fault_text(v.fault),
                                 static_cast<double>(flags)));
    }
    last_fault_ = v.fault;
    const bool frozen = law_.identifier().frozen();
    if (frozen != estimator_frozen_ && identifies()) {
      estimator_frozen_ = frozen;
      rec_.event(
          rig::make_event(frozen ? rig::Event::kWarn : rig::Event::kInfo, t,
                          frozen ? "estimator frozen" : "estimator resumed with restarted filters",
                          static_cast<double>(law_.identifier().updates())));
    }
    if (out.trusted && !trusted_logged_) {
      trusted_logged_ = true;
      rec_.event(rig::make_event(rig::Event::kInfo, t,
                                 "identifier trusted by the excitation monitor", out.condition[1]));
    }
    if (out.phase == Phase::kBackstepping && !backstepping_logged_) {
      backstepping_logged_ = true;
      rec_.event(rig::make_event(rig::Event::kInfo, t, "backstepping in control", 0.0));
    }
  }

  bool identifies() const noexcept {
    const ControlMode m = cfg_.control.mode;
    return m == ControlMode::kIdentify || m == ControlMode::kAdaptive ||
           (m == ControlMode::kBackstepping && cfg_.control.identify_in_backstepping);
  }

  // Waits (before the loop) for an edge of the plant's heartbeat line, sleeping between reads
  // until the line can be read, then spinning on it (poll_plant_edge); returns the edge's time
  // on our clock and the line's level after it in `level`, or 0 if no edge came within
  // rig.attach_timeout_s.
  std::int64_t await_plant_edge(bool& level) noexcept {
    const std::int64_t give_up = monotonic_ns() + clocks_.attach_timeout_ns;
    // The digital line alone: no ADC conversion, no wire counters for a poll.
    for (std::int64_t now = monotonic_ns(); io_.io->read_heartbeat(level) != daq::IoStatus::kOk;
         now = monotonic_ns()) {
      if (now >= give_up || rig::stop_requested()) return 0;
      rig::sleep_until(now + 1'000'000);
    }
    return poll_plant_edge(level, give_up);
  }

  // The time of the plant's latest heartbeat edge, locked from EdgePhaseLock::kEdges edges
  // (EdgePhaseLock); 0 if no edge came.
  std::int64_t lock_to_plant_edges() noexcept {
    for (int attempt = 0; attempt < 5 && !rig::stop_requested(); ++attempt) {
      bool level = false;
      std::array<std::int64_t, EdgePhaseLock::kEdges> seen{};
      for (auto& e : seen) {
        e = await_plant_edge(level);
        if (e == 0) return 0;
      }
      const EdgePhaseLock::Result r =
          EdgePhaseLock::lock(seen, period_ns_, lock_cluster_ns(attempt));
      lock_spread_ns_ = r.spread_ns;
      lock_attempts_ = attempt + 1;
      if (r.locked) return r.edge_ns;  // else no majority on one phase: again
    }
    return 0;
  }
  // The poll and wake-up jitter here. Over DDS the edges also carry the network's (its p99 was
  // 250-390 us, and a restarted controller failed five locks of 20 us in a row): after three
  // narrow attempts the lock takes a 200 us cluster (its earliest edge is then a less certain
  // phase, so the narrow one goes first).
  std::int64_t lock_cluster_ns(int attempt) const noexcept {
    return cfg_.wire.kind == rig::WireKind::kDds && attempt >= 3 ? 200'000 : 20'000;
  }

  // Our own clock: start controller_phase of a period after an edge of the plant's heartbeat
  // (as an operator starts the controller computer against a running plant), then every
  // own_period_ns (the nominal period with this computer's rate error). Own time t = k h.
  int run_realtime() {
    const std::int64_t edge = lock_to_plant_edges();
    if (edge == 0) {
      if (rig::stop_requested()) return 0;
      rec_.event(rig::make_event(rig::Event::kError, 0.0, "no heartbeat from the plant", 0.0));
      return 3;
    }
    const std::int64_t first = edge + phase_ns_;
    rig::PeriodicTimer timer(first, own_period_ns_,
                             clocks_.spin_ns);
    while (!rig::stop_requested()) {
      const std::int64_t deadline = timer.wait(stats_);
      const std::int64_t wake = monotonic_ns();
      const auto k = static_cast<std::uint64_t>((deadline - first) / own_period_ns_);
      if (k >= total_) break;
      k_ = k;  // skipped periods still pass on our clock
      note_reattachment();
      cycle(static_cast<double>(k) * cfg_.period_s, deadline, wake);
    }
    return 0;
  }

  // Like a card with an external trigger: each sample trigger_delay_us after an edge of the
  // plant's heartbeat line (its sample pulse), which we watch by spinning on the digital input.
  // Without an edge for two periods the controller samples on its own period (held; the plant
  // lost after the watchdog time). Own time t = k h counts periods on the grid of the plant's
  // sample instants (TriggerGrid), whose phase comes from the lock (the earliest of the densest
  // cluster of edges, as for free clocks: a first edge seen late would offset the grid).
  int run_triggered() {
    const std::int64_t edge = lock_to_plant_edges();
    if (edge == 0) {
      if (rig::stop_requested()) return 0;
      rec_.event(rig::make_event(rig::Event::kError, 0.0, "no heartbeat from the plant", 0.0));
      return 3;
    }
    bool level = false;
    (void)io_.io->read_heartbeat(level);
    TriggerGrid grid(period_ns_, edge + phase_ns_);
    std::int64_t deadline = grid.grid_ns();
    bool sampled_once = false;
    for (std::uint64_t k = 0; k < total_ && !rig::stop_requested(); sampled_once = true) {
      if (sampled_once) {
        // The next edge, or the period we would have waited for it.
        const std::int64_t seen =
            poll_plant_edge(level, grid.grid_ns() - phase_ns_ + 2 * period_ns_);
        const TriggerGrid::Count c = seen != 0 ? grid.on_edge(seen + phase_ns_) : grid.on_silence();
        if (c.periods <= 0) continue;
        deadline = c.deadline_ns;
        k += static_cast<std::uint64_t>(c.periods);
        if (k >= total_) break;
      }
      rig::wait_until(deadline, clocks_.spin_ns);
      k_ = k;
      note_reattachment();
      cycle(static_cast<double>(k) * cfg_.period_s, deadline, monotonic_ns());
    }
    return 0;
  }

  // @rt Spins on the plant's heartbeat line until it leaves `level` (returns the time on our
  // clock, and the new level in `level`) or until give_up_ns or a stop (returns 0).
  std::int64_t poll_plant_edge(bool& level, std::int64_t give_up_ns) noexcept {
    for (std::int64_t now = monotonic_ns(); now < give_up_ns && !rig::stop_requested();
         now = monotonic_ns()) {
      bool l = level;
      if (io_.io->read_heartbeat(l) == daq::IoStatus::kOk && l != level) {
        level = l;
        return now;
      }
      cpu_relax();
    }
    return 0;
  }

  // Telemetry only: the wire model says when it re-attached to a restarted plant's segment.
  void note_reattachment() noexcept {
    if (io_.reattaching == nullptr) return;
    const std::uint64_t n = io_.reattaching->reattachments();
    if (n == reattachments_) return;
    reattachments_ = n;
    rec_.event(rig::make_event(rig::Event::kInfo, t_last_, "wire re-attached to a restarted plant",
                               static_cast<double>(n)));
  }

  // Alternate with the plant: its sample k, then ours, on the plant's sample clock k h.
  int run_lockstep() {
    daq::VirtualWire& wire = *io_.wire;
    const std::int64_t timeout = clocks_.attach_timeout_ns;
    const rig::SampleClocks& clocks = clocks_;
    for (;;) {
      // Our sample instant on the plant's clock, and the plant's newest frame then (past its
      // last sample the run is over).
      const std::uint64_t frame = clocks.plant_frame_at(k_);
      if (frame > total_ || rig::stop_requested()) break;
      const bool got = wire.await_frame(frame, timeout, [] { return rig::stop_requested(); });
      if (rig::stop_requested()) break;
      if (!got) {
        rec_.event(rig::make_event(rig::Event::kError, t_last_,
                                   "lock-step: no sensor frame from the plant", 0.0));
        return 3;
      }
      const std::int64_t sample_ns = clocks.instant_ns(k_);
      cycle(static_cast<double>(k_) * cfg_.period_s, sample_ns, sample_ns);  // wakes the plant
    }
    return 0;
  }

  const rig::ExperimentSettings& cfg_;
  ControlLaw& law_;
  rig::SideIo& io_;
  rig::Recorder<ControllerRecord>& rec_;
  SensorGuard guard_;
  PlantSampleTracker tracker_;
  daq::HeartbeatMonitor heartbeat_;
  rig::SampleClocks clocks_;  // the run's timing, derived once
  std::int64_t period_ns_;
  std::int64_t own_period_ns_;
  std::int64_t stall_ns_;
  std::int64_t phase_ns_;
  std::uint64_t total_;
  rig::LiveInbox inbox_;
  rig::LiveSettings::Adc adc_;  // the sensors' noise and faults in force
  rig::TimingStats stats_;
  std::uint64_t k_ = 0, last_k_ = 0;
  bool last_clean_ = true;  // the last read was on time and saw a new plant sample
  double t_last_ = 0.0;
  ControlOutput last_out_{};
  bool beat_ = false, sampled_ = false;
  bool safe_ = false, trusted_logged_ = false, backstepping_logged_ = false;
  bool estimator_frozen_ = false;
  SensorFault last_fault_ = SensorFault::kNone;
  std::uint64_t safe_events_ = 0;
  std::uint64_t write_errors_ = 0;
  std::uint64_t held_samples_ = 0;
  std::uint64_t reattachments_ = 0;
  std::int64_t lock_spread_ns_ = 0;  // telemetry: the spread of the lock's edge phases
  int lock_attempts_ = 0;
};

/// @nonrt One row of the CSV (on the recorder's writer thread).
void format_controller_record(std::FILE* f, const ControllerRecord& r);
/// @nonrt The same fields as numbers, for the live scope's tap.
void controller_scope_values(rig::ScopeFrame& f, const ControllerRecord& r);

/// CSV header of controller.csv (documented in docs/telemetry.md).
const char* controller_csv_header();

/// @nonrt Runs the whole process after set-up; returns the exit code.
int run_controller(rig::ProcessContext& ctx);

/// The executable: its name, role and help text, and run_controller.
extern const rig::ProcessRole kRole;

}  // namespace hil::control
