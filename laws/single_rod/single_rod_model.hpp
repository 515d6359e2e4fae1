#pragma once
// The single-rod cylinder as the laws of this folder know it: the equations of
// examples/single_rod_cylinder (its README), with the same parameters as law keys. Two chamber
// pressures, a piston area and an annulus, the valve's four edges; no end stops (the laws keep
// the piston away from them).
#include <array>
#include <cmath>
#include <numbers>
#include <span>

namespace single_rod {

/// State: position x, velocity v, chamber pressures p_A, p_B, spool position x_v.
using State = std::array<double, 5>;
enum StateIndex : int { kX, kV, kPa, kPb, kXv };

/// The model's parameters (SI units), from the law's keys in the order of kModelKeys.
struct Cylinder {
  double area_a = 0.0, area_b = 0.0;  // A_A, A_B
  double mass = 0.0, spring = 0.0, damping = 0.0, beta = 0.0;
  double orifice = 0.0;  // C_d pi d_v sqrt(2 / rho): flow per metre of spool and sqrt(Pa)
  double supply = 0.0, tank = 0.0, tau = 0.0, valve_gain = 0.0, leakage = 0.0;
  double half_stroke = 0.0, dead_a = 0.0, dead_b = 0.0, transition = 0.0;

  /// From the keys: piston and rod diameter, mass, spring, damping, bulk modulus, C_d, spool
  /// diameter, p_s, p_t, rho, tau_v, k_v, leakage, stroke, dead volumes A and B, p_tr.
  static Cylinder of(std::span<const double> k) noexcept {
    Cylinder c;
    c.area_a = std::numbers::pi / 4.0 * k[0] * k[0];
    c.area_b = std::numbers::pi / 4.0 * (k[0] * k[0] - k[1] * k[1]);
    c.mass = k[2];
    c.spring = k[3];
    c.damping = k[4];
    c.beta = k[5];
    c.orifice = k[6] * std::numbers::pi * k[7] * std::sqrt(2.0 / k[10]);
    c.supply = k[8];
    c.tank = k[9];
    c.tau = k[11];
    c.valve_gain = k[12];
    c.leakage = k[13];
    c.half_stroke = 0.5 * k[14];
    c.dead_a = k[15];
    c.dead_b = k[16];
    c.transition = k[17];
    return c;
  }

  /// The orifice's pressure function: sign(dp) sqrt(|dp|), laminar below p_tr.
  [[nodiscard]] double psi(double dp) const noexcept {
    return dp / std::sqrt(std::sqrt(dp * dp + transition * transition));
  }
  [[nodiscard]] double volume_a(double x) const noexcept {
    return std::max(dead_a + area_a * (half_stroke + x), 1e-9);
  }
  [[nodiscard]] double volume_b(double x) const noexcept {
    return std::max(dead_b + area_b * (half_stroke - x), 1e-9);
  }
  /// The hydraulic force p_A A_A - p_B A_B, N.
  [[nodiscard]] double force(double pa, double pb) const noexcept {
    return pa * area_a - pb * area_b;
  }
  /// The force's rate for spool x_v: x_v G(sign of x_v) - H (the model's dF/dt split into the
  /// part the spool drives and the rest).
  [[nodiscard]] double force_gain(const State& s, bool forward) const noexcept {
    const double ga = forward ? psi(supply - s[kPa]) : psi(s[kPa] - tank);
    const double gb = forward ? psi(s[kPb] - tank) : psi(supply - s[kPb]);
    return beta * orifice * (area_a * ga / volume_a(s[kX]) + area_b * gb / volume_b(s[kX]));
  }
  [[nodiscard]] double force_drift(const State& s) const noexcept {
    const double va = volume_a(s[kX]), vb = volume_b(s[kX]);
    const double ql = leakage * (s[kPa] - s[kPb]);
    return beta * (s[kV] * (area_a * area_a / va + area_b * area_b / vb) +
                   ql * (area_a / va + area_b / vb));
  }
  /// The acceleration under load force f_load.
  [[nodiscard]] double acceleration(const State& s, double f_load) const noexcept {
    return (force(s[kPa], s[kPb]) - spring * s[kX] - damping * s[kV] - f_load) / mass;
  }
  /// The state's derivative under current u_ma.
  [[nodiscard]] State derivative(const State& s, double u_ma, double f_load) const noexcept {
    const double xv = s[kXv];
    const double c = orifice * std::abs(xv);
    const double qa = xv >= 0.0 ? c * psi(supply - s[kPa]) : -c * psi(s[kPa] - tank);
    const double qb = xv >= 0.0 ? c * psi(s[kPb] - tank) : -c * psi(supply - s[kPb]);
    const double ql = leakage * (s[kPa] - s[kPb]);
    return {s[kV], acceleration(s, f_load), beta / volume_a(s[kX]) * (qa - area_a * s[kV] - ql),
            beta / volume_b(s[kX]) * (area_b * s[kV] + ql - qb), (valve_gain * u_ma - xv) / tau};
  }
  /// The state after time h under u_ma held (RK4 in steps of at most 0.25 ms).
  [[nodiscard]] State advance(State s, double u_ma, double f_load, double h) const noexcept {
    const int n = std::max(1, static_cast<int>(std::ceil(h / 2.5e-4)));
    const double d = h / n;
    const auto add = [](const State& a, const State& b, double k) {
      State r;
      for (int i = 0; i < 5; ++i) r[i] = a[i] + k * b[i];
      return r;
    };
    for (int i = 0; i < n; ++i) {
      const State k1 = derivative(s, u_ma, f_load);
      const State k2 = derivative(add(s, k1, 0.5 * d), u_ma, f_load);
      const State k3 = derivative(add(s, k2, 0.5 * d), u_ma, f_load);
      const State k4 = derivative(add(s, k3, d), u_ma, f_load);
      for (int j = 0; j < 5; ++j) s[j] += d / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    }
    return s;
  }
};

}  // namespace single_rod
