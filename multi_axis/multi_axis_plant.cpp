#include "multi_axis/multi_axis_plant.hpp"

#include <cmath>

#include "plant_sim/rk4.hpp"

namespace hil::multi_axis {

std::vector<std::string> output_names(const MultiAxisSettings& s) {
  std::vector<std::string> names;
  for (const auto& l : s.legs) {
    for (const char* o : kLegOutputs) names.push_back(std::string(o) + "_" + l.name);
  }
  for (const char* p : kPoseOutputs) names.emplace_back(p);
  return names;
}

std::string output_unit(const std::string& name) {
  static const char* const kUnits[][2] = {{"position_", "m"},
                                          {"velocity_", "m/s"},
                                          {"load_pressure_", "Pa"},
                                          {"spool_", "m"},
                                          {"force_", "N"}};
  for (const auto& [prefix, unit] : kUnits) {
    if (name.rfind(prefix, 0) == 0) return unit;
  }
  if (name == "pose_x" || name == "pose_y" || name == "pose_z") return "m";
  if (name == "pose_roll" || name == "pose_pitch" || name == "pose_yaw") return "rad";
  return "";
}

std::vector<std::string> valve_names(const MultiAxisSettings& s) {
  std::vector<std::string> names;
  for (const auto& l : s.legs) names.push_back("valve_current_" + l.name);
  return names;
}

MultiAxisPlant::MultiAxisPlant(MultiAxisModel model, const State& x, double period_s, int substeps)
    : model_(std::move(model)), x_(x), period_s_(period_s), substeps_(substeps) {
  theta_.fill(NAN);
  count_ = 5 * static_cast<std::size_t>(model_.legs()) + 6;
  publish();
}

Expected<MultiAxisPlant> MultiAxisPlant::create(const MultiAxisSettings& s, const Pose& start,
                                                double period_s, int substeps) {
  auto m = MultiAxisModel::create(s);
  if (!m) return m.error();
  if (!(period_s > 0.0) || substeps < 1) return fail("plant: period and substeps must be > 0");
  State x;
  LegVector hold = LegVector::Zero();
  if (!m->held_at(start, x, &hold)) {
    return fail("plant.start_pose: a singular pose (the legs cannot hold the body there)");
  }
  const LegVector length = m->kinematics().lengths(start);
  for (int i = 0; i < m->legs(); ++i) {
    const auto& leg = s.legs[static_cast<std::size_t>(i)];
    const double stretch = length[i] - m->kinematics().home_lengths()[i];
    if (std::abs(stretch) > 0.5 * leg.limits.stroke_m) {  // its travel, stops modelled or not
      return fail("plant.start_pose: leg '" + leg.name + "' would be " + std::to_string(stretch) +
                  " m from its middle, beyond its stroke of +-" +
                  std::to_string(0.5 * leg.limits.stroke_m) + " m (plant.legs." + leg.name +
                  ".limits.stroke_m)");
    }
  }
  MultiAxisPlant p(std::move(*m), x, period_s, substeps);
  p.holding_ = hold;
  p.u_ = hold;
  return p;
}

void MultiAxisPlant::set_commands(std::span<const double> values) noexcept {
  u_.setZero();
  for (std::size_t i = 0; i < values.size() && i < command_leg_.size(); ++i) {
    const int leg = command_leg_[i];
    if (leg >= 0 && leg < model_.legs()) u_[leg] = values[i];
  }
}

void MultiAxisPlant::set_command_legs(const std::vector<int>& legs) {
  command_leg_.fill(-1);
  for (std::size_t i = 0; i < legs.size() && i < command_leg_.size(); ++i) {
    command_leg_[i] = legs[i];
  }
}

void MultiAxisPlant::advance(double valve_current_ma) noexcept {
  (void)valve_current_ma;  // every leg's current comes by set_commands()
  if (diverged_) return;
  const double h = period_s_ / substeps_;
  State x = x_;
  const auto f = [this](double, const State& s) { return model_.derivative(s, u_); };
  for (int i = 0; i < substeps_; ++i) {
    x = plant::rk4_step(f, 0.0, x, h);
    MultiAxisModel::normalize(x);
  }
  double worst = 0.0;
  for (int i = 0; i < model_.legs(); ++i) {
    worst = std::max(
        worst, std::abs(x[kPressure + i]) /
                   model_.settings().legs[static_cast<std::size_t>(i)].cylinder.supply_pressure_pa);
  }
  if (!x.allFinite() || worst > 100.0) {
    diverged_ = true;  // x_ keeps the last sane state
    return;
  }
  x_ = x;
  ++steps_;
  publish();
}

void MultiAxisPlant::publish() noexcept {
  const LegSignals l = model_.legs(x_);
  const Pose pose = model_.pose(x_);
  std::size_t k = 0;
  for (int i = 0; i < model_.legs(); ++i) {
    outputs_[k++] = l.length_m[i] - model_.kinematics().home_lengths()[i];
    outputs_[k++] = l.rate_m_s[i];
    outputs_[k++] = l.load_pressure_pa[i];
    outputs_[k++] = l.spool_m[i];
    outputs_[k++] = l.force_n[i];
  }
  for (int p = 0; p < 6; ++p) outputs_[k++] = pose[p];
  first_ = Signals(outputs_[0], outputs_[1], outputs_[2], outputs_[3]);
  for (std::size_t r = 0; r < recorded_count_; ++r) recorded_[r] = outputs_[recorded_index_[r]];
}

void MultiAxisPlant::set_recorded(const std::vector<std::size_t>& indices) {
  recorded_count_ = 0;
  for (const std::size_t i : indices) {
    if (i < count_ && recorded_count_ < recorded_index_.size()) {
      recorded_index_[recorded_count_++] = i;
    }
  }
  publish();
}

}  // namespace hil::multi_axis
