#include "rig/record_groups.hpp"

#include "experiment/config.hpp"

namespace hil::rig {

namespace {

// A multi-axis plant's per-leg signal (position_<leg>, ..., valve_current_<leg>; a leg's name
// has no underscore, MultiAxisSettings::validate): its leg's group, "axis_<leg>"; else "".
std::string axis_of(const std::string& name) {
  static const char* const kLeg[] = {"position_", "velocity_", "load_pressure_",
                                     "spool_",    "force_",    "valve_current_"};
  for (const char* p : kLeg) {
    const std::string prefix(p);
    if (name.size() > prefix.size() && name.rfind(prefix, 0) == 0 &&
        name.find('_', prefix.size()) == std::string::npos) {
      return "axis_" + name.substr(prefix.size());
    }
  }
  return "";
}

}  // namespace

std::string plant_group(const std::string& column) {
  static const char* const kState[] = {"x1_m", "x2_m_s", "x3_pa", "x4_m", "load_force_n"};
  for (const char* c : kState) {
    if (column == c) return "state";
  }
  if (column == "u_command_ma" || column == "u_applied_ma" || column == "safe") return "valve";
  if (column.rfind("theta", 0) == 0) return "theta";
  if (column.rfind("fmu_", 0) == 0) return "fmu";
  if (column.rfind("pose_", 0) == 0) return "pose";
  if (auto axis = axis_of(column); !axis.empty()) return axis;
  return "timing";
}

std::string controller_group(const std::string& column) {
  const auto starts = [&column](const char* p) { return column.rfind(p, 0) == 0; };
  for (const char* c : kSensorColumns) {
    if (column == c) return "sensors";
  }
  if (starts("sensor_") && column != "sensor_seq" && column != "sensor_age_us") {
    const std::string axis = axis_of(column.substr(7));
    return axis.empty() ? "sensors" : axis;
  }
  if (starts("command_")) {
    const std::string axis = axis_of(column.substr(8));
    if (!axis.empty()) return axis;
  }
  if (column == "x_d_m" || column == "error_measured_m") return "reference";
  if (column == "u_ma" || starts("command_")) return "commands";
  if (column == "phase" || column == "trusted" || column == "flags") return "state";
  if (starts("theta") || starts("cond")) return "theta";
  if (starts("law_")) return "law";
  return "timing";
}

}  // namespace hil::rig
