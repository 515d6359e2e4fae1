#include "controller_process/controller_loop_settings.hpp"

#include <algorithm>

namespace hil::control {

ControllerLoopSettings ControllerLoopSettings::of(const rig::ExperimentSettings& cfg) {
  ControllerLoopSettings s;
  s.control = cfg.control;
  s.mode = cfg.mode;
  s.sync = cfg.wire.sync;
  s.network_wire = cfg.wire.kind == rig::WireKind::kDds;
  s.period_s = cfg.period_s;
  s.plant_period_s = cfg.plant.period_s;
  s.clock_error_ppm = cfg.wire.clock_error_ppm;
  s.telemetry_decimation = cfg.rig.telemetry_decimation;
  s.clocks = rig::SampleClocks::of(cfg);
  s.beat = rig::ControllerTiming::of(cfg).beat;
  s.schedule = cfg.schedule;
  s.adc = rig::live_settings_of(cfg).sensors;
  s.sensor_count = cfg.wire.sensors.size();
  s.command_count = cfg.wire.command.size();
  s.valve_channel = cfg.plant.valve_channel;
  for (std::size_t c = 0; c < cfg.wire.command.size(); ++c) {
    if (static_cast<int>(c) == s.valve_channel) continue;
    s.other_commands.push_back(c);
    s.other_command_names.push_back(cfg.wire.command[c].name);
  }
  // The paper's signals by name; the rest recorded as sensor_<name>.
  s.measured.fill(-1);
  for (std::size_t c = 0; c < cfg.wire.sensors.size(); ++c) {
    bool measured = false;
    for (int i = 0; i < kSensorChannels; ++i) {
      if (cfg.wire.sensors[c].name == rig::kSensorNames[i]) {
        s.measured[i] = static_cast<int>(c);
        measured = true;
      }
    }
    if (!measured) {
      s.other_sensors.push_back(c);
      s.other_sensor_names.push_back(cfg.wire.sensors[c].name);
    }
  }
  // The guard judges what the laws that can run read (the rig's own laws', in Measurement's
  // order, first), and nothing else: an unused channel may hold one code.
  s.guarded.clear();
  for (const LawWiring& w : cfg.control.wiring) {
    if (!w.resolved) continue;
    for (std::size_t i = 0; i < w.read_count; ++i) {
      if (std::find(s.guarded.begin(), s.guarded.end(), w.reads[i]) == s.guarded.end())
        s.guarded.push_back(w.reads[i]);
    }
  }
  if (s.guarded.empty()) {
    for (const int c : s.measured) {
      if (c >= 0) s.guarded.push_back(static_cast<std::size_t>(c));
    }
  }
  return s;
}

}  // namespace hil::control
