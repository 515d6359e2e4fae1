#include "plant_sim/cylinder_settings.hpp"

#include <string_view>
#include <utility>
#include <vector>

namespace hil::plant {
// One table of the parameters by config name, so validation, scaling and an FMU's parameters
// cannot disagree.
const std::vector<std::pair<const char*, double CylinderSettings::*>>& cylinder_fields() {
  static const std::vector<std::pair<const char*, double CylinderSettings::*>> kFields = {
      {"spring_stiffness_n_per_m", &CylinderSettings::spring_stiffness_n_per_m},
      {"damping_n_s_per_m", &CylinderSettings::damping_n_s_per_m},
      {"piston_diameter_m", &CylinderSettings::piston_diameter_m},
      {"rod_diameter_m", &CylinderSettings::rod_diameter_m},
      {"load_mass_kg", &CylinderSettings::load_mass_kg},
      {"bulk_modulus_pa", &CylinderSettings::bulk_modulus_pa},
      {"discharge_coefficient", &CylinderSettings::discharge_coefficient},
      {"spool_diameter_m", &CylinderSettings::spool_diameter_m},
      {"supply_pressure_pa", &CylinderSettings::supply_pressure_pa},
      {"tanh_gain_per_m", &CylinderSettings::tanh_gain_per_m},
      {"oil_density_kg_per_m3", &CylinderSettings::oil_density_kg_per_m3},
      {"valve_time_constant_s", &CylinderSettings::valve_time_constant_s},
      {"valve_gain_m_per_ma", &CylinderSettings::valve_gain_m_per_ma},
      {"leak_gap_width_m", &CylinderSettings::leak_gap_width_m},
      {"leak_gap_height_m", &CylinderSettings::leak_gap_height_m},
      {"oil_viscosity_pa_s", &CylinderSettings::oil_viscosity_pa_s},
      {"leak_length_m", &CylinderSettings::leak_length_m},
      {"total_volume_m3", &CylinderSettings::total_volume_m3}};
  return kFields;
}

Expected<void> CylinderSettings::validate() const {
  for (const auto& [name, member] : cylinder_fields()) {
    const double v = this->*member;
    // Damping and spring stiffness may be zero (a free mass); everything else must be positive.
    const std::string_view n =
        name;  // no allocation: the FMU of the cylinder validates in its loop
    const bool may_be_zero = n == "damping_n_s_per_m" || n == "spring_stiffness_n_per_m";
    if (!std::isfinite(v) || v < 0.0 || (!may_be_zero && v == 0.0)) {
      return fail_key(std::string("plant.") + name,
                      std::to_string(v) + " is out of range: must be " +
                          (may_be_zero ? ">= 0" : "> 0") + " and finite");
    }
  }
  if (discharge_coefficient > 1.0) {
    return fail_key("plant.discharge_coefficient", "must be <= 1");
  }
  if (rod_diameter_m >= piston_diameter_m) {
    return fail_key("plant.rod_diameter_m", "must be smaller than plant.piston_diameter_m");
  }
  return {};
}

Expected<void> CylinderSettings::scale(const std::string& name, double factor) {
  for (const auto& [field, member] : cylinder_fields()) {
    if (name == field) {
      this->*member *= factor;
      return validate();
    }
  }
  return fail("unknown plant parameter '" + name + "'");
}

}  // namespace hil::plant
