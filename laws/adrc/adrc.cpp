// Linear active disturbance rejection control (README.md beside this file): below the
// hydraulic resonance the cylinder is, from the valve current to the position, y'' = f + b0 u
// (the spool sets the velocity, the valve's lag adds the second integrator), with everything
// else (the lag's pole, the load, the spring, the model's error) in the "total disturbance" f,
// which an extended state observer estimates from the measured position alone. The control
// cancels f and places the closed loop's poles at -omega_c; bandwidth tuning (Gao 2003)
// places the observer's at -omega_o.
#include <algorithm>
#include <array>
#include <cmath>

#include "controller/law.hpp"

namespace {

using hil::control::LawContext;
using hil::control::LawInput;
using hil::control::LawKey;
using hil::control::LawStart;

enum Key : int { kOmegaC, kOmegaO, kB0, kKeyCount };
constexpr std::array<LawKey, kKeyCount> kKeys = {{
    {"omega_c_rad_per_s", 40.0, 0.1, 1000.0, true, false, "controller bandwidth, rad/s"},
    {"omega_o_rad_per_s", 200.0, 0.1, 5000.0, true, false, "observer bandwidth, rad/s"},
    {"b0_m_per_s2_ma", 0.0, 0.0, 1e9, false, false,
     "the gain from the current to y'', (m/s^2)/mA; 0: from controller.theta_initial"},
}};
constexpr std::array<const char*, 2> kSignals = {"f_hat_m_per_s2", "y_hat_err_m"};
constexpr int kSubsteps = 10;  // the observer's Euler steps per period (omega_o dt small)

class Adrc final : public hil::control::Law {
 public:
  explicit Adrc(const LawContext& c) : dt_s_(c.dt_s), u_limit_ma_(c.u_limit_ma) {
    using namespace hil;
    b0_ = c.values[kB0];
    if (b0_ == 0.0) {
      // The velocity per spool position at rest (theta33 sqrt(p_s) / theta31, from x3' = 0
      // with no load) times the spool's rate per mA (theta42).
      const Theta& th = c.theta_initial;
      b0_ = th[kT33] * std::sqrt(c.valve.supply_pressure_pa) / th[kT31] * th[kT42];
    }
    take(c.values);
  }
  void reset(const LawStart& from) noexcept override {
    started_ = false;
    u_ma_ = from.u_ma;
  }
  void retune(std::span<const double> v) noexcept override { take(v); }
  [[nodiscard]] std::span<const double> signals() const noexcept override { return signals_; }

  double step(const LawInput& in) noexcept override {
    const double y = in.m.position_m;
    if (!started_) {
      z_ = {y, in.m.velocity_m_per_s, 0.0};
      started_ = true;
    }
    // The observer, driven by the command that acted over the last period.
    const double h = dt_s_ / kSubsteps;
    for (int i = 0; i < kSubsteps; ++i) {
      const double e = y - z_[0];
      z_[0] += h * (z_[1] + beta_[0] * e);
      z_[1] += h * (z_[2] + b0_ * u_ma_ + beta_[1] * e);
      z_[2] += h * (beta_[2] * e);
    }
    const auto& r = in.reference;
    const double wc = omega_c_;
    const double u0 = wc * wc * (r[0] - z_[0]) + 2 * wc * (r[1] - z_[1]) + r[2];
    const double u = (u0 - z_[2]) / b0_;
    signals_ = {z_[2], y - z_[0]};
    // The observer must see the command the plant gets: the rig saturates it.
    u_ma_ = std::clamp(u, -u_limit_ma_, u_limit_ma_);
    return u;
  }

 private:
  void take(std::span<const double> v) noexcept {
    omega_c_ = v[kOmegaC];
    const double wo = v[kOmegaO];
    beta_ = {3 * wo, 3 * wo * wo, wo * wo * wo};
  }
  double dt_s_;
  double u_limit_ma_;
  double b0_ = 1.0;
  double omega_c_ = 1.0;
  std::array<double, 3> beta_{};
  std::array<double, 3> z_{};  // y, y', f
  double u_ma_ = 0.0;
  bool started_ = false;
  std::array<double, kSignals.size()> signals_{};
};

}  // namespace

HIL_EXPORT_LAW(Adrc, "adrc",
               "linear ADRC: an extended state observer of y'' = f + b0 u, bandwidth-tuned (Gao)",
               kKeys, kSignals, hil::control::LawNeeds{})
