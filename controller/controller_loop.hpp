#pragma once
// The controller process's loop: each period read the sensors from the wire, run the control
// law, write the valve current; plant liveness (0 mA and wait when the plant is gone, re-attach
// when it returns); telemetry out through the recorder ring.
#include <atomic>
#include <cmath>
#include <cstdint>
#include <optional>
#include <thread>

#include "controller/control_law.hpp"
#include "controller/sensor_guard.hpp"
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
  double error_m;              ///< x_d - measured x1
  double u_ma;
  std::uint8_t phase;  ///< Phase
  std::uint8_t trusted;
  std::uint8_t flags;  ///< OR of the sensor channels' ChannelFlag bits
  Theta theta;
  std::array<double, 3> condition;
  double latency_us;
  double exec_us;
};

// Re-opens the wire when the plant restarts, off the real-time thread: opening maps memory and
// allocates, which the loop may not do. The loop only swaps pointers.
class Reattacher {
 public:
  Reattacher(const rig::ExperimentSettings& cfg) : cfg_(cfg) {}
  ~Reattacher() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    delete ready_.exchange(nullptr);
  }
  /// @rt Ask for a new wire (idempotent).
  void request(std::uint64_t old_generation) noexcept {
    old_generation_.store(old_generation);
    wanted_.store(true);
  }
  /// @rt A freshly opened wire, or nullptr.
  daq::VirtualWire* take() noexcept { return ready_.exchange(nullptr); }
  /// @rt Hand back a wire that the loop no longer uses.
  void retire(std::unique_ptr<daq::AnalogIo> old) noexcept { retired_.store(old.release()); }
  void start() {
    thread_ = std::thread([this] {
      while (!stop_) {
        if (auto* r = retired_.exchange(nullptr)) delete r;
        if (wanted_.load() && ready_.load() == nullptr) {
          auto w = daq::VirtualWire::open(rig::wire_segment_name(cfg_), shm::Side::kController,
                                          cfg_.wire.sensors, cfg_.wire.command, cfg_.seed);
          if (w && (*w)->segment().header().fields.generation != old_generation_.load()) {
            wanted_ = false;
            ready_.store(w->release());
          }
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      delete retired_.exchange(nullptr);
    });
  }

 private:
  const rig::ExperimentSettings& cfg_;
  std::thread thread_;
  std::atomic<bool> stop_{false}, wanted_{false};
  std::atomic<std::uint64_t> old_generation_{0};
  std::atomic<daq::VirtualWire*> ready_{nullptr};
  std::atomic<daq::AnalogIo*> retired_{nullptr};
};

// Which sensor channels carry ADC noise (only those can be judged frozen).
inline std::array<bool, kSensorChannels> noisy_channels(const rig::ExperimentSettings& cfg) {
  std::array<bool, kSensorChannels> noisy{};
  for (int i = 0; i < kSensorChannels; ++i) noisy[i] = cfg.wire.sensors[i].noise_lsb > 0.0;
  return noisy;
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
        re_(cfg),
        guard_(cfg.control.guard, noisy_channels(cfg)),
        period_ns_(static_cast<std::int64_t>(std::llround(cfg.period_s * 1e9))),
        stall_ns_(period_ns_ * cfg.rig.watchdog_periods),
        total_(static_cast<std::uint64_t>(std::llround(cfg.duration_s / cfg.period_s))) {
    attach();
    if (io_.wire != nullptr) re_.start();
  }

  int run() override {
    rec_.event(rig::make_event(rig::Event::kInfo, 0.0, "controller loop started",
                               static_cast<double>(total_)));
    const int rc = cfg_.mode == rig::RunMode::kLockstep ? run_lockstep() : run_realtime();
    rec_.event(rig::make_event(rig::Event::kInfo, t_last_, "controller loop stopped",
                               static_cast<double>(k_)));
    if (liveness_) liveness_->detach();
    if (doorbell_plant_) doorbell_plant_->ring();
    return rc;
  }
  const rig::TimingStats& stats() const override { return stats_; }
  std::uint64_t safe_events() const override { return safe_events_; }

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
    j.value("write_errors", static_cast<unsigned long long>(write_errors_));
  }

 private:
  void attach() {
    if (io_.wire == nullptr) return;
    auto& h = io_.wire->segment().header();
    liveness_.emplace(h, shm::Side::kController, stall_ns_);
    doorbell_plant_.emplace(h, shm::Side::kPlant);
    doorbell_self_.emplace(h, shm::Side::kController);
    generation_ = h.fields.generation;
  }

  std::int64_t epoch() const {
    return io_.wire ? io_.wire->segment().header().epoch_ns.load() : start_ns_;
  }

 public:
  // @rt One period at rig time t: read, law, write, beat, record.
  void cycle(double t, std::int64_t deadline_ns, std::int64_t wake_ns) noexcept {
    daq::InputFrame in;
    const daq::IoStatus st = io_.io->read_inputs(in, t, wake_ns);
    Measurement m{in.value[0], in.value[1], in.value[2], in.value[3], in.value[4]};
    std::uint8_t flags = 0;
    for (int i = 0; i < rig::kSensorCount; ++i) flags |= in.flags[i];
    // Plant gone or stalled: 0 mA and wait (a stale held value is not a measurement). In
    // lock-step the plant waits for us, so wall-clock age means nothing there.
    const bool plant_lost = io_.wire != nullptr && cfg_.mode == rig::RunMode::kRealtime &&
                            st == daq::IoStatus::kOk && in.age_ns > stall_ns_;
    const SensorVerdict verdict = guard_.assess(sensor_sample(st, in, plant_lost));
    // Plant samples since the last read, from the frames' sequence numbers (0: a stale read).
    std::uint64_t plant_samples = 1;
    if (io_.wire != nullptr && st == daq::IoStatus::kOk) {
      const std::uint64_t per = cfg_.plant_samples_per_period();
      const std::uint64_t gap =
          last_sensor_seq_ == 0 || in.seq < last_sensor_seq_ ? per : in.seq - last_sensor_seq_;
      plant_samples = (gap + per / 2) / per;  // in controller periods
      last_sensor_seq_ = in.seq;
    }
    const ControlOutput out = law_.update(t, m, verdict, plant_samples);
    record_transitions(t, out, verdict, flags);
    std::array<double, daq::kMaxChannels> cmd{};
    cmd[0] = out.u_ma;
    const std::int64_t now = monotonic_ns();
    if (io_.io->write_outputs(cmd, now) != daq::IoStatus::kOk && write_errors_++ == 0) {
      rec_.event(rig::make_event(rig::Event::kError, t, "wire write error (driver)", 0.0));
    }
    if (liveness_) liveness_->beat(k_, now);
    const std::int64_t done = monotonic_ns();
    stats_.record(wake_ns - deadline_ns, done - wake_ns, period_ns_);
    if (k_ % static_cast<std::uint64_t>(cfg_.rig.telemetry_decimation) == 0) {
      ControllerRecord r{k_,
                         t,
                         now,
                         in.seq,
                         static_cast<double>(in.age_ns) / 1e3,
                         {m.position_m, m.velocity_m_per_s, m.load_pressure_pa, m.spool_position_m,
                          m.load_force_n},
                         out.reference[0],
                         out.error_m,
                         out.u_ma,
                         static_cast<std::uint8_t>(out.phase),
                         static_cast<std::uint8_t>(out.trusted),
                         flags,
                         out.theta,
                         {out.condition[0], out.condition[1], out.condition[2]},
                         static_cast<double>(wake_ns - deadline_ns) / 1e3,
                         static_cast<double>(done - wake_ns) / 1e3};
      if (cfg_.mode == rig::RunMode::kLockstep) {
        // Lock-step telemetry is a pure function of the seed: no wall-clock columns.
        r.stamp_ns = static_cast<std::int64_t>(k_) * period_ns_;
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

  // Plant state from its heartbeat; on death, ask for a new wire and keep outputting 0 mA.
  // Returns false when the plant finished cleanly (detached).
  bool watch_plant(std::int64_t now) noexcept {
    if (!liveness_) return true;
    const shm::PeerState p = liveness_->peer(now);
    if (p == shm::PeerState::kAbsent && seen_plant_) return false;
    if (p == shm::PeerState::kAlive) seen_plant_ = true;
    if (p == shm::PeerState::kDead) {
      if (!plant_dead_) {
        plant_dead_ = true;
        rec_.event(rig::make_event(rig::Event::kWarn, t_last_,
                                   "plant process dead: waiting for a restart", 0.0));
      }
      re_.request(generation_);
    }
    if (auto* w = re_.take()) {
      re_.retire(std::move(io_.io));
      io_.io.reset(w);
      io_.wire = w;
      attach();
      last_sensor_seq_ = 0;  // a new plant numbers its frames from 1
      guard_.reset();
      plant_dead_ = false;
      seen_plant_ = false;  // the new plant may not have claimed its slot yet
      rec_.event(
          rig::make_event(rig::Event::kInfo, t_last_, "re-attached to a restarted plant", 0.0));
      return true;
    }
    return true;
  }

  int run_realtime() {
    start_ns_ = monotonic_ns();
    const double phase = cfg_.rig.controller_phase;
    auto first_deadline = [&](std::int64_t ep) {
      const std::int64_t now = monotonic_ns();
      const std::int64_t off = static_cast<std::int64_t>(phase * static_cast<double>(period_ns_));
      std::int64_t n = now > ep ? (now - ep) / period_ns_ + 1 : 0;
      return ep + n * period_ns_ + off;
    };
    std::int64_t ep = epoch();
    if (ep == 0) ep = start_ns_;
    rig::PeriodicTimer timer(first_deadline(ep), period_ns_);
    const auto run_ns = static_cast<std::int64_t>(cfg_.duration_s * 1e9);
    std::int64_t end_ns = ep + run_ns;
    while (!rig::stop_requested()) {
      const std::int64_t deadline = timer.wait(stats_);
      const std::int64_t wake = monotonic_ns();
      if (!watch_plant(wake)) break;
      const std::int64_t cur_ep = epoch();
      if (cur_ep != 0 && cur_ep != ep) {  // a restarted plant has a new time zero
        ep = cur_ep;
        end_ns = ep + run_ns;
        timer = rig::PeriodicTimer(first_deadline(ep), period_ns_);
        continue;
      }
      const double t = static_cast<double>(deadline - ep) / 1e9;
      if (deadline >= end_ns + period_ns_ && !plant_dead_ && seen_plant_) break;
      cycle(t, deadline, wake);
    }
    return 0;
  }

  int run_lockstep() {
    std::uint64_t last = 0;
    const std::int64_t slice = 10'000'000;
    while (k_ < total_ && !rig::stop_requested()) {
      const std::int64_t give_up =
          monotonic_ns() + static_cast<std::int64_t>(cfg_.rig.attach_timeout_s * 1e9);
      bool finished = false;
      const bool got = doorbell_self_->wait(
          [&] {
            if (io_.wire->input_published() != last) return true;
            finished = seen_plant_ && liveness_->peer(monotonic_ns()) == shm::PeerState::kAbsent;
            if (liveness_->peer(monotonic_ns()) == shm::PeerState::kAlive) seen_plant_ = true;
            return finished || rig::stop_requested();
          },
          2000, slice, give_up);
      if (finished || rig::stop_requested()) break;
      if (!got) {
        rec_.event(rig::make_event(rig::Event::kError, t_last_,
                                   "lock-step: no sensor frame from the plant", 0.0));
        return 3;
      }
      seen_plant_ = true;
      last = io_.wire->input_published();
      const std::int64_t now = monotonic_ns();
      cycle(static_cast<double>(k_) * cfg_.period_s, now, now);
      doorbell_plant_->ring();
    }
    return 0;
  }

  const rig::ExperimentSettings& cfg_;
  ControlLaw& law_;
  rig::SideIo& io_;
  rig::Recorder<ControllerRecord>& rec_;
  Reattacher re_;
  SensorGuard guard_;
  std::int64_t period_ns_;
  std::int64_t stall_ns_;
  std::uint64_t total_;
  std::optional<shm::Liveness> liveness_;
  std::optional<shm::Doorbell> doorbell_plant_;
  std::optional<shm::Doorbell> doorbell_self_;
  std::uint64_t generation_ = 0;
  std::uint64_t last_sensor_seq_ = 0;
  rig::TimingStats stats_;
  std::uint64_t k_ = 0;
  std::int64_t start_ns_ = 0;
  double t_last_ = 0.0;
  bool safe_ = false, trusted_logged_ = false, backstepping_logged_ = false;
  bool seen_plant_ = false, plant_dead_ = false;
  bool estimator_frozen_ = false;
  SensorFault last_fault_ = SensorFault::kNone;
  std::uint64_t safe_events_ = 0;
  std::uint64_t write_errors_ = 0;
};

/// @nonrt One row of the CSV (on the recorder's writer thread).
void format_controller_record(std::FILE* f, const ControllerRecord& r);

/// CSV header of controller.csv (documented in docs/telemetry.md).
const char* controller_csv_header();

/// @nonrt Runs the whole process after set-up; returns the exit code.
int run_controller(rig::ProcessContext& ctx);

/// The executable: its name, role and help text, and run_controller.
extern const rig::ProcessRole kRole;

}  // namespace hil::control
