#include "controller/backstepping.hpp"

#include <algorithm>
#include <cmath>

namespace hil::control {

double Backstepping::update(const Derivatives& r, const Measurement& m, const Theta& th,
                            double load_force_rate, double u_prev_ma) noexcept {
  const double x1 = m.position_m, x2 = m.velocity_m_per_s, x3 = m.load_pressure_pa;
  const double x4 = m.spool_position_m, f = m.load_force_n, df = load_force_rate;
  const auto [k1, k2, k3, k4] = k_;
  const double ps = valve_.supply_pressure_pa, ka = valve_.tanh_gain_per_m;

  // Model derivatives from the measured state and the estimate.
  const double tanh4 = std::tanh(ka * x4);
  const double s = ps - tanh4 * x3;
  // Keep g away from 0 (|p_L| ~ p_s): the law divides by it.
  const double g = std::max(std::sqrt(std::abs(s)), 1e-3 * std::sqrt(ps));
  const double dx2 = -th[kT21] * x1 - th[kT22] * x2 - th[kT23] * f + th[kT24] * x3;
  const double dx3 = -th[kT31] * x2 - th[kT32] * x3 + th[kT33] * g * x4;
  const double dx4 = -th[kT41] * x4 + th[kT42] * u_prev_ma;
  const double ddx2 = -th[kT21] * x2 - th[kT22] * dx2 - th[kT23] * df + th[kT24] * dx3;

  // Steps 1 and 2: linear in (x1, x2, F, r...).
  const double e1 = x1 - r[0];
  const double a1 = r[1] - k1 * e1;
  const double e2 = x2 - a1;
  const double c1 = th[kT21] - k1 * k2, c2 = th[kT22] - k1 - k2, kk = k1 * k2, ks = k1 + k2;
  const double a2 = (c1 * x1 + c2 * x2 + th[kT23] * f + kk * r[0] + ks * r[1] + r[2]) / th[kT24];
  const double da2 = (c1 * x2 + c2 * dx2 + th[kT23] * df + kk * r[1] + ks * r[2] + r[3]) / th[kT24];
  const double dda2 = (c1 * dx2 + c2 * ddx2 + kk * r[2] + ks * r[3] + r[4]) / th[kT24];

  // Step 3.
  const double e3 = x3 - a2;
  const double n = -k3 * e3 + da2 + th[kT31] * x2 + th[kT32] * x3;
  const double dn = -k3 * (dx3 - da2) + dda2 + th[kT31] * dx2 + th[kT32] * dx3;
  const double a3 = n / (th[kT33] * g);
  const double ds = -ka * (1.0 - tanh4 * tanh4) * dx4 * x3 - tanh4 * dx3;
  const double dg = (s >= 0.0 ? 1.0 : -1.0) * ds / (2.0 * g);
  const double da3 = (dn * g - n * dg) / (th[kT33] * g * g);

  // Step 4.
  const double e4 = x4 - a3;
  const double u = (-k4 * e4 + da3 + th[kT41] * x4) / th[kT42];
  terms_ = {{e1, e2, e3, e4}, {a1, a2, a3}, u};
  if (!std::isfinite(u)) return 0.0;
  return std::clamp(u, -u_limit_ma_, u_limit_ma_);
}

}  // namespace hil::control
