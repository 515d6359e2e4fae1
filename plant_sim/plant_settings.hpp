#pragma once
// The plant's settings beyond the cylinder's (cylinder_settings.hpp): its load profile and its
// scheduled parameter changes. Apart from the classes so that the loader includes only them.
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <string>

#include "plant_sim/cylinder_settings.hpp"
#include "plant_sim/load_profile.hpp"

namespace hil::plant {

/// The plant's named outputs, in this order (the paper's sensor set): the state x1..x4 and the
/// load force. A sensor signal of the experiment's signal table names its source among these.
inline constexpr const char* kPlantOutputNames[] = {"position", "velocity", "load_pressure",
                                                    "spool_position", "load_force"};
inline constexpr std::size_t kPlantOutputCount = std::size(kPlantOutputNames);

/// Where a sensor signal comes from on the plant's side, resolved from the signal table.
struct SensorRoute {
  enum class Kind : std::uint8_t {
    kOutput,    ///< plant output `index` (kPlantOutputNames)
    kRecorded,  ///< an FMU plant's recorded variable `index` (plant.fmu.record)
    kConstant,  ///< `constant`
  };
  Kind kind = Kind::kOutput;
  std::size_t index = 0;
  double constant = 0.0;
};

/// Scheduled changes a run may hold (the simulator builds every model up front).
inline constexpr std::size_t kMaxParameterChanges = 8;

/// A scheduled change of one physical parameter: at time_s, parameter *= factor.
struct ParameterChange {
  double time_s = 0.0;
  std::string parameter;  ///< a CylinderSettings field name, e.g. "bulk_modulus_pa"
  double factor = 1.0;
};

}  // namespace hil::plant
