#pragma once
// The controller's algorithm as one plain class: the law in use (controller/law.hpp: one of the
// rig's own or one from a library) and what the rig keeps around it: the identifier (Step 1 of
// the paper's adaptive loop, Section 5.1), the response to the sensor guard, the safe state,
// the timing compensation's prediction, saturation, and a bumpless switch on a live change.
// No I/O: the loop owns that.
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>

#include "controller/builtin_laws.hpp"
#include "controller/bumpless_blend.hpp"
#include "controller/control_settings.hpp"
#include "controller/identifier_checkpoints.hpp"
#include "controller/law.hpp"
#include "controller/measurement.hpp"
#include "controller/reference.hpp"
#include "controller/sensor_guard.hpp"
#include "controller/theta_identifier.hpp"
#include "core/checks.hpp"
#include "core/expected.hpp"

namespace hil::control {

/// One read as the loop knows it.
struct ReadTiming {
  double late_s = 0.0;    ///< the read after its sample instant (own clock): may see a newer sample
  double behind_s = 0.0;  ///< the sample older than LoopTiming says (the plant wrote it late)
  bool timely = true;     ///< when the sample was taken is known (no stall around it)
};

/// Output of one period, also the telemetry of the law.
struct ControlOutput {
  double u_ma = 0.0;
  Derivatives reference{};
  /// x_d at the measurement's sample instant minus the measured x1: the tracking error at one
  /// instant, as the controller can know it (measured_error()).
  double measured_error_m = 0.0;
  Phase phase = Phase::kSafe;
  bool trusted = false;  ///< identifier's excitation monitor
  Theta theta{};         ///< estimate in use
  std::array<double, 3> condition{};
  /// The law's fault this period (the output is then the safe 0 mA).
  enum class LawFault : std::uint8_t { kNone, kNonFinite, kThrew } law_fault = LawFault::kNone;
  std::array<double, kMaxLawSignals> signals{};  ///< the law's own signals (Law::signals)
  /// The command channels' values, by wire channel (LawWiring::writes): the law's writes,
  /// saturated (its first is u_ma), 0 on a channel it does not write and in the safe state.
  std::array<double, kMaxLawWrites> commands{};
};

/// The law's execution time (real time only; lock-step does not time it).
struct LawTimingStats {
  std::uint64_t steps = 0;
  std::uint64_t over_budget = 0;  ///< steps longer than ControlSettings::law_budget_us
  std::int64_t total_ns = 0;
  std::int64_t max_ns = 0;
};

/// The law. @rt for update().
class ControlLaw {
 public:
  /// @nonrt
  static Expected<ControlLaw> create(const ControlSettings& s);
  /// @rt One period at time t_s with measurement m and the sensor guard's verdict on it.
  /// A sample unfit to control with (or non-finite) gives 0 mA and Phase::kSafe; one unfit to
  /// identify from freezes the estimator (see ThetaIdentifier::update).
  /// read.late_s: how late after its sample instant t_s this read happened (own clock); a late
  /// read may see a newer plant sample, and the compensation accounts for it, as for a sample
  /// read.behind_s older. read.timely: the loop knows when this sample was taken (no stall of
  /// either side around it); the identifier learns only from such samples and bridges the
  /// time between them.
  /// sensors: every sensor channel's value (the wire's frame), from which the law in use is
  /// handed its declared reads (ControlSettings::wiring); empty: the paper's five from m.
  ControlOutput update(double t_s, const Measurement& m, const SensorVerdict& verdict,
                       const ReadTiming& read = {}, std::span<const double> sensors = {}) noexcept;
  /// @rt After update(), once its command is out: the learning that the command did not need
  /// (identification and PID modes), and the estimate it gave into out (theta, trust,
  /// condition). Call it before using the identifier (the next update() does it otherwise);
  /// a no-op for the other modes.
  void finish(ControlOutput& out) noexcept;
  /// @rt A fault seen only after a run of samples (SensorVerdict::suspect_samples) was
  /// declared at t_s: the identifier forgets what it learned from those samples. update() does
  /// it for the verdict it is given; the loop calls it for a verdict on a sample it holds.
  void forget_run(double t_s, int samples) noexcept;
  /// @rt A live change at a sample boundary: the reference, and each law's live values (by
  /// slot, as ControlSettings::law_values) from the next update on (filters, integral and
  /// estimates carry over). The command blends from the one in force
  /// (ControlSettings::switch_blend_s).
  /// mode: the law to run from now on (a live change of controller.law): one of the rig's own,
  /// or the law of its own the run was configured with; the switch is bumpless.
  void retune(const Signal& reference, const LawValueTable& values, ControlMode mode) noexcept;
  /// @rt Times each step() of the law with this clock (nullptr: untimed, as in lock-step).
  void time_steps_with(std::int64_t (*clock_ns)() noexcept) noexcept { clock_ns_ = clock_ns; }
  /// @rt The law's execution time so far.
  [[nodiscard]] const LawTimingStats& law_timing() const noexcept { return law_timing_; }
  /// @rt The law's name (controller.law).
  [[nodiscard]] const char* law_name() const noexcept;
  /// @rt The signals' names of the law of its own the run was configured with (empty for a
  /// run configured with one of the rig's laws): controller.csv's last columns for the whole
  /// run, zero while another law runs.
  [[nodiscard]] std::span<const char* const> signal_names() const noexcept;
  /// @rt x_d at the instant measurement m was sampled (from the loop's timing, as the state
  /// predictor takes it) minus its x1. x_d(t_s) - x1 would subtract a measurement of one instant
  /// from the reference at another: a +-80 um sinusoid for a loop that tracks to 2 um.
  [[nodiscard]] double measured_error(double t_s, const Measurement& m,
                                      const ReadTiming& read) const noexcept {
    return s_.reference.evaluate(t_s + std::max(0.0, read.late_s) - sample_age(t_s, read))[0] -
           m.position_m;
  }
  /// @rt The law in use tracks its own reference and output (LawNeeds::reference, ::output).
  [[nodiscard]] bool tracks_its_own() const noexcept {
    return s_.mode == ControlMode::kExternal && (reference_signal_ >= 0 || output_read_ >= 0);
  }
  /// @rt The reference in force.
  [[nodiscard]] const Signal& reference() const noexcept { return s_.reference; }
  /// @rt The identifier (estimates, excitation monitor).
  [[nodiscard]] const ThetaIdentifier& identifier() const noexcept { return identifier_; }
  /// @rt The identifiers per axis (identification.per_axis; none otherwise).
  [[nodiscard]] const AxisIdentifiers& axis_identifiers() const noexcept { return axes_; }
  /// @rt The previous period's output.
  [[nodiscard]] double last_u_ma() const noexcept { return u_prev_; }

 private:
  struct LawDeleter {
    void (*destroy)(Law*);  // nullptr: delete (a law of the rig's own)
    void operator()(Law* l) const noexcept;
  };
  using LawPtr = std::unique_ptr<Law, LawDeleter>;
  ControlLaw(const ControlSettings& s, LawPtr external);
  // How old the sample is at a read read.late_s after our instant t_s, from the configured
  // timing (LoopTiming), plus read.behind_s.
  [[nodiscard]] double sample_age(double t_s, const ReadTiming& read) const noexcept;
  // The plant applies each command from its next sample (LoopTiming), not at once.
  [[nodiscard]] bool commands_act_next_sample() const noexcept {
    return s_.timing.apply_after_s >= 0.5 * s_.dt_s;
  }
  // The command written at t_s becomes the last one (the identifier is told when it acts).
  void note_command(double t_s, double u_ma) noexcept;
  // The law's input: the reference at t_s and, with the loop's timing compensated (LoopTiming),
  // at the instant the command acts, with the state predicted there.
  [[nodiscard]] LawInput law_input(double t_s, const ReadTiming& read, const Measurement& m,
                                   const Derivatives& reference) const noexcept;
  // The law in use's declared reads from the frame (or the paper's five from m); false if one
  // is not finite.
  bool gather_reads(const Measurement& m, std::span<const double> sensors) noexcept;
  // Its writes beyond the first (Law::commands), saturated; false if they do not fit.
  bool gather_writes(ControlOutput& out) const noexcept;
  // The law's step, timed, with a throw or a non-finite current caught.
  double step_law(const LawInput& in, ControlOutput& out) noexcept;
  // The law in use becomes laws_[mode]: every built-in law, and the configured one of its own,
  // are made at set-up so that a live switch allocates nothing.
  void use(ControlMode mode) noexcept;
  ControlSettings s_;
  std::array<LawPtr, kLawSlots> laws_;
  Law* law_ = nullptr;
  LawNeeds needs_;
  // The law in use's signals (an index, not a pointer: ControlLaw moves).
  [[nodiscard]] const LawWiring& wiring() const noexcept { return s_.wiring[slot_of(s_.mode)]; }
  std::array<double, kMaxLawReads> read_{};
  std::size_t read_count_ = 0;
  // The law of its own's declared reference (its signal's index) and output (its read's
  // index): -1 for the rig's x_d and position.
  int reference_signal_ = -1;
  int output_read_ = -1;
  ThetaIdentifier identifier_;
  AxisIdentifiers axes_;  // identification.per_axis: learn and note after the command is out
  IdentifierCheckpoints checkpoints_;  // what it knew before a fault's suspect run
  SvfCoefficients load_svf_;
  StateVariableFilter load_filter_;
  BumplessBlend retune_blend_;  // a live change of the law's values
  bool blend_pending_ = false;  // starts at the next step
  bool load_started_ = false;
  bool restart_ = true;      // the law starts (again) at the next good sample
  bool law_failed_ = false;  // it threw: the safe state for the rest of the run
  std::int64_t (*clock_ns_)() noexcept = nullptr;
  LawTimingStats law_timing_{};
  double u_prev_ = 0.0;
  double u_prev2_ = 0.0;  // the output before u_prev_
  // Identification and PID: the command does not use the estimate, so update() leaves the
  // learning to finish().
  [[nodiscard]] bool defers_learning() const noexcept {
    return s_.mode == ControlMode::kIdentify || s_.mode == ControlMode::kPid;
  }
  void learn_deferred() noexcept;
  // The end of the period a command written at t_s acts over (the plant applying it from its
  // next sample: one period later).
  [[nodiscard]] double acts_until(double t_s) const noexcept {
    return t_s + (commands_act_next_sample() ? 2.0 : 1.0) * s_.dt_s;
  }
  // The identifier learns one sample, and the checkpoints see it.
  void learn(const Measurement& m, double u_ma, bool valid, double t_s) noexcept {
    identifier_.update(m, u_ma, valid, t_s);
    checkpoints_.after_update(identifier_, t_s);
  }
  struct Deferred {
    bool learn = false, note = false;
    Measurement m{};
    double u_ma = 0.0, t_s = 0.0;
    bool valid = false;
    double note_t_s = 0.0, note_u_ma = 0.0;
  } deferred_;
};

}  // namespace hil::control
