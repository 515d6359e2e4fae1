#pragma once
// PID on the position error (paper Table 3: u in mA from e in m) with a first-order filtered
// derivative and conditional-integration anti-windup.
#include <algorithm>
#include <cmath>

#include "controller/pid_settings.hpp"
#include "core/checks.hpp"

namespace hil::control {

/// u = kp e + ki int e + kd s/(1 + Tf s) e, saturated. @rt for update().
class Pid {
 public:
  explicit Pid(const PidSettings& g = {}) noexcept : g_(g) {}
  /// @rt error_m = x_d - x1.
  double update(double error_m, double dt_s) noexcept {
    if (!started_) {
      prev_error_ = error_m;
      started_ = true;
    }
    const double tf = g_.derivative_filter_s;
    d_ = (tf * d_ + g_.kd * (error_m - prev_error_)) / (tf + dt_s);
    prev_error_ = error_m;
    const double unsat = g_.kp * error_m + g_.ki * (integral_ + error_m * dt_s) + d_;
    const double u = std::clamp(unsat, -g_.u_limit_ma, g_.u_limit_ma);
    // Integrate only while not saturated, or when the error drives out of saturation.
    if (u == unsat || (unsat > u) != (error_m > 0.0)) integral_ += error_m * dt_s;
    return u;
  }
  /// @rt New gains from the next update on; the integral and the filtered derivative carry
  /// over (a live gain change, not a restart). The output limit stays.
  void set_gains(double kp, double ki, double kd) noexcept {
    g_.kp = kp;
    g_.ki = ki;
    g_.kd = kd;
  }
  /// @rt Restart from rest (bumpless restart is the caller's business).
  void reset() noexcept {
    integral_ = 0.0;
    d_ = 0.0;
    started_ = false;
  }

 private:
  PidSettings g_;
  double integral_ = 0.0;
  double d_ = 0.0;
  double prev_error_ = 0.0;
  bool started_ = false;
};

}  // namespace hil::control
