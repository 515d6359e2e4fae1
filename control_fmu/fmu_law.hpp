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

/// What the FMU may be given, by [controller.fmu.inputs] key, in this order.
inline constexpr std::array<const char*, 9> kFmuLawInputNames = {
    "position",   "velocity",  "load_pressure",      "spool_position",
    "load_force", "reference", "reference_velocity", "reference_acceleration",
    "time"};

struct FmuLawMapping;

struct FmuLawSettings {
  std::string path;  ///< resolved against the file that names it
  std::string guid;  ///< if set, the model description's GUID must be this
  std::string valve_current = "valve_current_ma";              ///< the FMU output that is u, mA
  std::array<std::string, kFmuLawInputNames.size()> inputs{};  ///< "" not given
  std::vector<std::pair<std::string, fmi::StartValue>> parameters;
  /// The FMU as the loader opened it and the mapping it checked against it (resolved once, in
  /// the controller's process; FmuLaw runs them), or null where the loader did not open it.
  std::shared_ptr<const fmi::Fmu> fmu;
  std::shared_ptr<const FmuLawMapping> mapping;
};

/// The settings resolved against a model description.
struct FmuLawMapping {
  unsigned valve_current = 0;
  std::vector<unsigned> input_vrs;
  std::vector<int> input_sources;  ///< index into kFmuLawInputNames, per input_vrs
  std::vector<std::pair<const fmi::Variable*, fmi::StartValue>> starts;
};

/// @nonrt Checks every name against md; an error names the key and the variable.
Expected<FmuLawMapping> map_fmu_law(const fmi::ModelDescription& md, const FmuLawSettings& s);

/// The description the rig gives the FMU law (name "fmu"; no keys of the rig's own).
const LawDescription& fmu_law_description();

class FmuLaw final : public Law {
 public:
  /// @nonrt Opens and initialises the FMU; the communication step is ctx.dt_s.
  static Expected<std::unique_ptr<FmuLaw>> create(const FmuLawSettings& s, const LawContext& ctx);
  void reset(const LawStart& from) noexcept override { (void)from; }
  double step(const LawInput& in) noexcept override;

 private:
  FmuLaw() = default;
  std::unique_ptr<fmi::FmuInstance> fmu_;
  FmuLawMapping map_;
  double dt_s_ = 1e-3;
  std::uint64_t steps_ = 0;     // the FMU's communication points: steps_ * dt_s_, never skipped
  std::vector<double> values_;  // sized at set-up
  bool failed_ = false;
};

}  // namespace hil::control
