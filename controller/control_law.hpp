#pragma once
// The controller's algorithm as one plain class: identification, PID, backstepping, and the
// paper's adaptive loop (Section 5.1, Steps 1-4: identify, update the backstepping parameters,
// compute u(k+1), repeat), with a safe start and a NaN guard. No I/O: the loop owns that.
#include <array>
#include <cmath>
#include <cstdint>

#include "controller/backstepping.hpp"
#include "controller/control_settings.hpp"
#include "controller/identifier_checkpoints.hpp"
#include "controller/measurement.hpp"
#include "controller/pid.hpp"
#include "controller/reference.hpp"
#include "controller/sensor_guard.hpp"
#include "controller/theta_identifier.hpp"
#include "core/checks.hpp"
#include "core/expected.hpp"

namespace hil::control {

/// Which law produced the output of a period.
enum class Phase : std::uint8_t { kIdentify, kPid, kBackstepping, kSafe };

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
  BacksteppingTerms terms{};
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
  ControlOutput update(double t_s, const Measurement& m, const SensorVerdict& verdict,
                       const ReadTiming& read = {}) noexcept;
  /// @rt After update(), once its command is out: the learning that the command did not need
  /// (identification and PID modes), and the estimate it gave into out (theta, trust,
  /// condition). Call it before using the identifier (the next update() does it otherwise);
  /// a no-op for the other modes.
  void finish(ControlOutput& out) noexcept;
  /// @rt A fault seen only after a run of samples (SensorVerdict::suspect_samples) was
  /// declared at t_s: the identifier forgets what it learned from those samples. update() does
  /// it for the verdict it is given; the loop calls it for a verdict on a sample it holds.
  void forget_run(double t_s, int samples) noexcept;
  /// @rt A live change at a sample boundary: the reference, and the PID and backstepping gains
  /// from the next update on (the filters, the integral and the estimates carry over).
  void retune(const Signal& reference, const PidSettings& pid,
              const BacksteppingGains& gains) noexcept {
    s_.reference = reference;
    s_.pid.kp = pid.kp;
    s_.pid.ki = pid.ki;
    s_.pid.kd = pid.kd;
    s_.gains = gains;
    pid_.set_gains(pid.kp, pid.ki, pid.kd);
    backstepping_.set_gains(gains);
  }
  /// @rt x_d at the instant measurement m was sampled (from the loop's timing, as the state
  /// predictor takes it) minus its x1. x_d(t_s) - x1 would subtract a measurement of one instant
  /// from the reference at another: a +-80 um sinusoid for a loop that tracks to 2 um.
  [[nodiscard]] double measured_error(double t_s, const Measurement& m,
                                      const ReadTiming& read) const noexcept {
    return s_.reference.evaluate(t_s + std::max(0.0, read.late_s) - sample_age(t_s, read))[0] -
           m.position_m;
  }
  /// @rt The reference in force.
  [[nodiscard]] const Signal& reference() const noexcept { return s_.reference; }
  /// @rt The identifier (estimates, excitation monitor).
  [[nodiscard]] const ThetaIdentifier& identifier() const noexcept { return identifier_; }
  /// @rt The previous period's output.
  [[nodiscard]] double last_u_ma() const noexcept { return u_prev_; }

 private:
  explicit ControlLaw(const ControlSettings& s);
  // How old the sample is at a read read.late_s after our instant t_s, from the configured
  // timing (LoopTiming), plus read.behind_s.
  [[nodiscard]] double sample_age(double t_s, const ReadTiming& read) const noexcept;
  // The plant applies each command from its next sample (LoopTiming), not at once.
  [[nodiscard]] bool commands_act_next_sample() const noexcept {
    return s_.timing.apply_after_s >= 0.5 * s_.dt_s;
  }
  // The command written at t_s becomes the last one (the identifier is told when it acts).
  void note_command(double t_s, double u_ma) noexcept;
  // Backstepping with the loop's timing compensated (LoopTiming).
  double compensated_backstepping(double t_s, const ReadTiming& read, const Measurement& m,
                                  const Theta& theta) noexcept;
  ControlSettings s_;
  ThetaIdentifier identifier_;
  IdentifierCheckpoints checkpoints_;  // what it knew before a fault's suspect run
  Pid pid_;
  Backstepping backstepping_;
  SvfCoefficients load_svf_;
  StateVariableFilter load_filter_;
  bool load_started_ = false;
  bool handed_over_ = false;  // adaptive: backstepping has taken over
  double u_prev_ = 0.0;
  double u_prev2_ = 0.0;  // the output before u_prev_
  // Identification and PID: the command does not use the estimate, so update() leaves the
  // learning to finish().
  [[nodiscard]] bool defers_learning() const noexcept {
    return s_.mode == ControlMode::kIdentify || s_.mode == ControlMode::kPid;
  }
  void learn_deferred() noexcept;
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
