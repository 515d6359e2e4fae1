#pragma once
// The plant's settings beyond the cylinder's (cylinder_settings.hpp): its load profile and its
// scheduled parameter changes. Apart from the classes so that the loader includes only them.
#include <cstddef>
#include <string>

#include "plant_sim/cylinder_settings.hpp"
#include "plant_sim/load_profile.hpp"

namespace hil::plant {

/// Scheduled changes a run may hold (the simulator builds every model up front).
inline constexpr std::size_t kMaxParameterChanges = 8;

/// A scheduled change of one physical parameter: at time_s, parameter *= factor.
struct ParameterChange {
  double time_s = 0.0;
  std::string parameter;  ///< a CylinderSettings field name, e.g. "bulk_modulus_pa"
  double factor = 1.0;
};

}  // namespace hil::plant
