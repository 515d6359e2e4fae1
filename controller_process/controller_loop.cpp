#include "controller_process/controller_loop.hpp"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <optional>
#include <thread>

#include "rig/csv_row.hpp"
#include "rig/process_skeleton.hpp"
#include "rig/record_groups.hpp"
#include "rig/recorder.hpp"
#include "rig/scope_tap.hpp"

namespace hil::control {

int ControllerLoop::run() {
  // The law's step is timed in real time; lock-step's telemetry is a pure function of the seed.
  law_.time_steps_with(s_.mode == rig::RunMode::kLockstep ? nullptr : &monotonic_ns);
  rec_.event(rig::make_event(rig::Event::kInfo, 0.0, "controller loop started",
                             static_cast<double>(total_)));
  const int rc = s_.mode == rig::RunMode::kLockstep     ? run_lockstep()
                 : s_.sync == rig::SyncMode::kTriggered ? run_triggered()
                                                        : run_realtime();
  rec_.event(rig::make_event(rig::Event::kInfo, t_last_, "controller loop stopped",
                             static_cast<double>(k_)));
  return rc == 0 && law_faults_ > 0 ? kLawFaultExit : rc;
}

std::string ControllerLoop::law_fault_text() const {
  if (law_faults_ == 0) return "";
  char text[200];
  std::snprintf(text, sizeof text,
                "the law %s at t = %.3f s (%llu faulted periods): the run "
                "ended in the safe state",
                law_threw_ ? "threw" : "returned a non-finite current", first_law_fault_s_,
                static_cast<unsigned long long>(law_faults_));
  return text;
}

void ControllerLoop::summarize(rig::Json& j) const {
  j.value("controller_mode", control_mode_name(s_.control.mode));
  const LawTimingStats& lt = law_.law_timing();
  // The law's own step (real time; lock-step does not time it): execution and budget.
  j.begin_object("law")
      .value("name", law_.law_name())
      .value("timed_steps", static_cast<unsigned long long>(lt.steps))
      .value("mean_us", lt.steps > 0 ? static_cast<double>(lt.total_ns) / lt.steps * 1e-3 : 0.0)
      .value("max_us", static_cast<double>(lt.max_ns) * 1e-3)
      .value("budget_us", s_.control.law_budget_us)
      .value("over_budget", static_cast<unsigned long long>(lt.over_budget))
      .value("faults", static_cast<unsigned long long>(law_faults_))
      .end_object();
  // What the tracking figures compare (the summary's): x_d_m (the rig's reference, or the
  // law's own) against the true value of the output signal.
  const LawDescription* own = s_.control.law;
  const bool declared = own != nullptr && s_.control.mode == ControlMode::kExternal;
  j.begin_object("tracks")
      .value("reference", declared && own->needs.reference != nullptr
                              ? ("law_" + std::string(own->needs.reference)).c_str()
                              : "x_d")
      .value("output", declared && own->needs.output != nullptr ? own->needs.output : "position")
      .end_object();
  if (law_faults_ > 0) j.value("ending", law_fault_text());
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
      .value("cond4", c[2]);
  // Per row (2, 3, 4): directions held as too weakly excited, and the weakest direction's
  // information over the noise's.
  const auto& held = law_.identifier().held_directions();
  const auto snr = law_.identifier().weakest_snr();
  j.value("held_directions_row2", held[0])
      .value("held_directions_row3", held[1])
      .value("held_directions_row4", held[2])
      .value("weakest_snr_row2", snr[0])
      .value("weakest_snr_row3", snr[1])
      .value("weakest_snr_row4", snr[2])
      .end_object();
  // identification.per_axis: each actuator's estimate and monitor.
  const auto& axes = law_.axis_identifiers();
  if (axes.size() > 0) j.begin_object("identification_axes");
  for (std::size_t a = 0; a < axes.size(); ++a) {
    const auto& id = axes.identifier(a);
    j.begin_object(axes.axis(a).name.c_str());
    for (int i = 0; i < kThetaCount; ++i) j.value(kThetaNames[i], id.theta()[i]);
    j.value("updates", static_cast<long long>(id.updates()))
        .value("trusted", id.trusted())
        .value("cond2", id.condition()[0])
        .value("cond3", id.condition()[1])
        .value("cond4", id.condition()[2])
        .end_object();
  }
  if (axes.size() > 0) j.end_object();
  j.value("write_errors", static_cast<unsigned long long>(write_errors_))
      .value("held_samples", static_cast<unsigned long long>(held_samples_))
      .value("clock_error_ppm", s_.clock_error_ppm)
      .value("phase_lock_spread_us", static_cast<double>(lock_spread_ns_) * 1e-3)
      .value("phase_lock_attempts", lock_attempts_);
}

void ControllerLoop::cycle(double t, std::int64_t deadline_ns, std::int64_t wake_ns) noexcept {
  const bool lockstep = s_.mode == rig::RunMode::kLockstep;
  // Lock-step times one cycle in kTimedEvery (its telemetry has no wall-clock columns).
  const bool timed = !lockstep || k_ % rig::TimingStats::kTimedEvery == 0;
  const std::int64_t entered_ns = !lockstep ? wake_ns : timed ? monotonic_ns() : 0;
  apply_changes(t);
  daq::InputFrame& in = in_;  // a member: 32 channels are not cleared every period
  const daq::IoStatus st = io_.io->read_inputs(in, t, wake_ns);
  const auto& ch = s_.measured;
  const auto value = [&in](int c) { return c >= 0 ? in.value[c] : 0.0; };
  const Measurement m{value(ch[0]), value(ch[1]), value(ch[2]), value(ch[3]), value(ch[4])};
  std::uint8_t flags = 0;
  for (const std::size_t c : s_.guarded) flags |= in.flags[c];
  const bool toggled = st == daq::IoStatus::kOk && heartbeat_.sample(in.heartbeat, wake_ns);
  const bool first = st == daq::IoStatus::kOk && !sampled_;
  const double late_s = static_cast<double>(wake_ns - deadline_ns) * 1e-9;
  // Which plant sample this is, from the line's level and our clock: new or the same again,
  // and whether the plant wrote it late.
  const PlantSampleTracker::Read found =
      st == daq::IoStatus::kOk ? tracker_.read(t, late_s, toggled) : PlantSampleTracker::Read{};
  sampled_ = sampled_ || st == daq::IoStatus::kOk;
  // Plant gone or stalled: its heartbeat stopped. 0 mA and wait.
  const bool plant_lost = st == daq::IoStatus::kOk && heartbeat_.silent_ns(wake_ns) > stall_ns_;
  const SensorVerdict verdict = guard_.assess(sensor_sample(st, in, plant_lost, s_.guarded));
  // Act on it, or hold; learn from it, or not (ReadJudge).
  const ReadJudgement judged =
      judge_.judge(k_, wake_ns - deadline_ns, first, found, verdict.control_ok);
  ControlOutput out;
  const bool acted = judged.acted;
  if (acted) {
    out =
        law_.update(t, m, verdict,
                    {late_s, static_cast<double>(found.behind) * s_.plant_period_s, judged.timely},
                    std::span<const double>(in.value.data(), s_.sensor_count));
  } else {
    // The same plant sample again (the clocks slipped, or the plant stalled). Hold the
    // output rather than act, or learn, twice on one sample.
    if (verdict.suspect_samples > 0) law_.forget_run(t, verdict.suspect_samples);
    out = last_out_;
    if (!law_.tracks_its_own()) {  // a law's own reference holds with its output
      out.reference = law_.reference().evaluate(t);
      out.measured_error_m = law_.measured_error(
          t, m, {late_s, static_cast<double>(found.behind) * s_.plant_period_s, false});
    }
    ++held_samples_;
  }
  auto& cmd = cmd_;
  for (std::size_t c = 0; c < s_.command_count; ++c) cmd[c] = out.commands[c];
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
  if (k_ % static_cast<std::uint64_t>(s_.telemetry_decimation) == 0) {
    if (lockstep) {
      // Lock-step telemetry is a pure function of the seed: the sample instant on the plant's
      // sample clock as the stamp, no wall-clock columns.
      rec_.push_waiting(record_of(t, deadline_ns, deadline_ns, in, 0.0, m, out, flags, 0.0, 0.0));
    } else {
      rec_.try_push(record_of(t, now, deadline_ns, in, static_cast<double>(in.age_ns) / 1e3, m, out,
                              flags, static_cast<double>(wake_ns - deadline_ns) / 1e3,
                              static_cast<double>(done - wake_ns) / 1e3));
    }
  }
  t_last_ = t;
  ++k_;
}

ControllerRecord ControllerLoop::record_of(double t, std::int64_t stamp_ns, std::int64_t instant_ns,
                                           const daq::InputFrame& in, double sensor_age_us,
                                           const Measurement& m, const ControlOutput& out,
                                           std::uint8_t flags, double latency_us,
                                           double exec_us) const noexcept {
  return {
      .k = k_,
      .t_s = t,
      .stamp_ns = stamp_ns,
      .sensor_seq = in.seq,
      .sensor_age_us = sensor_age_us,
      .meas = recorded(m),
      .x_d = out.reference[0],
      .error_measured_m = out.measured_error_m,
      .u_ma = s_.valve_channel >= 0 ? out.commands[s_.valve_channel]
                                    : std::numeric_limits<double>::quiet_NaN(),
      .phase = static_cast<std::uint8_t>(out.phase),
      .trusted = static_cast<std::uint8_t>(out.trusted),
      .flags = flags,
      .theta = out.theta,
      .condition = {out.condition[0], out.condition[1], out.condition[2]},
      .latency_us = latency_us,
      .exec_us = exec_us,
      .tail = rig::RecordTail::of(io_.io->counters(), inbox_.applied_count(), instant_ns),
      .law_signal_count = static_cast<std::uint8_t>(law_.signal_names().size()),
      .law_signals = out.signals,
      .other_sensor_count = static_cast<std::uint8_t>(s_.other_sensors.size()),
      .other_sensors = other_sensors_of(in),
      .other_command_count = static_cast<std::uint8_t>(s_.other_commands.size()),
      .other_commands = other_commands_of(out),
  };
}

std::array<double, rig::kMaxOtherSensors> ControllerLoop::other_sensors_of(
    const daq::InputFrame& in) const noexcept {
  std::array<double, rig::kMaxOtherSensors> v{};
  for (std::size_t i = 0; i < s_.other_sensors.size() && i < v.size(); ++i) {
    v[i] = in.value[s_.other_sensors[i]];
  }
  return v;
}

std::array<double, daq::kMaxCommandChannels> ControllerLoop::other_commands_of(
    const ControlOutput& out) const noexcept {
  std::array<double, daq::kMaxCommandChannels> v{};
  for (std::size_t i = 0; i < s_.other_commands.size() && i < v.size(); ++i) {
    v[i] = out.commands[s_.other_commands[i]];
  }
  return v;
}

void ControllerLoop::apply_changes(double t) noexcept {
  for (auto due = inbox_.take(t); due.settings != nullptr; due = inbox_.take(t)) {
    const rig::LiveSettings& s = *due.settings;
    law_.retune(s.reference, s.law_values, s.law_mode);
    if (!rig::retune_inputs(*io_.io, s.sensors, adc_)) {
      rec_.event(rig::make_event(rig::Event::kWarn, t,
                                 "ADC noise and faults cannot change on this backend", 0.0));
    }
    guard_.set_noisy(noisy_channels(adc_, s_.guarded));
    rec_.event(rig::make_event(rig::Event::kInfo, t,
                               due.live ? "live change applied" : "scheduled change applied",
                               static_cast<double>(due.number)));
  }
}

void ControllerLoop::record_transitions(double t, const ControlOutput& out, const SensorVerdict& v,
                                        std::uint8_t flags) noexcept {
  const bool safe = out.phase == Phase::kSafe;
  if (out.law_fault != ControlOutput::LawFault::kNone && !safe_) {
    if (law_faults_++ == 0) {
      first_law_fault_s_ = t;
      law_threw_ = out.law_fault == ControlOutput::LawFault::kThrew;
    }
  }
  if (safe != safe_) {
    safe_ = safe;
    if (safe) {
      ++safe_events_;
      const char* why = out.law_fault == ControlOutput::LawFault::kThrew
                            ? "the law threw: safe output 0 mA for the rest of the run"
                        : out.law_fault == ControlOutput::LawFault::kNonFinite
                            ? "the law returned a non-finite current: safe output 0 mA"
                        : v.fault == SensorFault::kNone ? "non-finite state: safe output 0 mA"
                                                        : sensor_fault_text(v.fault);
      rec_.event(
          rig::make_event(v.fault == SensorFault::kNoData ? rig::Event::kInfo : rig::Event::kWarn,
                          t, why, static_cast<double>(flags)));
    } else {
      rec_.event(rig::make_event(rig::Event::kInfo, t, "valid sensor data: control resumed", 0.0));
    }
  } else if (!safe && v.fault != SensorFault::kNone && v.fault != last_fault_) {
    // Fit to control with, not to identify from (dropped updates).
    rec_.event(rig::make_event(rig::Event::kWarn, t, sensor_fault_text(v.fault),
                               static_cast<double>(flags)));
  }
  last_fault_ = v.fault;
  const bool frozen = law_.identifier().frozen();
  if (frozen != estimator_frozen_ && identifies(s_.control)) {
    estimator_frozen_ = frozen;
    rec_.event(
        rig::make_event(frozen ? rig::Event::kWarn : rig::Event::kInfo, t,
                        frozen ? "estimator frozen" : "estimator resumed with restarted filters",
                        static_cast<double>(law_.identifier().updates())));
  }
  if (out.trusted && !trusted_logged_) {
    trusted_logged_ = true;
    rec_.event(rig::make_event(rig::Event::kInfo, t, "identifier trusted by the excitation monitor",
                               out.condition[1]));
  }
  if (out.phase == Phase::kBackstepping && !backstepping_logged_) {
    backstepping_logged_ = true;
    rec_.event(rig::make_event(rig::Event::kInfo, t, "backstepping in control", 0.0));
  }
}

int run_controller(rig::ProcessContext& ctx) {
  const auto& cfg = ctx.cfg;
  auto law = ControlLaw::create(cfg.control);
  if (!law) return rig::fail_startup(ctx, law.error());
  const auto settings = ControllerLoopSettings::of(cfg);
  const std::string header = controller_header(law->signal_names(), settings.other_sensor_names,
                                               settings.other_command_names);
  const rig::TelemetrySpec<ControllerRecord> telemetry{
      "controller.csv",           header.c_str(),
      ControllerFieldList::csv,   ControllerFieldList::scope,
      ControllerFieldList::words, ControllerFieldList::types(),
      rig::controller_group};
  const int rc = rig::run_side<ControllerRecord>(
      ctx, shm::Side::kController, cfg.rig.controller_core, telemetry,
      [&](rig::SideIo& io, rig::Recorder<ControllerRecord>& rec) -> std::unique_ptr<rig::SideLoop> {
        return std::make_unique<ControllerLoop>(settings, *law, io, rec);
      });
  ctx.log->info("controller done");
  return rc;
}

const rig::ProcessRole kRole{
    "controller", "controller",
    "Controller under test: reads the sensors from the wire each period, runs "
    "identification / PID / backstepping / the adaptive loop, writes the valve current.",
    run_controller, rig::Resolve::kController};

}  // namespace hil::control
