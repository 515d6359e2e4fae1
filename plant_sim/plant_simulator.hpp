#pragma once
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "core/expected.hpp"
#include "plant_sim/cylinder_model.hpp"
#include "plant_sim/load_profile.hpp"
#include "plant_sim/plant.hpp"
#include "plant_sim/plant_settings.hpp"

namespace hil::plant {

/// Validity of the paper's model along a run: how often |p_L| exceeded p_s, the peak stroke.
struct ValidityReport {
  std::size_t samples = 0;                 ///< samples observed
  std::size_t overpressure_samples = 0;    ///< samples with |p_L| > p_s
  double overpressure_time_s = 0.0;        ///< time spent with |p_L| > p_s
  double first_overpressure_s = -1.0;      ///< first time |p_L| > p_s, -1 if never
  double peak_abs_position_m = 0.0;        ///< max |x1|
  double peak_abs_load_pressure_pa = 0.0;  ///< max |p_L|
};

/// The plant as the simulator process runs it: the model, its state, the load profile and the
/// schedule of parameter changes; one `step()` integrates one sample period with RK4 substeps,
/// holding the valve current constant over the period (the DAC's zero-order hold).
class PlantSimulator final : public Plant {
 public:
  static constexpr std::size_t kMaxChanges = kMaxParameterChanges;

  /// @nonrt Builds every scheduled model up front so that step() never allocates.
  static Expected<PlantSimulator> create(const CylinderSettings& params,
                                         const LimitSettings& limits, const LoadProfile& load,
                                         const std::vector<ParameterChange>& changes,
                                         double period_s, int substeps);

  /// @rt Integrates one period with valve current u held; returns the new state.
  const CylinderModel::State& step(double valve_current_ma) noexcept;

  /// @rt Plant: one period.
  void advance(double valve_current_ma) noexcept override { step(valve_current_ma); }
  /// @rt Current state.
  [[nodiscard]] const CylinderModel::State& state() const noexcept override { return x_; }
  /// @nonrt Overrides the state (tests, initial conditions).
  void set_state(const CylinderModel::State& x) noexcept { x_ = x; }
  /// @rt Simulated time, s.
  [[nodiscard]] double time_s() const noexcept override {
    return static_cast<double>(steps_) * period_s_;
  }
  /// @rt A live change of the load profile, from the next step on.
  void set_load(const LoadProfile& load) noexcept override { load_ = load; }
  /// @rt Load force at the current time, N.
  [[nodiscard]] double load_force_n() const noexcept override { return load_.force_n(time_s()); }
  /// @rt True theta of the model in force now (follows scheduled changes).
  [[nodiscard]] const Theta& theta_true() const noexcept override { return model().theta(); }
  /// @rt Number of scheduled changes applied so far.
  [[nodiscard]] std::size_t changes_applied() const noexcept override { return active_; }
  /// @rt Model in force now.
  [[nodiscard]] const CylinderModel& model() const noexcept { return models_[active_]; }
  /// @rt Validity monitor so far.
  [[nodiscard]] const ValidityReport& validity() const noexcept { return validity_; }
  /// @rt The state became non-finite or left physics (|p_L| beyond kDivergedPressureFactor
  /// times the supply pressure): the integration diverged; the state is then held at the last
  /// sane one and step() does nothing more.
  [[nodiscard]] bool diverged() const noexcept { return diverged_; }
  [[nodiscard]] bool failed() const noexcept override { return diverged_; }
  [[nodiscard]] const char* failure() const noexcept override {
    return "plant state diverged (non-finite or beyond physics): run ended; RK4 outside its "
           "stability region? see plant.substeps";
  }
  static constexpr double kDivergedPressureFactor = 100.0;

  /// @nonrt The fewest RK4 substeps per period_s that keep every mode of model, linearised at
  /// its equilibrium under load_force_n with the valve centred, inside RK4's stability region
  /// (|1 + z + z^2/2 + z^3/6 + z^4/24| <= 1, z = h lambda); 0 if even 1000 do not.
  static int stable_substeps(const CylinderModel& model, double load_force_n, double period_s);

 private:
  PlantSimulator(std::vector<CylinderModel> models, std::vector<double> change_times,
                 const LoadProfile& load, double period_s, int substeps);
  void observe() noexcept;

  std::vector<CylinderModel> models_;  // models_[i] applies after change_times_[i-1]
  std::vector<double> change_times_;
  std::size_t active_ = 0;
  LoadProfile load_;
  double period_s_;
  int substeps_;
  long long steps_ = 0;
  CylinderModel::State x_;
  ValidityReport validity_;
  bool diverged_ = false;
};

}  // namespace hil::plant
