#pragma once
#include <Eigen/Core>

#include "core/checks.hpp"
#include "core/expected.hpp"
#include "plant_sim/cylinder_settings.hpp"

namespace hil::plant {

/// Options beyond the paper's model; all off reproduces the paper exactly.
struct LimitSettings {
  /// End stops at +-stroke_m/2 (a stiff spring-damper contact); off by default.
  bool end_stops = false;
  double stroke_m = 0.4;                ///< full stroke, centred on x1 = 0
  double stop_stiffness_n_per_m = 5e7;  ///< contact stiffness
  double stop_damping_n_s_per_m = 2e4;  ///< contact damping
  /// Physical orifice: a near-ideal sign (tanh with sign_gain_per_m) and signed flow
  /// Q ~ sign(dp) sqrt(|dp|), so |p_L| cannot exceed p_s. The paper's k_a = 1000 makes
  /// tanh(k_a x4) ~ 0.05 at the spool's travel, and sqrt(|p_s - tanh(k_a x4) x3|) then lets
  /// p_L grow to about twice p_s; off by default.
  bool pressure_limit = false;
  double sign_gain_per_m = 1e7;  ///< steepness of the sign in the physical orifice

  /// @nonrt Rejects non-physical values, naming the key (plant.limits.*).
  [[nodiscard]] Expected<void> validate() const {
    return Checks("plant.limits")
        .range_open_low("stroke_m", stroke_m, 0.0, 100.0)
        .above("stop_stiffness_n_per_m", stop_stiffness_n_per_m, 0.0)
        .at_least("stop_damping_n_s_per_m", stop_damping_n_s_per_m, 0.0)
        .above("sign_gain_per_m", sign_gain_per_m, 0.0)
        .result();
  }
};

/// Valve-controlled symmetric cylinder, paper Eq. 7 (x4 equation with the missing x4 restored):
///   x1' = x2
///   x2' = -th21 x1 - th22 x2 - th23 F_L + th24 x3                     (Eq. 2, divided by m)
///   x3' = -th31 x2 - th32 x3 + th33 sqrt(|p_s - tanh(k_a x4) x3|) x4  (Eq. 3 with Eq. 4, 6)
///   x4' = -th41 x4 + th42 u                                            (Eq. 1)
/// State [position m, velocity m/s, load pressure Pa, spool position m]; input u in mA; F_L in N.
/// th are the lumped parameters of Eq. 12, computed once from the physical parameters.
class CylinderModel {
 public:
  using State = Eigen::Vector4d;

  /// @nonrt Rejects non-physical parameters (non-positive mass, volume, bulk modulus ...).
  static Expected<CylinderModel> create(const CylinderSettings& params,
                                        const LimitSettings& limits = {});

  /// @rt Pure: depends only on its arguments and the immutable parameters.
  [[nodiscard]] State derivative(const State& x, double valve_current_ma,
                                 double load_force_n) const noexcept;

  /// The true lumped parameters of this plant.
  [[nodiscard]] const Theta& theta() const noexcept { return theta_; }
  /// The physical parameters it was built from.
  [[nodiscard]] const CylinderSettings& params() const noexcept { return params_; }
  /// The optional limits in force.
  [[nodiscard]] const LimitSettings& limits() const noexcept { return limits_; }
  /// Equilibrium for u = 0 and constant F_L: x1 = -F_L/k_c, everything else 0.
  [[nodiscard]] State equilibrium(double load_force_n) const noexcept;
  /// Static equilibrium held at position x1 against F_L: p_L carries spring and load, the spool
  /// opening feeds the leakage; holding_current_ma receives the valve current that keeps it.
  [[nodiscard]] State held_equilibrium(double position_m, double load_force_n,
                                       double* holding_current_ma) const noexcept;

 private:
  CylinderModel(const CylinderSettings& params, const LimitSettings& limits);
  CylinderSettings params_;
  LimitSettings limits_;
  Theta theta_;
  double supply_pressure_pa_;
  double tanh_gain_;
};

}  // namespace hil::plant
