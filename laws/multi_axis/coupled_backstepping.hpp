#pragma once
// Coupled backstepping for N legs on one rigid body (README.md beside this file): the paper's
// four steps (controller/backstepping.cpp) with the single cylinder's mass and load replaced
// by the body's through the Jacobian, and the legs' states carried to the instant the commands
// act together on the same model. Fixed-size, no allocation: the controller's loop runs it.
#include <Eigen/Core>
#include <Eigen/LU>

#include <algorithm>
#include <array>
#include <cmath>

#include "controller/backstepping_settings.hpp"
#include "controller/measurement.hpp"
#include "controller/reference.hpp"
#include "core/theta.hpp"
#include "multi_axis/body_dynamics.hpp"
#include "plant_sim/cylinder_settings.hpp"

namespace multi_axis_law {

namespace ma = hil::multi_axis;

template <int N>
class CoupledBackstepping {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;
  using Legs = std::array<hil::control::Measurement, N>;
  using Range = std::array<double, N>;

  explicit CoupledBackstepping(const hil::control::ValveConstants& valve) : valve_(valve) {}

  // The paper's four steps (controller/backstepping.cpp) with the single cylinder's mass and
  // load replaced by the body's through the Jacobian: steps 1-2 as one vector equation,
  //   M_L L'' = A p - k x - b L' - f_g     (the model's leg accelerations)
  //   a2 = (M_L (k1k2 (r - x1) + (k1 + k2)(r' - x2) + r'') + k x1 + b x2 + f_g) / A
  // (the load pressures that give every leg its asked acceleration together), its first two
  // derivatives along the model; steps 3-4 per leg's chamber and valve, as the paper's.
  void update(const std::array<hil::control::Derivatives, N>& r, const Legs& m,
              const ma::LegSpace& ls, const hil::Theta& th,
              const hil::control::BacksteppingGains& gains, const Range& low, const Range& high,
              Range& u) const noexcept {
    const auto [k1, k2, k3, k4] = gains;
    const double kk = k1 * k2, ks = k1 + k2, a = area_m2_, kc = spring_n_m_, bc = damper_n_s_m_;
    const double ps = valve_.supply_pressure_pa, ka = valve_.tanh_gain_per_m;
    const Eigen::Matrix<double, N, N> ml = ls.mass.topLeftCorner<N, N>();
    const auto solve = ml.partialPivLu();
    Vec x1, x2, x3, x4, hold, g, tanh4, dx3, dx4, r0, r1, r2, r3, r4;
    for (int i = 0; i < N; ++i) {
      x1[i] = m[i].position_m;
      x2[i] = m[i].velocity_m_per_s;
      x3[i] = m[i].load_pressure_pa;
      x4[i] = m[i].spool_position_m;
      hold[i] = ls.holding_n[i];
      tanh4[i] = std::tanh(ka * x4[i]);
      g[i] = std::max(std::sqrt(std::abs(ps - tanh4[i] * x3[i])), 1e-3 * std::sqrt(ps));
      dx3[i] = -th[hil::kT31] * x2[i] - th[hil::kT32] * x3[i] + th[hil::kT33] * g[i] * x4[i];
      dx4[i] = -th[hil::kT41] * x4[i] + th[hil::kT42] * u[i];
      r0[i] = r[i][0];
      r1[i] = r[i][1];
      r2[i] = r[i][2];
      r3[i] = r[i][3];
      r4[i] = r[i][4];
    }
    const Vec dx2 = solve.solve(a * x3 - kc * x1 - bc * x2 - hold);
    const Vec ddx2 = solve.solve(a * dx3 - kc * x2 - bc * dx2);
    const Vec a2 = (ml * (kk * (r0 - x1) + ks * (r1 - x2) + r2) + kc * x1 + bc * x2 + hold) / a;
    const Vec da2 = (ml * (kk * (r1 - x2) + ks * (r2 - dx2) + r3) + kc * x2 + bc * dx2) / a;
    const Vec dda2 = (ml * (kk * (r2 - dx2) + ks * (r3 - ddx2) + r4) + kc * dx2 + bc * ddx2) / a;
    for (int i = 0; i < N; ++i) {
      const double e3 = x3[i] - a2[i];
      const double n = -k3 * e3 + da2[i] + th[hil::kT31] * x2[i] + th[hil::kT32] * x3[i];
      const double dn =
          -k3 * (dx3[i] - da2[i]) + dda2[i] + th[hil::kT31] * dx2[i] + th[hil::kT32] * dx3[i];
      const double a3 = n / (th[hil::kT33] * g[i]);
      const double s = ps - tanh4[i] * x3[i];
      const double ds = -ka * (1.0 - tanh4[i] * tanh4[i]) * dx4[i] * x3[i] - tanh4[i] * dx3[i];
      const double dg = (s >= 0.0 ? 1.0 : -1.0) * ds / (2.0 * g[i]);
      const double da3 = (dn * g[i] - n * dg) / (th[hil::kT33] * g[i] * g[i]);
      const double ui = (-k4 * (x4[i] - a3) + da3 + th[hil::kT41] * x4[i]) / th[hil::kT42];
      u[i] = std::isfinite(ui) ? std::clamp(ui, low[i], high[i]) : 0.0;
    }
  }

  // The legs' states carried ahead_s forward together on the body's model (M_L), each valve's
  // command in force held (RK4, steps of at most 0.25 ms): the measured states, not the
  // single-leg predictions (the legs move each other).
  void predict(Legs& m, const ma::LegSpace& ls, const hil::Theta& th, const Range& u,
               double horizon_s) const noexcept {
    if (!(horizon_s > 0.0)) return;
    using State = Eigen::Matrix<double, 4 * N, 1>;
    const Eigen::Matrix<double, N, N> ml = ls.mass.topLeftCorner<N, N>();
    const auto solve = ml.partialPivLu();
    const double ps = valve_.supply_pressure_pa, ka = valve_.tanh_gain_per_m;
    const auto f = [&](const State& x) {
      State d;
      Vec net;
      for (int i = 0; i < N; ++i) {
        const double x1 = x[4 * i], x2 = x[4 * i + 1], x3 = x[4 * i + 2], x4 = x[4 * i + 3];
        net[i] = area_m2_ * x3 - spring_n_m_ * x1 - damper_n_s_m_ * x2 - ls.holding_n[i];
        const double g = std::sqrt(std::abs(ps - std::tanh(ka * x4) * x3));
        d[4 * i] = x2;
        d[4 * i + 2] = -th[hil::kT31] * x2 - th[hil::kT32] * x3 + th[hil::kT33] * g * x4;
        d[4 * i + 3] = -th[hil::kT41] * x4 + th[hil::kT42] * u[i];
      }
      const Vec acc = solve.solve(net);
      for (int i = 0; i < N; ++i) d[4 * i + 1] = acc[i];
      return d;
    };
    State x;
    for (int i = 0; i < N; ++i) {
      x.template segment<4>(4 * i) << m[i].position_m, m[i].velocity_m_per_s, m[i].load_pressure_pa,
          m[i].spool_position_m;
    }
    const int steps = std::max(1, static_cast<int>(std::ceil(horizon_s / 0.25e-3)));
    const double h = horizon_s / steps;
    for (int k = 0; k < steps; ++k) {
      const State a = f(x), b = f(x + 0.5 * h * a), c = f(x + 0.5 * h * b), d = f(x + h * c);
      x += h / 6.0 * (a + 2.0 * b + 2.0 * c + d);
    }
    for (int i = 0; i < N; ++i) {
      m[i].position_m = x[4 * i];
      m[i].velocity_m_per_s = x[4 * i + 1];
      m[i].load_pressure_pa = x[4 * i + 2];
      m[i].spool_position_m = x[4 * i + 3];
    }
  }

 private:
  hil::control::ValveConstants valve_;
  // Table 1's cylinder, every leg's (the law's model of it).
  const double area_m2_ = hil::plant::CylinderSettings{}.piston_area_m2();
  const double spring_n_m_ = hil::plant::CylinderSettings{}.spring_stiffness_n_per_m;
  const double damper_n_s_m_ = hil::plant::CylinderSettings{}.damping_n_s_per_m;
};

}  // namespace multi_axis_law
