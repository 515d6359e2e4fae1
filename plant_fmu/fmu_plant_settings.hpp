#pragma once
// plant.model = "fmu": which FMU, and how its variables meet the rig (docs/fmi.md). Apart from
// the classes so that the loader includes only them.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "fmi/model_description.hpp"

namespace hil::fmi {
class Fmu;
}

namespace hil::plant {

struct FmuMapping;

/// The built-in cylinder, a plant in an FMU, or several cylinders on one rigid body
/// (multi_axis/).
enum class PlantModelKind : std::uint8_t { kCylinder, kFmu, kMultiAxis };

/// FMU inputs driven by command signals other than the valve current, at most (the wire's).
inline constexpr std::size_t kMaxFmuCommands = 8;
/// Variables recorded in plant.csv beyond the cylinder's columns, at most: an FMU's
/// (fmu_<name>), or a multi-axis plant's outputs (six legs' five and the pose: 36).
inline constexpr std::size_t kMaxFmuRecorded = 40;

struct FmuPlantSettings {
  std::string path;  ///< the .fmu, resolved against the file that names it
  std::string guid;  ///< if set, the model description's GUID must be this
  std::string valve_current = "valve_current_ma";  ///< the FMU input that takes u, mA
  std::string load_force;  ///< the FMU input that takes the rig's load force F_L(t) ("" none)
  /// The FMU output behind each sensor channel, in wire order (position, velocity,
  /// load_pressure, spool_position, load_force); "" for load_force: the rig's F_L(t).
  std::array<std::string, 5> outputs{"x1_m", "x2_m_s", "x3_pa", "x4_m", ""};
  /// A signal of the table reads output i: it must exist. One that none reads is mapped if
  /// the FMU has it (plant.csv's x columns) and left out if not (a single-rod FMU need not
  /// compute a load pressure for a table without one).
  std::array<bool, 5> output_read{true, true, true, true, false};
  /// Start values set by name before initialisation (types checked against the description).
  std::vector<std::pair<std::string, fmi::StartValue>> parameters;
  /// Hand the FMU the rig's own [plant], [plant.limits] and [load] keys as parameters of the
  /// same names ([load] as load_<key>; the FMU of the rig's cylinder has them): a run with the
  /// cylinder's FMU then is the built-in run.
  bool rig_parameters = false;
  std::vector<std::string> record;  ///< further variables into plant.csv
  /// The FMU inputs of the table's command signals other than the valve current, in
  /// PlantSettings::command_channels' order (the signal table's sinks).
  std::vector<std::string> command_inputs;
  /// The FMU as the loader opened it and the mapping it checked against it (resolved once,
  /// in the plant's process; FmuPlant runs them), or null where the loader did not open it.
  std::shared_ptr<const fmi::Fmu> fmu;
  std::shared_ptr<const FmuMapping> mapping;
};

}  // namespace hil::plant
