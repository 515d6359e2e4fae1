#include "plant_process/plant_loop.hpp"

#include <cmath>
#include <memory>

#include "plant_sim/command_watchdog.hpp"
#include "rig/csv_row.hpp"
#include "rig/process_skeleton.hpp"
#include "rig/scope_tap.hpp"

namespace hil::plant {

void PlantLoop::cycle(std::uint64_t k, std::int64_t deadline_ns, std::int64_t wake_ns) noexcept {
  const double t = sim_.time_s();
  apply_changes(t);
  daq::InputFrame& in = in_;  // a member: not cleared every period
  const daq::IoStatus st = io_.io->read_inputs(in, t, wake_ns);
  const bool have = st == daq::IoStatus::kOk && commands_finite(in);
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
  const double u = watchdog_.applied(valve_of(in));
  hand_commands(in, watchdog_.safe());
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

int PlantLoop::run() {
  log_start();
  rec_.event(
      rig::make_event(rig::Event::kInfo, 0.0, "plant loop started", static_cast<double>(total_)));
  const int rc = cfg_.mode == rig::RunMode::kLockstep ? run_lockstep() : run_realtime();
  rec_.event(rig::make_event(rig::Event::kInfo, sim_.time_s(), "plant loop stopped",
                             static_cast<double>(cycles_)));
  log_.info("plant done: {} cycles, safe-state events {}", cycles_, watchdog_.safe_events());
  return rc;
}

void PlantLoop::summarize(rig::Json& j) const {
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

void PlantLoop::log_start() const {
  log_.info("experiment '{}' mode {} period {} s duration {} s seed {}; wire {}", cfg_.name,
            rig::mode_name(cfg_.mode), cfg_.plant.period_s, cfg_.duration_s, cfg_.seed,
            io_.io->where().empty() ? cfg_.wire.device : io_.io->where());
}

void PlantLoop::advance(double u) noexcept {
  sim_.advance(u);
  for (PlantMessage m; sim_.take_message(m);) {
    rec_.event(rig::make_event(m.error ? rig::Event::kError : rig::Event::kWarn, sim_.time_s(),
                               m.text, 0.0));
  }
}

int PlantLoop::diverged_exit() noexcept {
  const double t = sim_.time_s();
  rec_.event(rig::make_event(rig::Event::kError, t, sim_.failure(), 0.0));
  diverged_at_s_ = t;
  return kDivergedExit;
}

void PlantLoop::apply_changes(double t) noexcept {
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

PlantRecord PlantLoop::record_of(std::uint64_t k, double t, std::int64_t stamp_ns,
                                 std::int64_t instant_ns, const daq::InputFrame& in, bool have,
                                 double u, bool safe) const noexcept {
  const auto& x = sim_.state();
  PlantRecord r{
      .k = k,
      .t_s = t,
      .stamp_ns = stamp_ns,
      .x = {x[0], x[1], x[2], x[3]},
      .load_force_n = sim_.load_force_n(),
      .u_command_ma = have ? valve_of(in) : NAN,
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

std::int64_t PlantLoop::write_sensors(std::uint64_t k, std::int64_t now) noexcept {
  // Each sensor signal from its source (the signal table's routes).
  const auto& x = sim_.state();
  const auto recorded = sim_.recorded();
  auto& out = out_;
  const auto& routes = cfg_.plant.sensor_routes;
  for (std::size_t j = 0; j < routes.size() && j < out.size(); ++j) {
    const plant::SensorRoute& r = routes[j];
    switch (r.kind) {
      case plant::SensorRoute::Kind::kOutput:
        out[j] = r.index < 4 ? x[static_cast<Eigen::Index>(r.index)] : sim_.load_force_n();
        break;
      case plant::SensorRoute::Kind::kRecorded:
        out[j] = r.index < recorded.size() ? recorded[r.index] : NAN;
        break;
      case plant::SensorRoute::Kind::kConstant:
        out[j] = r.constant;
        break;
    }
  }
  const bool beat = ((k / per_beat_) & 1u) != 0;
  if (io_.io->write_outputs(out, beat, now) != daq::IoStatus::kOk && write_errors_++ == 0) {
    rec_.event(
        rig::make_event(rig::Event::kError, sim_.time_s(), "wire write error (driver)", 0.0));
  }
  return now;
}

int PlantLoop::run_realtime() {
  const std::int64_t start = monotonic_ns() + 1'000'000;
  const auto tail_max = static_cast<std::uint64_t>(cfg_.rig.attach_timeout_s / cfg_.plant.period_s);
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

int PlantLoop::run_lockstep() {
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
    daq::InputFrame& in = in_;
    const bool have = commands > 0 && io_.io->read_inputs(in, t, sample_ns) == daq::IoStatus::kOk &&
                      commands_finite(in);
    const double u = have ? valve_of(in) : 0.0;
    hand_commands(in, !have);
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

}  // namespace hil::plant
