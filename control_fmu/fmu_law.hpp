#pragma once
// controller.law = "fmu": a co-simulation FMU as the control law, so that a controller exported
// from Simulink, Modelica or any FMI tool runs on the rig. Each period the rig sets the FMU's
// mapped inputs (the guarded measurement, the reference and its derivatives, the time), calls
// fmi2DoStep(t, dt) and reads the valve current from its output: the FMU's output after the
// step from t is the command for the period that starts at t (a sampled controller's
// convention). A failed step leaves the law failed: the rig's safe state (0 mA) for the rest
// of the run.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "controller/law.hpp"
#include "core/expected.hpp"
#include "fmi/fmu.hpp"

namespace hil::control {

/// What the rig gives the FMU besides the signal table's sensors, by [controller.fmu.inputs]
/// key; any other key there is a sensor signal of the table, by name.
inline constexpr std::array<const char*, 4> kFmuLawRigInputs = {"reference", "reference_velocity",
                                                                "reference_acceleration", "time"};

struct FmuLawMapping;

struct FmuLawSettings {
  std::string path;  ///< resolved against the file that names it
  std::string guid;  ///< if set, the model description's GUID must be this
  std::string valve_current = "valve_current_ma";  ///< the FMU output that is u, mA ("" none)
  /// [controller.fmu.inputs]: a sensor signal's name or a rig input (kFmuLawRigInputs), each
  /// with the FMU input it sets, in the file's order.
  std::vector<std::pair<std::string, std::string>> inputs;
  /// [controller.fmu.outputs]: a command signal's name and the FMU output that gives it (the
  /// valve current's: valve_current, first).
  std::vector<std::pair<std::string, std::string>> outputs;
  std::vector<std::pair<std::string, fmi::StartValue>> parameters;
  /// The FMU as the loader opened it and the mapping it checked against it (resolved once, in
  /// the controller's process; FmuLaw runs them), or null where the loader did not open it.
  std::shared_ptr<const fmi::Fmu> fmu;
  std::shared_ptr<const FmuLawMapping> mapping;
};

/// The settings resolved against a model description, and the law's description: the
/// signals it reads and writes are the ones it is mapped to (law interface version 2), in the
/// table's units (the claims' unit "").
struct FmuLawMapping {
  std::vector<unsigned> output_vrs;  ///< per write, in declared order
  std::vector<unsigned> input_vrs;
  /// Per input_vrs: >= 0 the declared read's index (LawInput::read), < 0 a rig input
  /// (-1 - its index in kFmuLawRigInputs).
  std::vector<int> input_sources;
  std::vector<std::pair<const fmi::Variable*, fmi::StartValue>> starts;
  std::vector<std::string> read_names, write_names;  // storage of the claims' names
  std::vector<SignalClaim> reads, writes;
  LawDescription description;
  FmuLawMapping() = default;
  FmuLawMapping(const FmuLawMapping&) = delete;  // the description points into it
  FmuLawMapping& operator=(const FmuLawMapping&) = delete;
};

/// @nonrt Checks every name against md; an error names the key and the variable.
Expected<std::shared_ptr<const FmuLawMapping>> map_fmu_law(const fmi::ModelDescription& md,
                                                           const FmuLawSettings& s);

/// The description the rig gives the FMU law (name "fmu"; no keys of the rig's own).
const LawDescription& fmu_law_description();

class FmuLaw final : public Law {
 public:
  /// @nonrt Opens and initialises the FMU; the communication step is ctx.dt_s.
  static Expected<std::unique_ptr<FmuLaw>> create(const FmuLawSettings& s, const LawContext& ctx);
  void reset(const LawStart& from) noexcept override { (void)from; }
  double step(const LawInput& in) noexcept override;
  [[nodiscard]] std::span<const double> commands() const noexcept override { return outputs_; }

 private:
  FmuLaw() = default;
  std::unique_ptr<fmi::FmuInstance> fmu_;
  std::shared_ptr<const FmuLawMapping> map_;
  std::vector<double> outputs_;  // sized at set-up
  double dt_s_ = 1e-3;
  std::uint64_t steps_ = 0;     // the FMU's communication points: steps_ * dt_s_, never skipped
  std::vector<double> values_;  // sized at set-up
  bool failed_ = false;
};

}  // namespace hil::control
