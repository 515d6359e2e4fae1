// pid_law.fmu: the paper's PID (Table 3) as a co-simulation FMU, the way a controller exported
// from Simulink or Modelica comes to the rig (controller.law = "fmu"). The same discrete law as
// the rig's built-in PID (controller/pid.hpp): a first-order filtered derivative and
// conditional-integration anti-windup, stepped once per communication step h.
//
// Timing convention (a sampled controller's): fmi2DoStep(t_k, h) samples the inputs set at t_k
// and computes the command for [t_k, t_k+1), which the output holds from the end of that step,
// i.e. the output read at communication point t_k+1 is the command the law computed at t_k; it
// does not depend on an input set at the same point (dependencies=""). After initialisation the
// output is the proportional command of the inputs at t_0 (no history yet), so that a master
// that applies the output at t_0 has one.
#include <algorithm>
#include <array>
#include <span>

#include "fmi/fmu_slave_export.hpp"

namespace {

using hil::fmi::slave::Kind;
using hil::fmi::slave::Type;
using hil::fmi::slave::VariableSpec;

enum Vr : unsigned { kPosition, kReference, kU, kKp, kKi, kKd, kTf, kLimit, kCount };

constexpr std::array<VariableSpec, kCount> kVariables = {{
    {"position_m", Kind::kInput, Type::kReal, 0.0, "measured position x1, m"},
    {"reference_m", Kind::kInput, Type::kReal, 0.0, "reference x_d, m"},
    {"valve_current_ma", Kind::kOutput, Type::kReal, 0.0, "command u, mA"},
    {"kp", Kind::kParameter, Type::kReal, 1000.0, "mA/m (Table 3)", true, "mA/m"},
    {"ki", Kind::kParameter, Type::kReal, 0.01, "mA/(m s) (Table 3)", true, "mA/(m.s)"},
    {"kd", Kind::kParameter, Type::kReal, 10.0, "mA s/m (Table 3)", true, "mA.s/m"},
    {"derivative_filter_s", Kind::kParameter, Type::kReal, 0.002,
     "derivative filter time constant"},
    {"u_limit_ma", Kind::kParameter, Type::kReal, 10.0, "output saturation, mA"},
}};

struct PidLaw {
  static constexpr const char* kModelName = "pid_law";
  static constexpr const char* kIdentifier = "pid_law";
  static constexpr const char* kDescription = "The paper's PID (Table 3) as an FMU law";
  static constexpr double kStepSize = 1e-3;
  static std::span<const VariableSpec> variables() { return kVariables; }

  const char* initialize(std::span<double> v) noexcept {
    if (const char* err = retune(v)) return err;
    v[kU] = std::clamp(v[kKp] * (v[kReference] - v[kPosition]), -v[kLimit], v[kLimit]);
    return nullptr;
  }
  const char* retune(std::span<double> v) noexcept {
    for (unsigned i = kKp; i <= kLimit; ++i) {
      if (!(v[i] >= 0.0)) return "gains and limits must be >= 0";
    }
    return v[kTf] > 0.0 ? nullptr : "derivative_filter_s must be > 0";
  }
  const char* step(std::span<double> v, double, double h) noexcept {
    const double e = v[kReference] - v[kPosition];
    if (!started_) {
      prev_error_ = e;
      started_ = true;
    }
    const double tf = v[kTf];
    d_ = (tf * d_ + v[kKd] * (e - prev_error_)) / (tf + h);
    prev_error_ = e;
    const double unsat = v[kKp] * e + v[kKi] * (integral_ + e * h) + d_;
    const double u = std::clamp(unsat, -v[kLimit], v[kLimit]);
    if (u == unsat || (unsat > u) != (e > 0.0)) integral_ += e * h;
    v[kU] = u;
    return nullptr;
  }

 private:
  double integral_ = 0.0, d_ = 0.0, prev_error_ = 0.0;
  bool started_ = false;
};

}  // namespace

EHS_HIL_FMU(PidLaw)
