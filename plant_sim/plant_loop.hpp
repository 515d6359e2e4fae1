#pragma once
// The plant-simulator process's loop: each period read the valve current from the wire,
// integrate one period, write the sensor signals; watchdog on the controller; telemetry out
// through the recorder ring. Real-time mode keeps its own clock; lock-step alternates with the
// controller over the wire's doorbells.
#include <cmath>
#include <cstdint>
#include <optional>

#include "plant_sim/command_watchdog.hpp"
#include "plant_sim/plant_simulator.hpp"
#include "rig/process.hpp"
#include "rig/process_skeleton.hpp"
#include "rig/recorder.hpp"

namespace hil::plant {

/// One row of plant.csv.
struct PlantRecord {
  std::uint64_t k;
  double t_s;
  std::int64_t stamp_ns;
  std::array<double, 4> x;  ///< true state
  double load_force_n;
  double u_command_ma;  ///< what the wire delivered
  double u_applied_ma;  ///< what the plant used (0 in the safe state)
  std::uint64_t command_seq;
  double command_age_us;
  double latency_us;
  double exec_us;
  std::uint8_t safe;
  Theta theta_true;
};

/// The loop proper; everything it touches was set up before.
class PlantLoop final : public rig::SideLoop {
 public:
  PlantLoop(const rig::ProcessContext& ctx, PlantSimulator& sim, rig::SideIo& io,
            rig::Recorder<PlantRecord>& rec)
      : cfg_(ctx.cfg),
        log_(*ctx.log),
        sim_(sim),
        io_(io),
        rec_(rec),
        period_ns_(static_cast<std::int64_t>(std::llround(cfg_.plant.period_s * 1e9))),
        // The watchdog counts the controller's periods, whatever the plant's own period.
        watchdog_(static_cast<std::int64_t>(std::llround(cfg_.period_s * 1e9)) *
                  cfg_.rig.watchdog_periods),
        total_(static_cast<std::uint64_t>(std::llround(cfg_.duration_s / cfg_.plant.period_s))) {}

  // @rt One period: read u, watchdog, integrate, write sensors, beat, record.
  void cycle(std::uint64_t k, std::int64_t deadline_ns, std::int64_t wake_ns) noexcept {
    const double t = sim_.time_s();
    daq::InputFrame in;
    const daq::IoStatus st = io_.io->read_inputs(in, t, wake_ns);
    const bool have = st == daq::IoStatus::kOk && std::isfinite(in.value[0]);
    // A command older than the watchdog (or none, or garbage) centres the valve.
    const std::int64_t silent_ns = io_.wire != nullptr ? in.age_ns : 0;
    switch (watchdog_.update(have, silent_ns)) {
      case WatchdogTransition::kNone:
        break;
      case WatchdogTransition::kWaiting:
        rec_.event(rig::make_event(rig::Event::kWarn, t,
                                   "waiting for the controller: valve centred (u = 0)",
                                   static_cast<double>(in.age_ns) / 1e6));
        break;
      case WatchdogTransition::kSilent:
        rec_.event(rig::make_event(rig::Event::kWarn, t,
                                   "controller silent: safe state, valve centred (u = 0)",
                                   static_cast<double>(in.age_ns) / 1e6));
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
    const std::size_t changes_before = sim_.changes_applied();
    const auto& x = sim_.step(u);
    if (sim_.changes_applied() != changes_before) {
      rec_.event(rig::make_event(rig::Event::kInfo, sim_.time_s(),
                                 "scheduled parameter change applied",
                                 static_cast<double>(sim_.changes_applied())));
    }
    const std::int64_t now = write_sensors();
    if (liveness_) liveness_->beat(k, now);
    const std::int64_t done = monotonic_ns();
    stats_.record(wake_ns - deadline_ns, done - wake_ns, period_ns_);
    if (k % static_cast<std::uint64_t>(cfg_.rig.telemetry_decimation) == 0) {
      PlantRecord r{k + 1,
                    sim_.time_s(),
                    now,
                    {x[0], x[1], x[2], x[3]},
                    sim_.load_force_n(),
                    have ? in.value[0] : NAN,
                    u,
                    in.seq,
                    static_cast<double>(in.age_ns) / 1e3,
                    static_cast<double>(wake_ns - deadline_ns) / 1e3,
                    static_cast<double>(done - wake_ns) / 1e3,
                    static_cast<std::uint8_t>(watchdog_.safe()),
                    sim_.theta_true()};
      rec_.try_push(r);
    }
  }

  int run() override {
    log_start();
    if (io_.wire != nullptr) {
      auto& h = io_.wire->segment().header();
      liveness_.emplace(h, shm::Side::kPlant, watchdog_.timeout_ns());
      doorbell_controller_.emplace(h, shm::Side::kController);
      doorbell_plant_.emplace(h, shm::Side::kPlant);
    }
    // The initial state is published before the first period, so a controller sees it at once.
    write_initial();
    const std::int64_t epoch = monotonic_ns() + 20'000'000;
    if (io_.wire != nullptr) io_.wire->segment().header().epoch_ns.store(epoch);
    rec_.event(
        rig::make_event(rig::Event::kInfo, 0.0, "plant loop started", static_cast<double>(total_)));
    const bool lockstep = cfg_.mode == rig::RunMode::kLockstep;
    int rc = lockstep ? run_lockstep() : run_realtime(epoch);
    rec_.event(rig::make_event(rig::Event::kInfo, sim_.time_s(), "plant loop stopped",
                               static_cast<double>(cycles_)));
    log_.info("plant done: {} cycles, safe-state events {}", cycles_, watchdog_.safe_events());
    if (liveness_) liveness_->detach();
    if (doorbell_controller_) doorbell_controller_->ring();
    return rc;
  }

  const rig::TimingStats& stats() const override { return stats_; }
  std::uint64_t safe_events() const override { return watchdog_.safe_events(); }

  void summarize(rig::Json& j) const override {
    const auto& v = sim_.validity();
    j.value("duration_s", sim_.time_s()).value("period_s", cfg_.plant.period_s);
    j.begin_object("theta_true");
    for (int i = 0; i < kThetaCount; ++i) j.value(kThetaNames[i], sim_.theta_true()[i]);
    j.end_object();
    j.begin_object("validity")
        .value("samples", static_cast<unsigned long long>(v.samples))
        .value("overpressure_samples", static_cast<unsigned long long>(v.overpressure_samples))
        .value("overpressure_time_s", v.overpressure_time_s)
        .value("first_overpressure_s", v.first_overpressure_s)
        .value("peak_abs_position_m", v.peak_abs_position_m)
        .value("peak_abs_load_pressure_pa", v.peak_abs_load_pressure_pa)
        .value("supply_pressure_pa", sim_.model().params().supply_pressure_pa)
        .end_object();
    j.value("write_errors", static_cast<unsigned long long>(write_errors_));
  }

 private:
  void log_start() const {
    log_.info("experiment '{}' mode {} period {} s duration {} s seed {}; wire {}", cfg_.name,
              rig::mode_name(cfg_.mode), cfg_.plant.period_s, cfg_.duration_s, cfg_.seed,
              io_.wire ? io_.wire->segment().name() : cfg_.wire.device);
  }

  // @rt The sensor signals of the current state onto the wire; returns the write time.
  std::int64_t write_sensors() noexcept {
    const auto& x = sim_.state();
    std::array<double, daq::kMaxChannels> out{};
    out[rig::kPosition] = x[0];
    out[rig::kVelocity] = x[1];
    out[rig::kLoadPressure] = x[2];
    out[rig::kSpoolPosition] = x[3];
    out[rig::kLoadForce] = sim_.load_force_n();
    const std::int64_t now = monotonic_ns();
    if (io_.io->write_outputs(out, now) != daq::IoStatus::kOk && write_errors_++ == 0) {
      rec_.event(
          rig::make_event(rig::Event::kError, sim_.time_s(), "wire write error (driver)", 0.0));
    }
    return now;
  }

  void write_initial() {
    if (cfg_.mode == rig::RunMode::kRealtime) write_sensors();
  }

  // Each period k is due at epoch + k h. After a stall the missed periods run back to back, so
  // plant time keeps up with real time; each records its own lateness.
  int run_realtime(std::int64_t epoch) {
    for (std::uint64_t k = 0; k < total_ && !rig::stop_requested(); ++k) {
      const std::int64_t deadline = epoch + static_cast<std::int64_t>(k) * period_ns_;
      rig::sleep_until(deadline);
      cycle(k, deadline, monotonic_ns());
      cycles_ = k + 1;
    }
    return 0;
  }

  // Plant leads: publish S_k, wake the controller, wait for its answer u_k, integrate.
  int run_lockstep() {
    const std::int64_t slice = 10'000'000;
    std::uint64_t last_cmd = io_.wire->input_published();
    for (std::uint64_t k = 0; k < total_ && !rig::stop_requested(); ++k) {
      write_sensors();
      doorbell_controller_->ring();
      const std::int64_t give_up =
          monotonic_ns() + static_cast<std::int64_t>(cfg_.rig.attach_timeout_s * 1e9);
      const bool answered = doorbell_plant_->wait(
          [&] { return io_.wire->input_published() != last_cmd || rig::stop_requested(); }, 2000,
          slice, give_up);
      if (rig::stop_requested()) break;
      if (!answered) {
        rec_.event(rig::make_event(rig::Event::kError, sim_.time_s(),
                                   "lock-step: no answer from the controller, giving up",
                                   cfg_.rig.attach_timeout_s));
        return 3;
      }
      last_cmd = io_.wire->input_published();
      const std::int64_t now = monotonic_ns();
      cycle_lockstep(k, now);
      cycles_ = k + 1;
    }
    return 0;
  }

  // In lock-step the sensors were written before waiting; the cycle integrates and records.
  void cycle_lockstep(std::uint64_t k, std::int64_t now) noexcept {
    const double t = sim_.time_s();
    daq::InputFrame in;
    const bool have =
        io_.io->read_inputs(in, t, now) == daq::IoStatus::kOk && std::isfinite(in.value[0]);
    const double u = have ? in.value[0] : 0.0;
    // Lock-step telemetry is a pure function of the seed: the stamp is sample time.
    const PlantRecord pre{k,
                          t,
                          static_cast<std::int64_t>(k) * period_ns_,
                          {sim_.state()[0], sim_.state()[1], sim_.state()[2], sim_.state()[3]},
                          sim_.load_force_n(),
                          have ? in.value[0] : NAN,
                          u,
                          in.seq,
                          0.0,
                          0.0,
                          0.0,
                          static_cast<std::uint8_t>(!have),
                          sim_.theta_true()};
    sim_.step(u);
    if (liveness_) liveness_->beat(k, now);
    stats_.record(0, monotonic_ns() - now, period_ns_);
    if (k % static_cast<std::uint64_t>(cfg_.rig.telemetry_decimation) == 0) {
      rec_.push_waiting(pre);
    }
  }

  const rig::ExperimentSettings& cfg_;
  spdlog::logger& log_;
  PlantSimulator& sim_;
  rig::SideIo& io_;
  rig::Recorder<PlantRecord>& rec_;
  std::int64_t period_ns_;
  CommandWatchdog watchdog_;
  std::uint64_t total_;
  std::optional<shm::Liveness> liveness_;
  std::optional<shm::Doorbell> doorbell_controller_;
  std::optional<shm::Doorbell> doorbell_plant_;
  rig::TimingStats stats_;
  bool io_error_logged_ = false;
  std::uint64_t write_errors_ = 0;
  std::uint64_t cycles_ = 0;
};

/// @nonrt One row of the CSV (on the recorder's writer thread).
void format_plant_record(std::FILE* f, const PlantRecord& r);

/// CSV header of plant.csv (documented in docs/telemetry.md).
const char* plant_csv_header();

/// @nonrt Runs the whole process after set-up; returns the exit code.
int run_plant(rig::ProcessContext& ctx);

/// The executable: its name, role and help text, and run_plant.
extern const rig::ProcessRole kRole;

}  // namespace hil::plant
