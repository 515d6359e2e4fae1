#pragma once
// Physical parameters of the valve-controlled symmetric cylinder (paper Table 1) and the nine
// lumped parameters theta of Eq. 12 that they map to.
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "core/checks.hpp"
#include "core/expected.hpp"
#include "core/theta.hpp"

namespace hil::plant {

/// Table 1 in SI units, plus the total volume the paper leaves out.
struct CylinderSettings {
  double spring_stiffness_n_per_m = 1e5;               ///< k_c
  double damping_n_s_per_m = 10.0;                     ///< b_c
  double piston_diameter_m = 0.032;                    ///< D
  double rod_diameter_m = 0.020;                       ///< d
  double load_mass_kg = 100.0;                         ///< m
  double bulk_modulus_pa = 1.7e9;                      ///< beta_e
  double discharge_coefficient = 0.62;                 ///< C_d
  double spool_diameter_m = 0.01;                      ///< d_v; area gradient w = pi d_v
  double supply_pressure_pa = 2.1e7;                   ///< p_s
  double tanh_gain_per_m = 1000.0;                     ///< k_a of Eq. 6, 1/m
  double oil_density_kg_per_m3 = 890.0;                ///< rho
  double valve_time_constant_s = 0.05;                 ///< tau_v
  double valve_gain_m_per_ma = 0.015e-3;               ///< k_v
  double leak_gap_width_m = std::numbers::pi * 0.032;  ///< b (pi D reproduces Table 2)
  double leak_gap_height_m = 1e-4;                     ///< delta
  double oil_viscosity_pa_s = 0.051;                   ///< mu
  double leak_length_m = 0.06;                         ///< L
  double total_volume_m3 = 5.0e-5;  ///< V_t (not in the paper; from Table 2's theta31)

  /// Annulus area A_c = pi/4 (D^2 - d^2), m^2.
  [[nodiscard]] double piston_area_m2() const noexcept {
    return std::numbers::pi / 4.0 *
           (piston_diameter_m * piston_diameter_m - rod_diameter_m * rod_diameter_m);
  }
  /// Internal leakage coefficient C_l = b delta^3 / (12 mu L), m^3/(s Pa).
  [[nodiscard]] double leakage_coefficient() const noexcept {
    return leak_gap_width_m * std::pow(leak_gap_height_m, 3) /
           (12.0 * oil_viscosity_pa_s * leak_length_m);
  }
  /// Valve area gradient w = pi d_v, m.
  [[nodiscard]] double area_gradient_m() const noexcept {
    return std::numbers::pi * spool_diameter_m;
  }
  /// The lumped parameters of Eq. 12.
  [[nodiscard]] Theta theta() const noexcept {
    const double m = load_mass_kg;
    const double a = piston_area_m2();
    const double hyd = 4.0 * bulk_modulus_pa / total_volume_m3;
    return {spring_stiffness_n_per_m / m,
            damping_n_s_per_m / m,
            1.0 / m,
            a / m,
            hyd * a,
            hyd * leakage_coefficient(),
            hyd * discharge_coefficient * area_gradient_m() / std::sqrt(oil_density_kg_per_m3),
            1.0 / valve_time_constant_s,
            valve_gain_m_per_ma / valve_time_constant_s};
  }
  /// @nonrt Rejects non-physical values, naming the parameter.
  [[nodiscard]] Expected<void> validate() const;
  /// @nonrt Multiplies the named parameter by factor (scheduled changes); error if unknown.
  [[nodiscard]] Expected<void> scale(const std::string& name, double factor);
};

/// The parameters by their config names ([plant] keys), in Table 1's order.
const std::vector<std::pair<const char*, double CylinderSettings::*>>& cylinder_fields();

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

}  // namespace hil::plant
