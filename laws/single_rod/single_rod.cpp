// Backstepping for the valve-controlled single-rod cylinder (README.md beside this file), on
// both chamber pressures. Built twice (CMakeLists.txt):
// - single_rod_backstepping reads position, velocity, p_a, p_b, spool_position and load_force;
// - single_rod_observer reads position, p_a and p_b only: an extended-state observer gives the
//   velocity and the load (a lumped disturbance), the valve's model the spool.
// Four steps on position, velocity, hydraulic force and spool; the last step's derivative of
// the spool demand is taken along the model's flow, never from a differentiated measurement.
#include <algorithm>
#include <array>
#include <cmath>

#include "controller/law.hpp"
#include "single_rod_model.hpp"

namespace {

using hil::control::LawContext;
using hil::control::LawInput;
using hil::control::LawKey;
using hil::control::LawStart;
using hil::control::SignalClaim;
using single_rod::Cylinder;
using single_rod::State;
using namespace single_rod;

enum Key : int {
  kK1,
  kK2,
  kK3,
  kK4,
  kObserver,
  kModel,  // the model's keys follow, in Cylinder::of's order
  kKeyCount = kModel + 18
};
constexpr std::array<LawKey, kKeyCount> kKeys = {{
    {"k1", 100.0, 1e-3, 1e4, true, false, "step 1 (position) gain, 1/s"},
    {"k2", 100.0, 1e-3, 1e4, true, false, "step 2 (velocity) gain, 1/s"},
    {"k3", 200.0, 1e-3, 1e4, true, false, "step 3 (hydraulic force) gain, 1/s"},
    {"k4", 200.0, 1e-3, 1e4, true, false, "step 4 (spool) gain, 1/s"},
    {"observer_bandwidth_per_s", 300.0, 1.0, 2000.0, false, false,
     "single_rod_observer: the observer's triple pole, 1/s (unused with full sensors)"},
    // The model: examples/single_rod_cylinder's parameters, its defaults.
    {"piston_diameter_m", 0.032, 1e-3, 1.0, false, false, "D"},
    {"rod_diameter_m", 0.020, 0.0, 1.0, false, false, "d (below D)"},
    {"load_mass_kg", 100.0, 1e-3, 1e6, false, false, "m"},
    {"spring_stiffness_n_per_m", 1e5, 0.0, 1e10, false, false, "k_c"},
    {"damping_n_s_per_m", 10.0, 0.0, 1e8, false, false, "b_c"},
    {"bulk_modulus_pa", 1.7e9, 1e6, 1e11, false, false, "beta_e"},
    {"discharge_coefficient", 0.62, 1e-3, 1.0, false, false, "C_d"},
    {"spool_diameter_m", 0.01, 1e-4, 1.0, false, false, "d_v"},
    {"supply_pressure_pa", 2.1e7, 1e5, 1e9, false, false, "p_s"},
    {"tank_pressure_pa", 0.0, 0.0, 1e7, false, false, "p_t"},
    {"oil_density_kg_per_m3", 890.0, 100.0, 2000.0, false, false, "rho"},
    {"valve_time_constant_s", 0.05, 1e-5, 10.0, false, false, "tau_v"},
    {"valve_gain_m_per_ma", 0.015e-3, 1e-9, 1.0, false, false, "k_v"},
    {"leakage_m3_per_s_pa", 2.74e-12, 0.0, 1e-6, false, false, "internal leakage A <-> B"},
    {"stroke_m", 0.4, 1e-3, 10.0, false, false, "full stroke, centred on x = 0"},
    {"dead_volume_a_m3", 1e-5, 1e-9, 1.0, false, false, "chamber A at x = -stroke/2"},
    {"dead_volume_b_m3", 1e-5, 1e-9, 1.0, false, false, "chamber B at x = +stroke/2"},
    {"transition_pressure_pa", 1e5, 1.0, 1e7, false, false, "orifice laminar below this drop"},
}};

#ifdef SINGLE_ROD_OBSERVER
constexpr bool kObserved = true;
constexpr SignalClaim kReads[] = {{"position", "m"}, {"p_a", "Pa"}, {"p_b", "Pa"}};
constexpr std::array<const char*, 6> kSignals = {"z1_m",   "spool_demand_m", "velocity_m_s",
                                                 "load_n", "spool_m",        "force_error_n"};
#else
constexpr bool kObserved = false;
constexpr SignalClaim kReads[] = {{"position", "m"}, {"velocity", "m/s"},     {"p_a", "Pa"},
                                  {"p_b", "Pa"},     {"spool_position", "m"}, {"load_force", "N"}};
constexpr std::array<const char*, 3> kSignals = {"z1_m", "spool_demand_m", "force_error_n"};
#endif
constexpr SignalClaim kWrites[] = {{"valve_current", "mA"}};

struct Gains {
  double k1, k2, k3, k4;
};

// The reference x_d and its first four derivatives h later (Taylor, for the flow derivative).
std::array<double, 5> ahead(const hil::control::Derivatives& r, double h) {
  std::array<double, 5> out{};
  for (int i = 0; i < 5; ++i) {
    double term = 1.0, sum = 0.0;
    for (int j = i; j < 5; ++j) {
      sum += term * r[j];
      term *= h / (j - i + 1);
    }
    out[i] = sum;
  }
  return out;
}

// Steps 1-3: the spool position that gives the hydraulic force rate the first three error
// coordinates ask for, at state s (its spool unused), load f (rate f_rate).
double spool_demand(const Cylinder& c, const Gains& g, const State& s,
                    const std::array<double, 5>& r, double f, double f_rate,
                    double* force_error = nullptr) {
  const double a = c.acceleration(s, f);
  const double z1 = s[kX] - r[0], z1_rate = s[kV] - r[1];
  const double alpha1 = r[1] - g.k1 * z1;  // the velocity asked
  const double alpha1_rate = r[2] - g.k1 * z1_rate;
  const double alpha1_acc = r[3] - g.k1 * (a - r[2]);
  const double z2 = s[kV] - alpha1, z2_rate = a - alpha1_rate;
  const double acc = alpha1_rate - z1 - g.k2 * z2;  // the acceleration asked
  const double acc_rate = alpha1_acc - z1_rate - g.k2 * z2_rate;
  const double force = c.mass * acc + c.spring * s[kX] + c.damping * s[kV] + f;
  const double force_rate = c.mass * acc_rate + c.spring * s[kV] + c.damping * a + f_rate;
  const double z3 = (c.force(s[kPa], s[kPb]) - force) / c.mass;  // an acceleration
  if (force_error != nullptr) *force_error = z3 * c.mass;
  const double rate = force_rate - c.mass * (g.k3 * z3 + z2);  // the force rate asked
  const double need = rate + c.force_drift(s);
  return need / std::max(c.force_gain(s, need >= 0.0), 1e-3);
}

class SingleRod final : public hil::control::Law {
 public:
  explicit SingleRod(const LawContext& c)
      : dt_(c.dt_s),
        limit_(c.write_range.empty() ? c.u_limit_ma : c.write_range[0].max),
        low_(c.write_range.empty() ? -c.u_limit_ma : c.write_range[0].min) {
    take(c.values);
    model_ = Cylinder::of(c.values.subspan(kModel));
    const double w = c.values[kObserver];
    l_ = {3.0 * w, 3.0 * w * w, w * w * w};
  }
  static const char* refuse(const LawContext& c) noexcept {
    if (!(c.values[kModel + 1] < c.values[kModel]))
      return "rod_diameter_m must be below piston_diameter_m";
    return nullptr;
  }
  void reset(const LawStart& from) noexcept override {
    started_ = false;
    u_prev2_ = from.u_ma;
  }
  void retune(std::span<const double> v) noexcept override { take(v); }
  [[nodiscard]] std::span<const double> signals() const noexcept override { return signals_; }

  double step(const LawInput& in) noexcept override {
    // The command that acted over the last period: with the plant applying each command from
    // its next sample (ahead_s > 0), the one before the last.
    const double acted = in.ahead_s > 0.0 ? u_prev2_ : in.u_prev_ma;
    u_prev2_ = in.u_prev_ma;
    State s{};
    double f = 0.0, f_rate = 0.0;
    if constexpr (kObserved) {
      observe(in.read[0], in.read[1], in.read[2], acted);
      s = {in.read[0], v_hat_, in.read[1], in.read[2], xv_hat_};  // x measured
      f = model_.mass * w_hat_;  // the load and what the model misses, as one force
    } else {
      s = {in.read[0], in.read[1], in.read[2], in.read[3], in.read[4]};
      f = in.read[5];
      f_rate = in.load_force_rate_n_per_s;
    }
    // At the instant the command acts, the command in force held until then.
    if (in.ahead_s > 0.0) {
      s = model_.advance(s, in.u_prev_ma, f, in.ahead_s);
      f += f_rate * in.ahead_s;
    }
    const auto r = ahead(in.reference_ahead, 0.0);
    double force_error = 0.0;
    const double xv_d = spool_demand(model_, g_, s, r, f, f_rate, &force_error);
    // Its rate along the model's flow: the state a short h on (the spool does not enter).
    constexpr double h = 1e-5;
    const State d = model_.derivative(s, in.u_prev_ma, f);
    State s_h = s;
    for (int i = 0; i < 4; ++i) s_h[i] += h * d[i];
    const double xv_d_rate =
        (spool_demand(model_, g_, s_h, ahead(in.reference_ahead, h), f + h * f_rate, f_rate) -
         xv_d) /
        h;
    // Step 4: the spool's lag inverted, x_v' = x_v_d' - k4 (x_v - x_v_d).
    const double u =
        (s[kXv] + model_.tau * (xv_d_rate - g_.k4 * (s[kXv] - xv_d))) / model_.valve_gain;
    signals_[0] = s[kX] - r[0];
    signals_[1] = xv_d;
    if constexpr (kObserved) {
      signals_[2] = v_hat_;
      signals_[3] = f;
      signals_[4] = xv_hat_;
      signals_[5] = force_error;
    } else {
      signals_[2] = force_error;
    }
    return std::clamp(u, low_, limit_);
  }

 private:
  void take(std::span<const double> v) noexcept { g_ = {v[kK1], v[kK2], v[kK3], v[kK4]}; }

  // The observer: x, v and the disturbance acceleration w from the measured position, with the
  // measured hydraulic force as its input (s^3 + l1 s^2 + l2 s + l3 = (s + w0)^3), integrated
  // over the period with both measurements interpolated between their samples; the spool from
  // the valve's first-order model under the command that acted.
  void observe(double x, double pa, double pb, double u_ma) noexcept {
    const double force = model_.force(pa, pb);
    if (!started_) {
      x_hat_ = x_prev_ = x;
      v_hat_ = 0.0;
      w_hat_ = (force - model_.spring * x) / model_.mass;  // at rest
      force_prev_ = force;
      xv_hat_ = model_.valve_gain * u_ma;
      started_ = true;
      return;
    }
    constexpr int kSub = 8;
    const double d = dt_ / kSub;
    for (int i = 0; i < kSub; ++i) {
      const double f = (i + 0.5) / kSub;
      const double e = x_prev_ + f * (x - x_prev_) - x_hat_;
      const double acc = (force_prev_ + f * (force - force_prev_) - model_.spring * x_hat_ -
                          model_.damping * v_hat_) /
                             model_.mass -
                         w_hat_;
      x_hat_ += d * (v_hat_ + l_[0] * e);
      v_hat_ += d * (acc + l_[1] * e);
      w_hat_ -= d * l_[2] * e;
    }
    x_prev_ = x;
    force_prev_ = force;
    const double target = model_.valve_gain * u_ma;
    xv_hat_ = target + (xv_hat_ - target) * std::exp(-dt_ / model_.tau);
  }

  double dt_, limit_, low_;
  Cylinder model_{};
  Gains g_{};
  std::array<double, 3> l_{};
  std::array<double, kSignals.size()> signals_{};
  bool started_ = false;
  double x_hat_ = 0.0, v_hat_ = 0.0, w_hat_ = 0.0, xv_hat_ = 0.0, u_prev2_ = 0.0;
  double x_prev_ = 0.0, force_prev_ = 0.0;  // the last sample, for the interpolation
};

constexpr hil::control::LawNeeds kNeeds{
    .live_theta = false, .prediction = false, .reads = kReads, .writes = kWrites, .model = false};

}  // namespace

#ifdef SINGLE_ROD_OBSERVER
HIL_EXPORT_LAW(SingleRod, "single_rod_observer",
               "single-rod backstepping on position and both pressures, an observer for the rest",
               kKeys, kSignals, kNeeds)
#else
HIL_EXPORT_LAW(SingleRod, "single_rod_backstepping",
               "backstepping for the single-rod cylinder on both chamber pressures", kKeys,
               kSignals, kNeeds)
#endif
