#pragma once
// Four-step backstepping for the valve-controlled cylinder (paper Section 4), on the full model
// of Eq. 11 with theta estimated, and the derivatives of the virtual controls computed
// analytically from the model and the reference's derivatives r..r'''':
//   e1 = x1 - r,            a1 = r' - k1 e1                                  (x2 desired)
//   e2 = x2 - a1,           a2 = [(th21 - k1k2) x1 + (th22 - k1 - k2) x2 + th23 F
//                                 + k1k2 r + (k1 + k2) r' + r''] / th24       (x3 desired)
//   e3 = x3 - a2,           a3 = (-k3 e3 + a2' + th31 x2 + th32 x3) / (th33 g),
//                           g = sqrt(|p_s - tanh(k_a x4) x3|)                 (x4 desired)
//   e4 = x4 - a3,           u  = (-k4 e4 + a3' + th41 x4) / th42
// giving e_i' = -k_i e_i + (coupling to e_i+1). a2', a2'', a3' follow by the chain rule with
// x2', x3', x4' from the model; x4' uses the previous output (u is not yet known).
#include <array>

#include "controller/backstepping_settings.hpp"
#include "controller/measurement.hpp"
#include "controller/reference.hpp"
#include "core/theta.hpp"

namespace hil::control {

/// Intermediate quantities, for telemetry and tests.
struct BacksteppingTerms {
  std::array<double, 4> e{};      ///< e1..e4
  std::array<double, 3> alpha{};  ///< virtual controls a1, a2, a3
  double u_unsat_ma = 0.0;        ///< before saturation
};

/// The control law. @rt for update().
class Backstepping {
 public:
  Backstepping(const BacksteppingGains& k, const ValveConstants& valve, double u_limit_ma) noexcept
      : k_(k), valve_(valve), u_limit_ma_(u_limit_ma) {}
  /// @rt Valve current in mA for reference derivatives r, measurement x, estimate theta;
  /// load_force_rate: dF_L/dt estimate; u_prev_ma: the output of the previous period.
  double update(const Derivatives& r, const Measurement& x, const Theta& theta,
                double load_force_rate, double u_prev_ma) noexcept;
  /// @rt New gains from the next update on (a live change).
  void set_gains(const BacksteppingGains& k) noexcept { k_ = k; }
  /// Terms of the last update.
  [[nodiscard]] const BacksteppingTerms& terms() const noexcept { return terms_; }

 private:
  BacksteppingGains k_;
  ValveConstants valve_;
  double u_limit_ma_;
  BacksteppingTerms terms_{};
};

}  // namespace hil::control
