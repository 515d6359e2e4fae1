#pragma once
// The controller process's loop: each period read the sensors from the wire, run the control
// law, write the valve current; plant liveness (0 mA and wait when the plant is gone, re-attach
// when it returns); telemetry out through the recorder ring.
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <thread>

#include "controller/control_law.hpp"
#include "controller/edge_phase_lock.hpp"
#include "controller/plant_sample_tracker.hpp"
#include "controller/read_judge.hpp"
#include "controller/sensor_guard.hpp"
#include "controller/trigger_grid.hpp"
#include "controller_process/controller_loop_settings.hpp"
#include "controller_process/controller_record.hpp"
#include "core/cpu_relax.hpp"
#include "daq/heartbeat.hpp"
#include "daq/reattaching_wire.hpp"
#include "rig/process.hpp"
#include "rig/process_skeleton.hpp"
#include "rig/recorder.hpp"

namespace hil::control {

// The sensor guard's view of one read: per judged signal its channel's code and flags.
inline SensorSample sensor_sample(daq::IoStatus st, const daq::InputFrame& in, bool plant_lost,
                                  const std::vector<std::size_t>& guarded) noexcept {
  SensorSample s;
  s.status = st == daq::IoStatus::kOk       ? ReadStatus::kOk
             : st == daq::IoStatus::kNoData ? ReadStatus::kNoData
                                            : ReadStatus::kError;
  s.plant_lost = plant_lost;
  s.count = static_cast<int>(std::min<std::size_t>(guarded.size(), kMaxGuardedChannels));
  for (int i = 0; i < s.count; ++i) {
    const std::size_t c = guarded[i];
    s.channel[i] = {in.code[c], (in.flags[c] & daq::kSaturated) != 0,
                    (in.flags[c] & daq::kNotANumber) != 0, (in.flags[c] & daq::kDropped) != 0};
  }
  return s;
}

class ControllerLoop final : public rig::SideLoop {
 public:
  ControllerLoop(const ControllerLoopSettings& s, ControlLaw& law, rig::SideIo& io,
                 rig::Recorder<ControllerRecord>& rec)
      : s_(s),  // first: the members below take from it (the inbox keeps a reference)
        law_(law),
        io_(io),
        rec_(rec),
        guard_(s_.control.guard, noisy_channels(s_.adc, s_.guarded)),
        tracker_(s_.beat),
        clocks_(s_.clocks),
        period_ns_(clocks_.period_ns),
        own_period_ns_(clocks_.controller_period_ns),
        stall_ns_(clocks_.watchdog_ns),
        phase_ns_(clocks_.phase_ns),
        total_(clocks_.controller_samples),
        inbox_(s_.schedule),
        adc_(s_.adc),
        judge_(clocks_.period_ns) {}

  int run() override;
  const rig::TimingStats& stats() const override { return stats_; }
  std::uint64_t safe_events() const override { return safe_events_; }
  rig::LiveInbox& inbox() override { return inbox_; }

  void summarize(rig::Json& j) const override;
  std::string ending() const override { return law_fault_text(); }

  /// Exit code of a run whose law faulted (threw or returned a non-finite current): the run
  /// is recorded to its end in the safe state, but it is not a good run (a diverged plant: 4).
  static constexpr int kLawFaultExit = 5;

  // @rt One sample instant of this computer: read the sensors and the plant's heartbeat line,
  // judge the sample, run the law (or hold the output on a sample the heartbeat says is not
  // new), write the valve current and our heartbeat, record. t: own time; wake_ns: own clock.
  void cycle(double t, std::int64_t deadline_ns, std::int64_t wake_ns) noexcept;

 private:
  // @rt The changes due at this sample boundary (scheduled, or live from the console): the
  // reference and the gains go to the law, the sensors' noise and faults to our ADC.
  void apply_changes(double t) noexcept;

  // @rt Events for the changes of this period: safe state, trust, hand-over, estimator.
  void record_transitions(double t, const ControlOutput& out, const SensorVerdict& v,
                          std::uint8_t flags) noexcept;

  // Waits (before the loop) for an edge of the plant's heartbeat line, sleeping between reads
  // until the line can be read, then spinning on it (poll_plant_edge); returns the edge's time
  // on our clock and the line's level after it in `level`, or 0 if no edge came within
  // rig.attach_timeout_s.
  std::int64_t await_plant_edge(bool& level) noexcept;

  // The time of the plant's latest heartbeat edge, locked from EdgePhaseLock::kEdges edges
  // (EdgePhaseLock); 0 if no edge came.
  std::int64_t lock_to_plant_edges() noexcept;
  int no_plant_edge() noexcept;
  // The cluster an edge lock accepts: the poll and wake-up jitter here (20 us). Over DDS the
  // edges also carry the network's jitter, wider than that: after three narrow attempts the
  // lock takes a 200 us cluster (its earliest edge is then a less certain phase, so the narrow
  // one goes first; docs/benchmarks.md, "Comments' evidence").
  std::int64_t lock_cluster_ns(int attempt) const noexcept;

  // Our own clock: start controller_phase of a period after an edge of the plant's heartbeat
  // (as an operator starts the controller computer against a running plant), then every
  // own_period_ns (the nominal period with this computer's rate error). Own time t = k h.
  int run_realtime();

  // Like a card with an external trigger: each sample trigger_delay_us after an edge of the
  // plant's heartbeat line (its sample pulse), which we watch by spinning on the digital input.
  // Without an edge for two periods the controller samples on its own period (held; the plant
  // lost after the watchdog time). Own time t = k h counts periods on the grid of the plant's
  // sample instants (TriggerGrid), whose phase comes from the lock (the earliest of the densest
  // cluster of edges, as for free clocks: a first edge seen late would offset the grid).
  int run_triggered();

  // @rt Spins on the plant's heartbeat line until it leaves `level` (returns the time on our
  // clock, and the new level in `level`) or until give_up_ns or a stop (returns 0).
  std::int64_t poll_plant_edge(bool& level, std::int64_t give_up_ns) noexcept;

  // Telemetry only: the wire model says when it re-attached to a restarted plant's segment.
  void note_reattachment() noexcept;

  // Alternate with the plant: its sample k, then ours, on the plant's sample clock k h.
  int run_lockstep();

  // @rt The row of this period k_ at own time t: stamp (the write; lock-step: the instant),
  // the sample instant, what was read and computed, the timing columns (lock-step: 0).
  // This period's read and command, kept between periods: a frame of 32 channels cleared
  // every period costs the loop more than it reads.
  daq::InputFrame in_{};
  std::array<double, daq::kMaxChannels> cmd_{};
  // The signal table's other sensors of this read, for the record.
  // The paper's five as recorded: NaN where the table has no such signal.
  [[nodiscard]] std::array<double, kSensorChannels> recorded(const Measurement& m) const noexcept {
    std::array<double, kSensorChannels> v{m.position_m, m.velocity_m_per_s, m.load_pressure_pa,
                                          m.spool_position_m, m.load_force_n};
    for (int i = 0; i < kSensorChannels; ++i) {
      if (s_.measured[i] < 0) v[i] = std::numeric_limits<double>::quiet_NaN();
    }
    return v;
  }
  [[nodiscard]] std::array<double, daq::kMaxCommandChannels> other_commands_of(
      const ControlOutput& out) const noexcept;
  [[nodiscard]] std::array<double, rig::kMaxOtherSensors> other_sensors_of(
      const daq::InputFrame& in) const noexcept;
  ControllerRecord record_of(double t, std::int64_t stamp_ns, std::int64_t instant_ns,
                             const daq::InputFrame& in, double sensor_age_us, const Measurement& m,
                             const ControlOutput& out, std::uint8_t flags, double latency_us,
                             double exec_us) const noexcept;

  // The law's faults in words ("" if none).
  [[nodiscard]] std::string law_fault_text() const;

  const ControllerLoopSettings s_;
  std::uint64_t law_faults_ = 0;     // periods the law threw or gave a non-finite current
  double first_law_fault_s_ = -1.0;  // own time of the first, -1 if none
  bool law_threw_ = false;           // the first fault was a throw (else a non-finite current)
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
  ReadJudge judge_;
  std::uint64_t k_ = 0;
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

/// @nonrt Runs the whole process after set-up; returns the exit code.
int run_controller(rig::ProcessContext& ctx);

/// The executable: its name, role and help text, and run_controller.
extern const rig::ProcessRole kRole;

}  // namespace hil::control
