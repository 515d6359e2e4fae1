#pragma once
// The signal groups of the two record streams: which MCAP channel (and live Foxglove channel)
// each column goes on, by the column's name (docs/telemetry.md, docs/recordings.md).
#include <string>

namespace hil::rig {

/// @nonrt A plant.csv column's group: state (the true state and load), valve (the current
/// read, applied, the safe state), theta, fmu, timing; a multi-axis plant's pose and, per
/// leg, axis_<leg> (position_<leg> .. force_<leg>).
std::string plant_group(const std::string& column);

/// @nonrt A controller.csv column's group: sensors, reference, commands, state (phase, trust,
/// flags), theta, law, timing; a multi-axis leg's sensors and valve command axis_<leg>.
std::string controller_group(const std::string& column);

/// The group function of a stream ("plant" or "controller").
inline std::string (*group_function(const std::string& stream))(const std::string&) {
  return stream == "plant" ? plant_group : controller_group;
}

}  // namespace hil::rig
