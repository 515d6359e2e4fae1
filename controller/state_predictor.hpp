#pragma once
// The identified model of Eq. 11 (theta, the valve constants) integrated forward with the
// valve current held: the controller's prediction of the state at the instant its command will
// act, so that it can compensate for the loop's known timing (the measurement's age and the
// plant applying the command from its next sample). RK4, steps of at most 0.25 ms.
#include <algorithm>
#include <array>
#include <cmath>

#include "controller/measurement.hpp"
#include "core/theta.hpp"

namespace hil::control {

/// @rt The measured state m carried forward by horizon_s with u_ma held and the load force
/// growing at load_rate_n_per_s. horizon_s <= 0 returns m.
inline Measurement predict_state(const Measurement& m, const Theta& th, const ValveConstants& v,
                                 double u_ma, double load_rate_n_per_s, double horizon_s) noexcept {
  if (!(horizon_s > 0.0)) return m;
  using State = std::array<double, 4>;
  const auto f = [&](const State& x, double force) {
    const double g =
        std::sqrt(std::abs(v.supply_pressure_pa - std::tanh(v.tanh_gain_per_m * x[3]) * x[2]));
    return State{x[1], -th[kT21] * x[0] - th[kT22] * x[1] - th[kT23] * force + th[kT24] * x[2],
                 -th[kT31] * x[1] - th[kT32] * x[2] + th[kT33] * g * x[3],
                 -th[kT41] * x[3] + th[kT42] * u_ma};
  };
  const int steps = std::max(1, static_cast<int>(std::ceil(horizon_s / 0.25e-3)));
  const double h = horizon_s / steps;
  State x{m.position_m, m.velocity_m_per_s, m.load_pressure_pa, m.spool_position_m};
  double force = m.load_force_n;
  const auto add = [](const State& a, const State& b, double s) {
    return State{a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2], a[3] + s * b[3]};
  };
  for (int i = 0; i < steps; ++i) {
    const double fm = force + 0.5 * h * load_rate_n_per_s, fe = force + h * load_rate_n_per_s;
    const State k1 = f(x, force);
    const State k2 = f(add(x, k1, 0.5 * h), fm);
    const State k3 = f(add(x, k2, 0.5 * h), fm);
    const State k4 = f(add(x, k3, h), fe);
    for (int j = 0; j < 4; ++j) x[j] += h / 6.0 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
    force = fe;
  }
  return {x[0], x[1], x[2], x[3], force};
}

}  // namespace hil::control
