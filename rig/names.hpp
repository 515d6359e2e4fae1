#pragma once
// The names the rig's C++ defines once and its scripts, tests and page show: theta's
// (core/theta.hpp) and the controller's phases (controller/law.hpp). rig_names writes them
// into the build's share/ehs_hil/names.json (scripts/rig_names.py), the scope serves them at
// /api/names (its page).
#include <string>

#include "controller/law.hpp"
#include "core/theta.hpp"
#include "experiment/config.hpp"
#include "rig/json.hpp"

namespace hil::rig {

/// @nonrt {"theta": [...], "phases": {"identify": 0, ...}, "sensor_columns": {"position":
/// "x1_m", ...}} (the paper's sensors' controller.csv columns; any other's is sensor_<name>)
inline std::string names_json() {
  Json j;
  j.begin_object().begin_array("theta");
  for (const char* t : kThetaNames) j.value(nullptr, t);
  j.end_array().begin_object("phases");
  int n = 0;
  for (const char* p : control::kPhaseNames) j.value(p, n++);
  j.end_object().begin_object("sensor_columns");
  for (std::size_t i = 0; i < std::size(kSensorColumns); ++i)
    j.value(kSensorNames[i], kSensorColumns[i]);
  j.end_object().end_object();
  return j.str();
}

}  // namespace hil::rig
