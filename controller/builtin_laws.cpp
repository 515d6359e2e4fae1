#include "controller/builtin_laws.hpp"

namespace hil::control {

std::array<double, kBuiltinValueCount> builtin_values(const PidSettings& pid,
                                                      const BacksteppingGains& gains) noexcept {
  return {pid.kp, pid.ki, pid.kd, gains[0], gains[1], gains[2], gains[3]};
}

PidLaw::PidLaw(const PidSettings& s, double u_limit_ma, double dt_s) noexcept
    : pid_([&] {
        PidSettings g = s;
        g.u_limit_ma = u_limit_ma;
        return g;
      }()),
      dt_s_(dt_s) {}

AdaptiveLaw::AdaptiveLaw(const ControlSettings& s) noexcept
    : pid_(s.pid, s.u_limit_ma, s.dt_s),
      backstepping_(s.gains, s.identification.valve, s.u_limit_ma),
      probe_(s.probe),
      handover_(s.switch_blend_s, s.dt_s) {}

double AdaptiveLaw::step(const LawInput& in) noexcept {
  // Steps 2-3: once the estimate is trustworthy, backstepping uses it every period.
  if (!handed_over_ && in.theta_trusted) {
    handed_over_ = true;
    const double u = backstepping_.step(in);
    handover_.start(in.u_prev_ma, u);
    return handover_.apply(u);
  }
  if (handed_over_) return handover_.apply(backstepping_.step(in));
  return pid_.step(in) + probe_.evaluate(in.t_s)[0];
}

std::unique_ptr<Law> make_builtin_law(const ControlSettings& s) {
  switch (s.mode) {
    case ControlMode::kIdentify:
      return std::make_unique<IdentifyLaw>(s.excitation);
    case ControlMode::kPid:
      return std::make_unique<PidLaw>(s.pid, s.u_limit_ma, s.dt_s);
    case ControlMode::kBackstepping:
      return std::make_unique<BacksteppingLaw>(s.gains, s.identification.valve, s.u_limit_ma);
    case ControlMode::kAdaptive:
      return std::make_unique<AdaptiveLaw>(s);
    case ControlMode::kExternal:
      break;
  }
  return nullptr;
}

LawNeeds builtin_needs(ControlMode mode) noexcept {
  switch (mode) {
    case ControlMode::kBackstepping:
      return {.live_theta = false, .prediction = true};
    case ControlMode::kAdaptive:
      return {.live_theta = true, .prediction = true};
    default:
      return {};
  }
}

}  // namespace hil::control
