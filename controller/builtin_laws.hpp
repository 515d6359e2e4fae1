#pragma once
// The rig's own laws through the law interface (controller/law.hpp): open-loop identification,
// PID (Table 3), backstepping with a fixed model (Tables 4-5), and the paper's adaptive loop
// (PID with a probing signal until the identifier is trusted, then backstepping on the live
// estimate, handed over without a step in the command).
#include <array>
#include <memory>
#include <span>

#include "controller/backstepping.hpp"
#include "controller/bumpless_blend.hpp"
#include "controller/control_settings.hpp"
#include "controller/law.hpp"
#include "controller/pid.hpp"

namespace hil::control {

/// The live values the built-in laws take (Law::retune), in this order.
enum BuiltinValue : int { kKp, kKi, kKd, kK1, kK2, kK3, kK4, kBuiltinValueCount };
/// @rt The built-in live values of a PID's settings and backstepping gains.
[[nodiscard]] std::array<double, kBuiltinValueCount> builtin_values(
    const PidSettings& pid, const BacksteppingGains& gains) noexcept;

/// u = excitation(t): the identification experiment's open-loop input.
class IdentifyLaw final : public Law {
 public:
  explicit IdentifyLaw(const Signal& excitation) noexcept : excitation_(excitation) {}
  void reset(const LawStart&) noexcept override {}
  double step(const LawInput& in) noexcept override { return excitation_.evaluate(in.t_s)[0]; }
  [[nodiscard]] Phase phase() const noexcept override { return Phase::kIdentify; }

 private:
  Signal excitation_;
};

/// PID on the error at the controller's own instant (its gains were tuned so).
class PidLaw final : public Law {
 public:
  PidLaw(const PidSettings& s, double u_limit_ma, double dt_s) noexcept;
  /// A bumpless start keeps the integral and the filter; any other restarts from rest.
  void reset(const LawStart& from) noexcept override {
    if (!from.bumpless) pid_.reset();
  }
  double step(const LawInput& in) noexcept override {
    return pid_.update(in.reference[0] - in.m.position_m, dt_s_);
  }
  void retune(std::span<const double> v) noexcept override {
    pid_.set_gains(v[kKp], v[kKi], v[kKd]);
  }
  [[nodiscard]] Phase phase() const noexcept override { return Phase::kPid; }

 private:
  Pid pid_;
  double dt_s_;
};

/// Backstepping on the state predicted to the instant the command acts, aimed at the
/// reference there, with the model it is given (LawInput::theta).
class BacksteppingLaw final : public Law {
 public:
  BacksteppingLaw(const BacksteppingGains& k, const ValveConstants& valve,
                  double u_limit_ma) noexcept
      : bs_(k, valve, u_limit_ma) {}
  void reset(const LawStart&) noexcept override {}
  double step(const LawInput& in) noexcept override {
    return bs_.update(in.reference_ahead, in.predicted, *in.theta, in.load_force_rate_n_per_s,
                      in.u_prev_ma);
  }
  void retune(std::span<const double> v) noexcept override {
    bs_.set_gains({v[kK1], v[kK2], v[kK3], v[kK4]});
  }
  [[nodiscard]] Phase phase() const noexcept override { return Phase::kBackstepping; }
  [[nodiscard]] const BacksteppingTerms& terms() const noexcept { return bs_.terms(); }

 private:
  Backstepping bs_;
};

/// The paper's adaptive loop (Section 5.1): PID plus a probing signal while the identifier
/// learns; once its estimate is trusted, backstepping on the live estimate every period.
class AdaptiveLaw final : public Law {
 public:
  explicit AdaptiveLaw(const ControlSettings& s) noexcept;
  /// The hand-over is kept across a restart (the safe state restarts the PID only).
  void reset(const LawStart& from) noexcept override { pid_.reset(from); }
  double step(const LawInput& in) noexcept override;
  void retune(std::span<const double> v) noexcept override {
    pid_.retune(v);
    backstepping_.retune(v);
  }
  [[nodiscard]] Phase phase() const noexcept override {
    return handed_over_ ? Phase::kBackstepping : Phase::kPid;
  }

 private:
  PidLaw pid_;
  BacksteppingLaw backstepping_;
  Signal probe_;
  BumplessBlend handover_;
  bool handed_over_ = false;
};

/// @nonrt The built-in law of s.mode (not kExternal).
[[nodiscard]] std::unique_ptr<Law> make_builtin_law(const ControlSettings& s);
/// @nonrt What a built-in law asks of the rig.
[[nodiscard]] LawNeeds builtin_needs(ControlMode mode) noexcept;

}  // namespace hil::control
