#include "rig/record_groups.hpp"

#include "experiment/config.hpp"

namespace hil::rig {

std::string plant_group(const std::string& column) {
  static const char* const kState[] = {"x1_m", "x2_m_s", "x3_pa", "x4_m", "load_force_n"};
  for (const char* c : kState) {
    if (column == c) return "state";
  }
  if (column == "u_command_ma" || column == "u_applied_ma" || column == "safe") return "valve";
  if (column.rfind("theta", 0) == 0) return "theta";
  if (column.rfind("fmu_", 0) == 0) return "fmu";
  return "timing";
}

std::string controller_group(const std::string& column) {
  const auto starts = [&column](const char* p) { return column.rfind(p, 0) == 0; };
  for (const char* c : kSensorColumns) {
    if (column == c) return "sensors";
  }
  if (starts("sensor_") && column != "sensor_seq" && column != "sensor_age_us") return "sensors";
  if (column == "x_d_m" || column == "error_measured_m") return "reference";
  if (column == "u_ma" || starts("command_")) return "commands";
  if (column == "phase" || column == "trusted" || column == "flags") return "state";
  if (starts("theta") || starts("cond")) return "theta";
  if (starts("law_")) return "law";
  return "timing";
}

}  // namespace hil::rig
