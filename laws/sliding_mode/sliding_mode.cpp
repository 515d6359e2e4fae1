// Sliding-mode control of the valve-controlled cylinder (README.md beside this file): the
// sliding variable s = (d/dt + lambda)^3 e on the position error e = x1 - x_d, its
// derivatives taken from the model of Eq. 11 (theta, never a differentiated measurement),
// and a reaching law s' = -k s - eta sat(s / phi) with a boundary layer against chattering.
#include <algorithm>
#include <array>
#include <cmath>

#include "controller/law.hpp"
#include "controller/state_predictor.hpp"

namespace {

using hil::control::LawContext;
using hil::control::LawInput;
using hil::control::LawKey;
using hil::control::LawStart;

enum Key : int { kLambda, kK, kEta, kPhi, kKeyCount };
constexpr std::array<LawKey, kKeyCount> kKeys = {{
    {"lambda_per_s", 150.0, 1.0, 1000.0, true, false,
     "the sliding surface's triple pole, 1/s: (d/dt + lambda)^3 e = 0 on the surface"},
    {"k_per_s", 400.0, 0.0, 1e4, true, false, "linear reaching gain, 1/s"},
    {"eta_m_per_s4", 200.0, 0.0, 1e6, true, false, "switching gain, m/s^4"},
    {"phi_m_per_s3", 2.0, 1e-6, 1e6, true, false,
     "boundary layer of s, m/s^3 (sat(s/phi) instead of sign(s))"},
}};
constexpr std::array<const char*, 3> kSignals = {"s", "u_eq_ma", "u_sw_ma"};

class SlidingMode final : public hil::control::Law {
 public:
  explicit SlidingMode(const LawContext& c) : valve_(c.valve) { take(c.values); }
  void reset(const LawStart&) noexcept override {}
  void retune(std::span<const double> v) noexcept override { take(v); }
  [[nodiscard]] std::span<const double> signals() const noexcept override { return signals_; }

  double step(const LawInput& in) noexcept override {
    using namespace hil;
    const Theta& th = *in.theta;
    const control::Measurement& x = in.predicted;  // at the instant the command acts
    const control::Derivatives& r = in.reference_ahead;
    const double g = valve_.orifice_root(x.load_pressure_pa, x.spool_position_m);
    // The model's derivatives of the state (Eq. 11), with dg/dt and the load force's second
    // derivative neglected.
    const double x2 = x.velocity_m_per_s;
    const double a2 = -th[kT21] * x.position_m - th[kT22] * x2 - th[kT23] * x.load_force_n +
                      th[kT24] * x.load_pressure_pa;  // x2'
    const double a3 =
        -th[kT31] * x2 - th[kT32] * x.load_pressure_pa + th[kT33] * g * x.spool_position_m;  // x3'
    const double j2 = -th[kT21] * x2 - th[kT22] * a2 - th[kT23] * in.load_force_rate_n_per_s +
                      th[kT24] * a3;  // x2''
    const double e0 = x.position_m - r[0], e1 = x2 - r[1], e2 = a2 - r[2], e3 = j2 - r[3];
    const double l = lambda_;
    const double s = e3 + 3 * l * e2 + 3 * l * l * e1 + l * l * l * e0;
    // x2''' = phi + b u.
    const double phi =
        -th[kT21] * a2 - th[kT22] * j2 +
        th[kT24] * (-th[kT31] * a2 - th[kT32] * a3 - th[kT33] * g * th[kT41] * x.spool_position_m);
    const double b = th[kT24] * th[kT33] * g * th[kT42];
    const double surface_rate = 3 * l * e3 + 3 * l * l * e2 + l * l * l * e1;
    const double u_eq = (r[4] - phi - surface_rate - k_ * s) / b;
    const double u_sw = -eta_ * std::clamp(s / phi_, -1.0, 1.0) / b;
    signals_ = {s, u_eq, u_sw};
    return u_eq + u_sw;
  }

 private:
  void take(std::span<const double> v) noexcept {
    lambda_ = v[kLambda];
    k_ = v[kK];
    eta_ = v[kEta];
    phi_ = v[kPhi];
  }
  hil::control::ValveConstants valve_;
  double lambda_ = 0.0, k_ = 0.0, eta_ = 0.0, phi_ = 1.0;
  std::array<double, kSignals.size()> signals_{};
};

}  // namespace

HIL_EXPORT_LAW(SlidingMode, "sliding_mode",
               "sliding-mode control on (d/dt + lambda)^3 e with a boundary layer (Slotine & Li)",
               kKeys, kSignals, (hil::control::LawNeeds{.live_theta = false, .prediction = true}))
