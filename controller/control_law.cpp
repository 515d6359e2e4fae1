#include "controller/control_law.hpp"

#include <algorithm>
#include <cmath>

namespace hil::control {

const char* control_mode_name(ControlMode m) noexcept {
  switch (m) {
    case ControlMode::kIdentify: return "identify";
    case ControlMode::kPid: return "pid";
    case ControlMode::kBackstepping: return "backstepping";
    case ControlMode::kAdaptive: return "adaptive";
  }
  return "?";
}

Expected<void> ControlSettings::validate() const {
  if (!(dt_s > 0.0)) return fail("controller period must be > 0");
  if (!(u_limit_ma > 0.0)) return fail("controller.u_limit_ma must be > 0");
  for (std::size_t i = 0; i < gains.size(); ++i) {
    if (!(gains[i] > 0.0)) {
      return fail("controller.backstepping.k" + std::to_string(i + 1) + " must be > 0");
    }
  }
  if (!(pid.kp >= 0.0 && pid.ki >= 0.0 && pid.kd >= 0.0 && pid.derivative_filter_s > 0.0)) {
    return fail("controller.pid: kp, ki, kd >= 0 and derivative_filter_s > 0");
  }
  if (auto ok = identification.validate(); !ok) return ok;
  if (auto ok = reference.validate("controller.reference"); !ok) return ok;
  if (auto ok = excitation.validate("controller.excitation"); !ok) return ok;
  if (auto ok = probe.validate("controller.adaptive.probe"); !ok) return ok;
  if (!(load_rate_lambda_rad_s > 0.0)) return fail("controller.load_rate_lambda_rad_s > 0");
  return {};
}

ControlLaw::ControlLaw(const ControlSettings& s)
    : s_(s),
      identifier_(s.identification),
      pid_([&] {
        PidGains g = s.pid;
        g.u_limit_ma = s.u_limit_ma;
        return g;
      }()),
      backstepping_(s.gains, s.identification.valve, s.u_limit_ma),
      load_svf_(SvfCoefficients::make(s.load_rate_lambda_rad_s, s.dt_s)) {}

Expected<ControlLaw> ControlLaw::create(const ControlSettings& s) {
  if (auto ok = s.validate(); !ok) return ok.error();
  return ControlLaw(s);
}

ControlOutput ControlLaw::update(double t_s, const Measurement& m, bool sensors_ok,
                                 std::uint64_t plant_samples) noexcept {
  ControlOutput out;
  out.reference = s_.reference.evaluate(t_s);
  out.error_m = out.reference[0] - m.position_m;
  // Step 1: identify (frozen by invalid data inside the identifier).
  const bool identify = s_.mode == ControlMode::kIdentify || s_.mode == ControlMode::kAdaptive ||
                        (s_.mode == ControlMode::kBackstepping && s_.identify_in_backstepping);
  if (identify) identifier_.update(m, u_prev_, plant_samples);
  out.trusted = identifier_.trusted();
  out.condition = identifier_.condition();

  if (!sensors_ok || !m.finite()) {
    load_started_ = false;
    pid_.reset();
    out.phase = Phase::kSafe;
    out.u_ma = 0.0;
    out.theta = identifier_.theta();
    u_prev_ = 0.0;
    return out;
  }
  if (!load_started_) {
    load_filter_.reset(m.load_force_n);
    load_started_ = true;
  }
  load_filter_.update(load_svf_, m.load_force_n);

  double u = 0.0;
  switch (s_.mode) {
    case ControlMode::kIdentify:
      out.phase = Phase::kIdentify;
      out.theta = identifier_.theta();
      u = s_.excitation.evaluate(t_s)[0];
      break;
    case ControlMode::kPid:
      out.phase = Phase::kPid;
      out.theta = identifier_.theta();
      u = pid_.update(out.error_m, s_.dt_s);
      break;
    case ControlMode::kBackstepping:
      out.phase = Phase::kBackstepping;
      out.theta = s_.identification.theta_initial;
      u = backstepping_.update(out.reference, m, out.theta, load_filter_.derivative(), u_prev_);
      break;
    case ControlMode::kAdaptive:
      // Steps 2-3: once the estimate is trustworthy, backstepping uses it every period.
      handed_over_ = handed_over_ || out.trusted;
      out.theta = identifier_.theta();
      if (handed_over_) {
        out.phase = Phase::kBackstepping;
        u = backstepping_.update(out.reference, m, out.theta, load_filter_.derivative(), u_prev_);
      } else {
        out.phase = Phase::kPid;
        u = pid_.update(out.error_m, s_.dt_s) + s_.probe.evaluate(t_s)[0];
      }
      break;
  }
  out.terms = backstepping_.terms();
  if (!std::isfinite(u)) {
    u = 0.0;
    out.phase = Phase::kSafe;
  }
  u = std::clamp(u, -s_.u_limit_ma, s_.u_limit_ma);
  out.u_ma = u;
  u_prev_ = u;
  return out;
}

}  // namespace hil::control
