#pragma once
// plant.model = "fmu": a co-simulation FMU as the plant. FmuMapping is the configuration
// checked against the FMU's model description (the loader calls it, so that a wrong name or
// type stops both processes before they start); FmuPlant steps the FMU once per plant period
// (fmi2DoStep) and reads the mapped outputs. A failed step (fmi2Discard, fmi2Error, fmi2Fatal)
// leaves the plant failed: the loop ends the run in the safe state with the FMU's messages.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/expected.hpp"
#include "fmi/fmu.hpp"
#include "plant_fmu/fmu_plant_settings.hpp"
#include "plant_sim/cylinder_settings.hpp"
#include "plant_sim/plant.hpp"
#include "plant_sim/plant_settings.hpp"

namespace hil::plant {

/// What the rig's own plant settings are, for rig_parameters and the schedule.
struct RigPlantSide {
  CylinderSettings params{};
  LimitSettings limits{};
  LoadProfile load{};
  std::vector<ParameterChange> changes;
  int substeps = 1;
  std::optional<double> initial_position_m;
  double period_s = 1e-3;
};

/// The configuration resolved against a model description: value references only.
struct FmuMapping {
  static constexpr unsigned kNone = ~0u;
  unsigned valve_current = kNone;
  unsigned load_force = kNone;
  std::array<unsigned, 5> outputs{kNone, kNone, kNone, kNone, kNone};
  /// The start values, in order (rig parameters first, then plant.fmu.parameters).
  std::vector<std::pair<const fmi::Variable*, fmi::StartValue>> starts;
  std::vector<std::string> record_names;
  std::vector<unsigned> record;
  std::optional<std::array<unsigned, kThetaCount>> theta;  ///< theta21.. if the FMU has them
  std::vector<unsigned> change_targets;                    ///< per scheduled change
  std::array<unsigned, 5> load_parameters{kNone, kNone, kNone, kNone, kNone};  ///< load_*
  std::vector<unsigned> command_inputs;  ///< FmuPlantSettings::command_inputs
};

/// @nonrt Checks every name of the settings against md; an error names the key and variable.
Expected<FmuMapping> map_fmu(const fmi::ModelDescription& md, const FmuPlantSettings& s,
                             const RigPlantSide& rig);

/// The [load] keys as an FMU's parameter names (rig_parameters), in LoadProfile's order.
inline constexpr std::array<const char*, 5> kLoadParameterNames = {
    "load_base_n", "load_amplitude_n", "load_frequency_hz", "load_step_n", "load_step_time_s"};

class FmuPlant final : public Plant {
 public:
  /// @nonrt Opens, instantiates and initialises the FMU with its start values and inputs.
  static Expected<std::unique_ptr<FmuPlant>> create(const FmuPlantSettings& s,
                                                    const RigPlantSide& rig);

  void advance(double valve_current_ma) noexcept override;
  void set_commands(std::span<const double> values) noexcept override;
  [[nodiscard]] double time_s() const noexcept override {
    return static_cast<double>(steps_) * period_s_;
  }
  [[nodiscard]] const Signals& state() const noexcept override { return signals_; }
  [[nodiscard]] double load_force_n() const noexcept override;
  [[nodiscard]] const Theta& theta_true() const noexcept override { return theta_; }
  void set_load(const LoadProfile& load) noexcept override;
  [[nodiscard]] std::size_t changes_applied() const noexcept override { return changes_done_; }
  [[nodiscard]] bool failed() const noexcept override { return failed_; }
  [[nodiscard]] const char* failure() const noexcept override { return failure_; }
  bool take_message(PlantMessage& out) noexcept override;
  [[nodiscard]] std::span<const double> recorded() const noexcept override {
    return {recorded_.data(), map_.record.size()};
  }
  [[nodiscard]] const std::vector<std::string>& recorded_names() const noexcept {
    return map_.record_names;
  }

  /// doStep timing, for the summary: every step counted, one in stride timed.
  struct StepTiming {
    std::uint64_t steps = 0;
    std::uint64_t timed = 0;
    double sum_us = 0.0;  ///< of the timed steps
    double max_us = 0.0;
    std::uint64_t over_period = 0;  ///< timed steps longer than the plant period
  };
  /// @nonrt Time one doStep in stride (1: every one, as real time does; lock-step: 16).
  void set_timing_stride(std::uint64_t stride) noexcept {
    timing_stride_ = stride > 0 ? stride : 1;
  }
  [[nodiscard]] const StepTiming& step_timing() const noexcept { return timing_; }
  [[nodiscard]] const fmi::ModelDescription& description() const noexcept {
    return fmu_->fmu().description();
  }
  [[nodiscard]] const std::string& path() const noexcept { return fmu_->fmu().path(); }
  [[nodiscard]] std::uint64_t warnings() const noexcept { return warnings_; }
  /// @nonrt The FMU's DefaultExperiment stepSize is larger than the plant period: a model with
  /// a fixed internal step moves its outputs only that often. "" when it is not (or undeclared).
  [[nodiscard]] const char* step_size_warning() const noexcept { return step_size_warning_; }

 private:
  FmuPlant() = default;
  void read_outputs() noexcept;
  void fail_with(const char* call, fmi2Status st) noexcept;
  void apply_changes(double t) noexcept;

  std::unique_ptr<fmi::FmuInstance> fmu_;
  FmuMapping map_;
  double period_s_ = 1e-3;
  long long steps_ = 0;
  LoadProfile load_;
  bool rig_load_ = false;  ///< the load profile goes in by parameters (rig_parameters)
  bool load_pending_ = false;
  bool pending_theta_ = false;            // a change applied: theta is read after the step
  std::vector<ParameterChange> changes_;  // sorted by time
  std::size_t changes_done_ = 0;
  // The valve current, the load force if the rig drives it, the other commands; their values.
  std::array<unsigned, 2 + kMaxFmuCommands> input_vrs_{};
  std::array<double, 2 + kMaxFmuCommands> input_values_{};
  std::size_t input_count_ = 1;
  std::size_t command_at_ = 1;  // input_vrs_'s index of the first other command
  std::array<unsigned, 5> output_vrs_{};
  std::size_t output_count_ = 0;
  std::array<int, 5> output_slot_{};  // per channel: index into outputs_, -1 none
  std::array<double, 5> outputs_{};
  Signals signals_ = Signals::Zero();
  std::array<double, kMaxFmuRecorded> recorded_{};
  Theta theta_{};
  bool failed_ = false;
  char failure_[96] = {};
  char step_size_warning_[200] = {};
  bool step_size_warning_pending_ = false;  // an event at the first message drain
  std::uint64_t warnings_ = 0;
  StepTiming timing_;
  std::uint64_t timing_stride_ = 1;
};

}  // namespace hil::plant
