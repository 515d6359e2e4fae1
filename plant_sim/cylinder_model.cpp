#include "plant_sim/cylinder_model.hpp"

#include <cmath>

namespace hil::plant {

CylinderModel::CylinderModel(const CylinderSettings& params, const LimitSettings& limits)
    : params_(params),
      limits_(limits),
      theta_(params.theta()),
      supply_pressure_pa_(params.supply_pressure_pa),
      tanh_gain_(params.tanh_gain_per_m) {}

Expected<CylinderModel> CylinderModel::create(const CylinderSettings& params,
                                              const LimitSettings& limits) {
  if (auto ok = params.validate(); !ok) return ok.error();
  if (limits.end_stops && !(limits.stroke_m > 0.0 && limits.stop_stiffness_n_per_m > 0.0 &&
                            limits.stop_damping_n_s_per_m >= 0.0)) {
    return fail("plant.limits: stroke_m and stop_stiffness_n_per_m must be > 0");
  }
  if (limits.pressure_limit && !(limits.sign_gain_per_m > 0.0)) {
    return fail("plant.limits.sign_gain_per_m must be > 0");
  }
  return CylinderModel(params, limits);
}

CylinderModel::State CylinderModel::derivative(const State& x, double valve_current_ma,
                                               double load_force_n) const noexcept {
  const Theta& th = theta_;
  const double sign_gain = limits_.pressure_limit ? limits_.sign_gain_per_m : tanh_gain_;
  const double dp = supply_pressure_pa_ - std::tanh(sign_gain * x[3]) * x[2];
  const double root =
      limits_.pressure_limit ? std::copysign(std::sqrt(std::abs(dp)), dp) : std::sqrt(std::abs(dp));
  double stop_accel = 0.0;
  if (limits_.end_stops) {
    const double half = 0.5 * limits_.stroke_m;
    const double pen = x[0] > half ? x[0] - half : (x[0] < -half ? x[0] + half : 0.0);
    if (pen != 0.0) {
      // Contact force only pushes back: damping may not pull the rod into the stop.
      double f = -limits_.stop_stiffness_n_per_m * pen - limits_.stop_damping_n_s_per_m * x[1];
      if (f * pen > 0.0) f = 0.0;
      stop_accel = f / params_.load_mass_kg;
    }
  }
  State dx;
  dx[0] = x[1];
  dx[1] =
      -th[kT21] * x[0] - th[kT22] * x[1] - th[kT23] * load_force_n + th[kT24] * x[2] + stop_accel;
  dx[2] = -th[kT31] * x[1] - th[kT32] * x[2] + th[kT33] * root * x[3];
  dx[3] = -th[kT41] * x[3] + th[kT42] * valve_current_ma;
  return dx;
}

CylinderModel::State CylinderModel::equilibrium(double load_force_n) const noexcept {
  return State(-load_force_n / params_.spring_stiffness_n_per_m, 0.0, 0.0, 0.0);
}

CylinderModel::State CylinderModel::held_equilibrium(double x1, double load_force_n,
                                                     double* holding_current_ma) const noexcept {
  const Theta& th = theta_;
  const double x3 = (th[kT21] * x1 + th[kT23] * load_force_n) / th[kT24];
  double x4 = 0.0;
  for (int i = 0; i < 50; ++i) {  // the root depends only weakly on x4: a contraction
    x4 = th[kT32] * x3 /
         (th[kT33] * std::sqrt(std::abs(supply_pressure_pa_ - std::tanh(tanh_gain_ * x4) * x3)));
  }
  if (holding_current_ma != nullptr) *holding_current_ma = th[kT41] * x4 / th[kT42];
  return State(x1, 0.0, x3, x4);
}

}  // namespace hil::plant
