#pragma once
#include <Eigen/Core>

#include "core/checks.hpp"
#include "core/expected.hpp"
#include "plant_sim/cylinder_settings.hpp"

namespace hil::plant {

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
