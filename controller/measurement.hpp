#pragma once
// What the controller measures through the wire, in engineering units.
#include <cmath>

namespace hil::control {

/// One sample of the sensors (the paper measures every state and the load force).
struct Measurement {
  double position_m = 0.0;        ///< x1
  double velocity_m_per_s = 0.0;  ///< x2
  double load_pressure_pa = 0.0;  ///< x3 = p_L
  double spool_position_m = 0.0;  ///< x4
  double load_force_n = 0.0;      ///< F_L
  /// @rt True if every value is finite.
  [[nodiscard]] bool finite() const noexcept {
    return std::isfinite(position_m) && std::isfinite(velocity_m_per_s) &&
           std::isfinite(load_pressure_pa) && std::isfinite(spool_position_m) &&
           std::isfinite(load_force_n);
  }
};

/// @rt The straight line between two samples at fraction f (0: a, 1: b), for a gap's missed
/// samples.
[[nodiscard]] inline Measurement between(const Measurement& a, const Measurement& b,
                                         double f) noexcept {
  const auto mix = [f](double x, double y) { return x + f * (y - x); };
  return {mix(a.position_m, b.position_m), mix(a.velocity_m_per_s, b.velocity_m_per_s),
          mix(a.load_pressure_pa, b.load_pressure_pa), mix(a.spool_position_m, b.spool_position_m),
          mix(a.load_force_n, b.load_force_n)};
}

/// Constants of the valve the controller is given, not identified: supply pressure and the
/// tanh gain of Eq. 6 enter the regressor of the pressure equation.
struct ValveConstants {
  double supply_pressure_pa = 2.1e7;
  double tanh_gain_per_m = 1000.0;
  /// @rt sqrt(|p_s - tanh(k_a x4) x3|), the orifice term of Eq. 11.
  [[nodiscard]] double orifice_root(double x3, double x4) const noexcept {
    return std::sqrt(std::abs(supply_pressure_pa - std::tanh(tanh_gain_per_m * x4) * x3));
  }
};

}  // namespace hil::control
