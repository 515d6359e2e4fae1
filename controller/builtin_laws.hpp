#pragma once
// The rig's own laws through the law interface (controller/law.hpp), described in the law
// registry (controller/law_registry.hpp) by the key tables of builtin_laws.cpp: open-loop
// identification, PID (Table 3), backstepping with a fixed model (Tables 4-5), and the paper's
// adaptive loop (PID with a probing signal until the identifier is trusted, then backstepping
// on the live estimate, handed over without a step in the command).
#include <array>
#include <memory>
#include <span>

#include "controller/backstepping.hpp"
#include "controller/bumpless_blend.hpp"
#include "controller/control_settings.hpp"
#include "controller/law.hpp"
#include "controller/law_registry.hpp"
#include "controller/pid.hpp"

namespace hil::control {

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
  /// values: [controller.pid]'s keys, in declared order.
  PidLaw(std::span<const double> values, double u_limit_ma, double dt_s) noexcept;
  /// A bumpless start keeps the integral and the filter; any other restarts from rest.
  void reset(const LawStart& from) noexcept override {
    if (!from.bumpless) pid_.reset();
  }
  double step(const LawInput& in) noexcept override {
    return pid_.update(in.reference[0] - in.m.position_m, dt_s_);
  }
  void retune(std::span<const double> values) noexcept override;
  [[nodiscard]] Phase phase() const noexcept override { return Phase::kPid; }

 private:
  Pid pid_;
  double dt_s_;
};

/// Backstepping on the state predicted to the instant the command acts, aimed at the
/// reference there, with the model it is given (LawInput::theta).
class BacksteppingLaw final : public Law {
 public:
  /// values: [controller.backstepping]'s keys (k1..k4), in declared order.
  BacksteppingLaw(std::span<const double> values, const ValveConstants& valve,
                  double u_limit_ma) noexcept;
  void reset(const LawStart&) noexcept override {}
  double step(const LawInput& in) noexcept override {
    return bs_.update(in.reference_ahead, in.predicted, *in.theta, in.load_force_rate_n_per_s,
                      in.u_prev_ma);
  }
  void retune(std::span<const double> values) noexcept override;
  [[nodiscard]] Phase phase() const noexcept override { return Phase::kBackstepping; }
  [[nodiscard]] const BacksteppingTerms& terms() const noexcept { return bs_.terms(); }

 private:
  Backstepping bs_;
};

/// The paper's adaptive loop (Section 5.1): the PID law plus a probing signal while the
/// identifier learns; once its estimate is trusted, the backstepping law on the live estimate
/// every period. It runs the rig's PID and backstepping laws (their keys are its gains), which
/// must outlive it.
class AdaptiveLaw final : public Law {
 public:
  AdaptiveLaw(PidLaw& pid, BacksteppingLaw& backstepping, const ControlSettings& s) noexcept;
  /// The hand-over is kept across a restart (the safe state restarts the PID only).
  void reset(const LawStart& from) noexcept override { pid_.reset(from); }
  double step(const LawInput& in) noexcept override;
  [[nodiscard]] Phase phase() const noexcept override {
    return handed_over_ ? Phase::kBackstepping : Phase::kPid;
  }

 private:
  PidLaw& pid_;
  BacksteppingLaw& backstepping_;
  Signal probe_;
  BumplessBlend handover_;
  bool handed_over_ = false;
};

/// @nonrt The rig's own laws, by slot (ControlMode kIdentify..kAdaptive), with the values of
/// s.law_values.
[[nodiscard]] std::array<std::unique_ptr<Law>, slot_of(ControlMode::kExternal)> make_builtin_laws(
    const ControlSettings& s);

}  // namespace hil::control
