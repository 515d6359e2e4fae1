// single_rod_cylinder.fmu: a valve-controlled single-rod (differential) cylinder, the plant
// most industrial machines have and the rig's built-in model cannot be (README.md here has the
// equations). Two chamber pressures instead of one load pressure, a piston area on one side and
// an annulus on the other, the valve's four edges each with its own pressure drop, end stops.
#include <array>
#include <cmath>
#include <numbers>
#include <span>

#include "fmi/fmu_slave_export.hpp"

namespace {

using hil::fmi::slave::Kind;
using hil::fmi::slave::Type;
using hil::fmi::slave::VariableSpec;

enum Vr : unsigned {
  kU,
  kLoad,
  kSpoolSetpoint,
  kX1,
  kX2,
  kPl,
  kX4,
  kPa,
  kPb,
  kAcc,
  kRodForce,
  kPistonD,
  kRodD,
  kMass,
  kSpring,
  kDamping,
  kBeta,
  kCd,
  kSpoolD,
  kPs,
  kPt,
  kRho,
  kTau,
  kKv,
  kLeak,
  kStroke,
  kDeadA,
  kDeadB,
  kStopK,
  kStopB,
  kPtrans,
  kSubsteps,
  kInitialPos,
  kPbStart,
  kAlpha,
  kCount
};

constexpr std::array<VariableSpec, kCount> kVariables = {{
    {"valve_current_ma", Kind::kInput, Type::kReal, 0.0, "valve current u, mA"},
    {"load_force_n", Kind::kInput, Type::kReal, 0.0,
     "external load force F_L, N (opposes extension)"},
    {"spool_setpoint_m", Kind::kInput, Type::kReal, 0.0,
     "spool position command, m, added to k_v u (a servo-valve driven in metres)"},
    {"x1_m", Kind::kOutput, Type::kReal, 0.0, "piston position from mid-stroke, m"},
    {"x2_m_s", Kind::kOutput, Type::kReal, 0.0, "piston velocity, m/s"},
    {"load_pressure_pa", Kind::kOutput, Type::kReal, 0.0,
     "load pressure p_A - alpha p_B, Pa (force / A_A)"},
    {"x4_m", Kind::kOutput, Type::kReal, 0.0, "spool position, m"},
    {"p_a_pa", Kind::kOutput, Type::kReal, 0.0, "piston-side chamber pressure, Pa"},
    {"p_b_pa", Kind::kOutput, Type::kReal, 0.0, "rod-side chamber pressure, Pa"},
    {"acceleration_m_s2", Kind::kOutput, Type::kReal, 0.0,
     "piston acceleration, m/s^2 (an accelerometer on the load)"},
    {"rod_force_n", Kind::kOutput, Type::kReal, 0.0,
     "force the rod transmits, p_A A_A - p_B A_B, N (a load cell at the rod end)"},
    {"piston_diameter_m", Kind::kParameter, Type::kReal, 0.032, "D: piston area A_A = pi D^2/4"},
    {"rod_diameter_m", Kind::kParameter, Type::kReal, 0.020, "d: annulus A_B = pi (D^2 - d^2)/4"},
    {"load_mass_kg", Kind::kParameter, Type::kReal, 100.0, "m"},
    {"spring_stiffness_n_per_m", Kind::kParameter, Type::kReal, 1e5, "k_c"},
    {"damping_n_s_per_m", Kind::kParameter, Type::kReal, 10.0, "b_c"},
    {"bulk_modulus_pa", Kind::kParameter, Type::kReal, 1.7e9, "beta_e"},
    {"discharge_coefficient", Kind::kParameter, Type::kReal, 0.62, "C_d"},
    {"spool_diameter_m", Kind::kParameter, Type::kReal, 0.01, "d_v: area gradient w = pi d_v"},
    {"supply_pressure_pa", Kind::kParameter, Type::kReal, 2.1e7, "p_s"},
    {"tank_pressure_pa", Kind::kParameter, Type::kReal, 0.0, "p_t"},
    {"oil_density_kg_per_m3", Kind::kParameter, Type::kReal, 890.0, "rho"},
    {"valve_time_constant_s", Kind::kParameter, Type::kReal, 0.05, "tau_v"},
    {"valve_gain_m_per_ma", Kind::kParameter, Type::kReal, 0.015e-3, "k_v"},
    {"leakage_m3_per_s_pa", Kind::kParameter, Type::kReal, 2.74e-12, "internal leakage A <-> B"},
    {"stroke_m", Kind::kParameter, Type::kReal, 0.4, "full stroke, centred on x1 = 0"},
    {"dead_volume_a_m3", Kind::kParameter, Type::kReal, 1.0e-5,
     "chamber A's volume at x1 = -stroke/2"},
    {"dead_volume_b_m3", Kind::kParameter, Type::kReal, 1.0e-5,
     "chamber B's volume at x1 = +stroke/2"},
    {"stop_stiffness_n_per_m", Kind::kParameter, Type::kReal, 5e7, "end stop stiffness"},
    {"stop_damping_n_s_per_m", Kind::kParameter, Type::kReal, 2e4, "end stop damping"},
    {"transition_pressure_pa", Kind::kParameter, Type::kReal, 1e5,
     "orifice: laminar below this drop"},
    {"substeps", Kind::kParameter, Type::kInteger, 4.0, "RK4 substeps per communication step",
     false},
    {"initial_position_m", Kind::kParameter, Type::kReal, 0.0, "start here, at rest", false},
    {"initial_p_b_pa", Kind::kParameter, Type::kReal, 1.05e7,
     "p_B at the start; p_A balances the load", false},
    {"area_ratio", Kind::kCalculatedParameter, Type::kReal, 0.0, "alpha = A_B / A_A"},
}};

using State = std::array<double, 5>;  // x, v, p_A, p_B, x_v

// Turbulent orifice flow sign(dp) C sqrt(|dp|), laminar (linear) below the transition pressure
// so that its slope stays finite where the drop vanishes.
double orifice(double c, double dp, double p_tr) {
  return c * dp / std::sqrt(std::sqrt(dp * dp + p_tr * p_tr));
}

struct SingleRodCylinder {
  static constexpr const char* kModelName = "single_rod_cylinder";
  static constexpr const char* kIdentifier = "single_rod_cylinder";
  static constexpr const char* kDescription =
      "Valve-controlled single-rod (differential) cylinder with end stops";
  static constexpr double kStepSize = 1e-3;
  static std::span<const VariableSpec> variables() { return kVariables; }

  const char* initialize(std::span<double> v) noexcept {
    if (const char* err = retune(v)) return err;
    if (!(v[kSubsteps] >= 1 && v[kSubsteps] <= 1000)) return "substeps must be in [1, 1000]";
    x_ = {v[kInitialPos], 0.0, 0.0, v[kPbStart], 0.0};
    // At rest: p_A A_A - p_B A_B carries the spring and the load.
    x_[2] = (v[kSpring] * x_[0] + v[kLoad] + x_[3] * a_b_) / a_a_;
    publish(v);
    return nullptr;
  }

  const char* retune(std::span<double> v) noexcept {
    const double d = v[kPistonD], r = v[kRodD];
    if (!(d > 0.0 && r >= 0.0 && r < d)) return "need 0 <= rod_diameter_m < piston_diameter_m";
    for (unsigned i = kMass; i <= kPtrans; ++i) {
      if (!std::isfinite(v[i]) || (v[i] <= 0.0 && i != kDamping && i != kPt && i != kSpring)) {
        return "every parameter must be finite and > 0 (damping, spring, tank pressure >= 0)";
      }
    }
    a_a_ = std::numbers::pi / 4.0 * d * d;
    a_b_ = std::numbers::pi / 4.0 * (d * d - r * r);
    v[kAlpha] = a_b_ / a_a_;
    return nullptr;
  }

  const char* step(std::span<double> v, double t, double h) noexcept {
    (void)t;
    const int n = static_cast<int>(v[kSubsteps]);
    const double hs = h / n;
    for (int i = 0; i < n; ++i) rk4(v, hs);
    if (!std::isfinite(x_[0] + x_[1] + x_[2] + x_[3] + x_[4])) return "the state diverged";
    publish(v);
    return nullptr;
  }

 private:
  State derivative(std::span<const double> v, const State& s) const noexcept {
    const double u = v[kU], f_load = v[kLoad];
    const double half = 0.5 * v[kStroke];
    const double xv = s[4];
    const double c =
        v[kCd] * std::numbers::pi * v[kSpoolD] * std::abs(xv) * std::sqrt(2.0 / v[kRho]);
    const double ps = v[kPs], pt = v[kPt], ptr = v[kPtrans];
    const double pa = s[2], pb = s[3];
    // Spool forward: P -> A and B -> T; backward: A -> T and P -> B.
    const double qa = xv >= 0.0 ? orifice(c, ps - pa, ptr) : -orifice(c, pa - pt, ptr);
    const double qb = xv >= 0.0 ? orifice(c, pb - pt, ptr) : -orifice(c, ps - pb, ptr);
    const double ql = v[kLeak] * (pa - pb);
    const double va = v[kDeadA] + a_a_ * (half + s[0]);
    const double vb = v[kDeadB] + a_b_ * (half - s[0]);
    const double pen = s[0] > half ? s[0] - half : (s[0] < -half ? s[0] + half : 0.0);
    double f_stop = 0.0;
    if (pen != 0.0) {
      f_stop = -v[kStopK] * pen - v[kStopB] * s[1];
      if (f_stop * pen > 0.0) f_stop = 0.0;  // a stop only pushes back
    }
    State d;
    d[0] = s[1];
    d[1] = (pa * a_a_ - pb * a_b_ - v[kSpring] * s[0] - v[kDamping] * s[1] - f_load + f_stop) /
           v[kMass];
    d[2] = v[kBeta] / std::max(va, 1e-9) * (qa - a_a_ * s[1] - ql);
    d[3] = v[kBeta] / std::max(vb, 1e-9) * (a_b_ * s[1] + ql - qb);
    d[4] = (v[kKv] * u + v[kSpoolSetpoint] - xv) / v[kTau];
    return d;
  }

  void rk4(std::span<const double> v, double h) noexcept {
    const auto add = [](const State& a, const State& b, double k) {
      State r;
      for (int i = 0; i < 5; ++i) r[i] = a[i] + k * b[i];
      return r;
    };
    const State k1 = derivative(v, x_);
    const State k2 = derivative(v, add(x_, k1, 0.5 * h));
    const State k3 = derivative(v, add(x_, k2, 0.5 * h));
    const State k4 = derivative(v, add(x_, k3, h));
    for (int i = 0; i < 5; ++i) x_[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }

  void publish(std::span<double> v) const noexcept {
    v[kAcc] = derivative(v, x_)[1];
    v[kRodForce] = x_[2] * a_a_ - x_[3] * a_b_;
    v[kX1] = x_[0];
    v[kX2] = x_[1];
    v[kPa] = x_[2];
    v[kPb] = x_[3];
    v[kPl] = x_[2] - v[kAlpha] * x_[3];
    v[kX4] = x_[4];
  }

  State x_{};
  double a_a_ = 0.0, a_b_ = 0.0;
};

}  // namespace

EHS_HIL_FMU(SingleRodCylinder)
