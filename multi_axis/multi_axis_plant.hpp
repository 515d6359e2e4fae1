#pragma once
// The multi-axis rig as the plant process runs it (plant.model = "multi_axis"): the model, its
// state, one period at a time with each valve's current held (RK4 substeps, the quaternion
// kept a unit one), and its outputs by name: per leg position_<leg> (the leg's length less its
// length at home), velocity_<leg>, load_pressure_<leg>, spool_<leg>, force_<leg>; the body's
// pose_x, pose_y, pose_z [m], pose_roll, pose_pitch, pose_yaw [rad]. The signal table routes
// any of them to the wire; each valve_current_<leg> command reaches its leg.
#include <string>
#include <vector>

#include "multi_axis/multi_axis_model.hpp"
#include "plant_sim/plant.hpp"

namespace hil::multi_axis {

inline constexpr const char* kLegOutputs[] = {"position", "velocity", "load_pressure", "spool",
                                              "force"};
inline constexpr const char* kPoseOutputs[] = {"pose_x",    "pose_y",     "pose_z",
                                               "pose_roll", "pose_pitch", "pose_yaw"};
inline constexpr std::size_t kOutputs = 5 * kMaxLegs + 6;

/// Every output's name of a rig, in the order of outputs().
std::vector<std::string> output_names(const MultiAxisSettings& s);
/// An output's unit by its name ("" for no output of a multi-axis plant).
std::string output_unit(const std::string& name);
/// Every valve's command name (valve_current_<leg>), in leg order.
std::vector<std::string> valve_names(const MultiAxisSettings& s);

class MultiAxisPlant final : public plant::Plant {
 public:
  /// @nonrt The rig at rest at start_pose, held there (its valves at the holding currents);
  /// an error names the key when the pose is singular or beyond a leg's stroke.
  static Expected<MultiAxisPlant> create(const MultiAxisSettings& s, const Pose& start_pose,
                                         double period_s, int substeps);

  /// @rt One period; each leg's current from set_commands() (the table's valve_current_<leg>).
  void advance(double valve_current_ma) noexcept override;
  /// @rt The valve currents for the next advance(), in the order set_command_legs() gives
  /// (leg order until then).
  void set_commands(std::span<const double> values) noexcept override;
  /// @nonrt Which leg each value of set_commands() drives (the signal table's command
  /// channels in their order); a leg without one is held at 0 mA.
  void set_command_legs(const std::vector<int>& legs);
  [[nodiscard]] double time_s() const noexcept override {
    return static_cast<double>(steps_) * period_s_;
  }
  /// @rt The first leg's four signals (plant.csv's x1_m .. x4_m).
  [[nodiscard]] const Signals& state() const noexcept override { return first_; }
  [[nodiscard]] double load_force_n() const noexcept override { return 0.0; }
  [[nodiscard]] const Theta& theta_true() const noexcept override { return theta_; }
  void set_load(const plant::LoadProfile& load) noexcept override { (void)load; }
  [[nodiscard]] std::size_t changes_applied() const noexcept override { return 0; }
  [[nodiscard]] bool failed() const noexcept override { return diverged_; }
  [[nodiscard]] const char* failure() const noexcept override {
    return "multi-axis plant diverged (non-finite or beyond physics): run ended; see "
           "plant.substeps";
  }
  /// @rt Every output, in output_names()' order.
  [[nodiscard]] std::span<const double> outputs() const noexcept {
    return {outputs_.data(), count_};
  }
  /// @rt The outputs plant.csv records (set_recorded()).
  [[nodiscard]] std::span<const double> recorded() const noexcept override {
    return {recorded_.data(), recorded_count_};
  }
  /// @nonrt Which outputs recorded() gives, by index into outputs().
  void set_recorded(const std::vector<std::size_t>& indices);
  [[nodiscard]] const MultiAxisModel& model() const noexcept { return model_; }
  [[nodiscard]] const State& full_state() const noexcept { return x_; }
  /// The valve currents that hold the start pose.
  [[nodiscard]] const LegVector& holding_currents() const noexcept { return holding_; }

 private:
  MultiAxisPlant(MultiAxisModel model, const State& x, double period_s, int substeps);
  void publish() noexcept;

  MultiAxisModel model_;
  State x_;
  LegVector u_ = LegVector::Zero(), holding_ = LegVector::Zero();
  double period_s_;
  int substeps_;
  long long steps_ = 0;
  bool diverged_ = false;
  Signals first_ = Signals::Zero();
  Theta theta_{};
  std::array<double, kOutputs> outputs_{};
  std::size_t count_ = 0;
  std::array<std::size_t, kOutputs> recorded_index_{};
  std::array<double, kOutputs> recorded_{};
  std::size_t recorded_count_ = 0;
  std::array<int, kMaxLegs> command_leg_{0, 1, 2, 3, 4, 5};
};

}  // namespace hil::multi_axis
