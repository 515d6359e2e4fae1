// [[signals]]: the experiment's signal table (experiment/config_sections.hpp). Each signal has a
// name, a direction (sensor: plant to controller; command: controller to plant), a unit, a span
// and its source or sink on the plant's side; its converter (range, noise, delay, faults, card
// channel) is its [wire.sensors.<name>] or [wire.command.<name>] section. Without [[signals]] the
// table is the paper's: five sensors and the valve current.
#include <algorithm>

#include "controller/control_settings.hpp"
#include "controller/law_wiring.hpp"
#include "experiment/config_sections.hpp"
#include "multi_axis/multi_axis_plant.hpp"

namespace hil::rig {
namespace {

bool is_signal_name(const std::string& s) {
  if (s.empty() || s.size() > 40 || !(s[0] >= 'a' && s[0] <= 'z')) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
}

// One sensor's source, as the table gives it.
struct SourceSpec {
  std::string source;  // a plant output, an FMU variable
  std::optional<double> constant;
};

// The sensor's route on the plant's side; an FMU plant's variable is read by adding it to the
// variables it records (plant.fmu.record).
plant::SensorRoute route_of(Section& entry, const SourceSpec& spec, PlantSettings& plant) {
  plant::SensorRoute r;
  if (spec.constant) {
    r.kind = plant::SensorRoute::Kind::kConstant;
    r.constant = *spec.constant;
    return r;
  }
  if (plant.model == plant::PlantModelKind::kMultiAxis) {
    // The multi-axis plant's outputs by name (multi_axis_plant.hpp): its record's columns.
    const auto names = multi_axis::output_names(plant.multi_axis);
    const auto at = std::find(names.begin(), names.end(), spec.source);
    if (at == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      entry.error("source", "'" + spec.source +
                                "' is not an output of the multi-axis plant (its "
                                "outputs: " +
                                list + ")");
    }
    r.kind = plant::SensorRoute::Kind::kRecorded;
    r.index = static_cast<std::size_t>(at - names.begin());
    return r;
  }
  const bool fmu = plant.model == plant::PlantModelKind::kFmu;
  for (std::size_t i = 0; i < plant::kPlantOutputCount; ++i) {
    if (spec.source != plant::kPlantOutputNames[i]) continue;
    // An FMU's load_force output left unmapped is the rig's load profile, as the cylinder's.
    if (fmu && i + 1 < plant::kPlantOutputCount && plant.fmu.outputs[i].empty()) {
      entry.error("source", "'" + spec.source +
                                "' is not mapped to an FMU output (plant.fmu.outputs." +
                                spec.source + ")");
    }
    r.index = i;
    return r;
  }
  std::string outputs;
  for (const char* n : plant::kPlantOutputNames)
    outputs += (outputs.empty() ? "" : ", ") + std::string(n);
  if (!fmu) {
    entry.error("source", "'" + spec.source + "' is not an output of the cylinder (its outputs: " +
                              outputs + "); an FMU plant also gives its own variables");
  }
  auto& rec = plant.fmu.record;
  auto at = std::find(rec.begin(), rec.end(), spec.source);
  if (at == rec.end()) {
    rec.push_back(spec.source);
    at = rec.end() - 1;
  }
  r.kind = plant::SensorRoute::Kind::kRecorded;
  r.index = static_cast<std::size_t>(at - rec.begin());
  return r;
}

}  // namespace

void read_signal_table(Section& top, WireSettings& wire, PlantSettings& plant) {
  toml::array* entries = top.array_of_tables("signals");
  if (entries == nullptr) {
    // The paper's table, written back so that the resolved file shows it.
    toml::array table;
    for (const auto& c : wire.sensors) {
      table.push_back(toml::table{{"name", c.name}, {"direction", "sensor"}, {"unit", c.unit}});
    }
    for (const auto& c : wire.command) {
      table.push_back(toml::table{{"name", c.name}, {"direction", "command"}, {"unit", c.unit}});
    }
    top.table().insert_or_assign("signals", std::move(table));
    entries = top.array_of_tables("signals");
  }
  const auto defaults_s = default_sensor_channels();
  const auto defaults_c = default_command_channels();
  std::vector<daq::ChannelSettings> sensors, command;
  int valve = -1;
  std::vector<std::size_t> command_channels;
  std::vector<std::string> command_inputs;
  std::vector<int> command_legs;  // a multi-axis plant's: each command channel's leg
  std::vector<SourceSpec> sources;
  std::vector<std::pair<std::size_t, toml::table*>> sensor_entries;  // entry index, table
  for (std::size_t i = 0; i < entries->size(); ++i) {
    toml::table* t = (*entries)[i].as_table();
    if (t == nullptr) top.error("signals", "expected [[signals]] tables");
    Section e(*t, "signals[" + std::to_string(i) + "]", top.file());
    daq::ChannelSettings c;
    e.require("name", c.name);
    if (!is_signal_name(c.name)) {
      e.error("name", "'" + c.name + "' is not a lower-case identifier (a-z, 0-9, _)");
    }
    // controller.csv's sensor_seq and sensor_age_us are the record's own columns.
    if (c.name == "seq" || c.name == "age_us") {
      e.error("name", "'" + c.name + "' is reserved (controller.csv's sensor_" + c.name + ")");
    }
    for (const auto* list : {&sensors, &command}) {
      for (const auto& other : *list) {
        if (other.name == c.name) e.error("name", "signal '" + c.name + "' is named twice");
      }
    }
    std::string direction;
    e.require("direction", direction, "missing: \"sensor\" (plant to controller) or \"command\"");
    if (direction != "sensor" && direction != "command") {
      e.error("direction", "'" + direction + "' is not \"sensor\" or \"command\"");
    }
    const bool sensor = direction == "sensor";
    // A paper's signal starts from its defaults (span, unit); a new one needs its unit.
    const auto& known = sensor ? defaults_s : defaults_c;
    if (auto d = std::find_if(known.begin(), known.end(),
                              [&](const auto& k) { return k.name == c.name; });
        d != known.end()) {
      c = *d;
    } else if (!e.has("unit")) {
      e.error("unit", "missing: the signal's engineering unit (e.g. \"Pa\")");
    }
    e.get("unit", c.unit);
    std::vector<double> span{c.eng_min, c.eng_max};
    e.get_numbers("span", span, 2);
    c.eng_min = span[0];
    c.eng_max = span[1];
    auto& list = sensor ? sensors : command;
    c.channel = static_cast<int>(list.size());  // the card's channel in table order by default
    if (sensor) {
      SourceSpec spec;
      spec.source = c.name;
      if (e.has("constant") && e.has("source"))
        e.error("constant", "give source or constant, not both");
      if (e.has("constant")) {
        double v = 0.0;
        e.get("constant", v);
        spec.constant = v;
      } else {
        e.get("source", spec.source);
      }
      sources.push_back(spec);
      sensor_entries.emplace_back(i, t);
    } else {
      // The valve current, or an FMU plant's input by name (the signal's own name by default).
      std::string sink = c.name;
      e.get("sink", sink);
      const std::size_t channel = command.size();
      if (plant.model == plant::PlantModelKind::kMultiAxis) {
        const auto valves = multi_axis::valve_names(plant.multi_axis);
        const auto at = std::find(valves.begin(), valves.end(), sink);
        if (at == valves.end()) {
          std::string list;
          for (const auto& n : valves) list += (list.empty() ? "" : ", ") + n;
          e.error("sink", "'" + sink + "' is not a valve of the multi-axis plant (its valves: " +
                              list + ")");
        }
        const int leg = static_cast<int>(at - valves.begin());
        if (std::find(command_legs.begin(), command_legs.end(), leg) != command_legs.end()) {
          e.error("sink", "a second command drives " + sink);
        }
        command_legs.push_back(leg);
        command_channels.push_back(channel);
      } else if (sink == "valve_current") {
        if (valve >= 0) e.error("sink", "a second command drives the valve current");
        valve = static_cast<int>(channel);
      } else if (plant.model != plant::PlantModelKind::kFmu) {
        e.error("sink", "'" + sink +
                            "' is not an input of the cylinder (its input: valve_current); an FMU "
                            "plant also takes its own inputs");
      } else {
        command_inputs.push_back(sink);
        command_channels.push_back(channel);
      }
    }
    e.finish();
    list.push_back(c);
  }
  if (sensors.size() > daq::kMaxChannels) {
    top.error("signals", std::to_string(sensors.size()) +
                             " sensor signals; the wire carries at most " +
                             std::to_string(daq::kMaxChannels));
  }
  if (command.size() > daq::kMaxCommandChannels) {
    top.error("signals", std::to_string(command.size()) +
                             " command signals; the wire carries at most " +
                             std::to_string(daq::kMaxCommandChannels));
  }
  if (valve < 0 && plant.model == plant::PlantModelKind::kCylinder) {
    top.error("signals", "no command drives the cylinder's valve_current");
  }
  if (plant.model == plant::PlantModelKind::kMultiAxis) {
    // One valve command per actuator: a leg without one could not be controlled.
    const auto valves = multi_axis::valve_names(plant.multi_axis);
    for (std::size_t leg = 0; leg < valves.size(); ++leg) {
      if (std::find(command_legs.begin(), command_legs.end(), static_cast<int>(leg)) ==
          command_legs.end()) {
        top.error("signals", std::to_string(command_legs.size()) + " valve commands for " +
                                 std::to_string(valves.size()) +
                                 " actuators: no command signal "
                                 "has sink '" +
                                 valves[leg] + "' (plant.legs." + plant.multi_axis.legs[leg].name +
                                 ")");
      }
    }
  }
  plant.command_legs = std::move(command_legs);
  plant.valve_channel = valve;
  plant.command_channels = std::move(command_channels);
  plant.fmu.command_inputs = std::move(command_inputs);
  for (const auto& name : plant.fmu.command_inputs) {
    if (std::find(plant.fmu.record.begin(), plant.fmu.record.end(), name) ==
        plant.fmu.record.end()) {
      plant.fmu.record.push_back(name);  // plant.csv shows each command as the FMU took it
    }
  }
  // Which sensors a law reads is the law's to say (ControlSettings::wiring, resolved with
  // [controller]); the record keeps every other one.
  const std::size_t other =
      static_cast<std::size_t>(std::count_if(sensors.begin(), sensors.end(), [](const auto& c) {
        return std::find(std::begin(plant::kPlantOutputNames), std::end(plant::kPlantOutputNames),
                         c.name) == std::end(plant::kPlantOutputNames);
      }));
  if (other > kMaxOtherSensors) {
    top.error("signals",
              std::to_string(other) +
                  " sensor signals beyond the paper's five; controller.csv records at most " +
                  std::to_string(kMaxOtherSensors) +
                  " of them (each record carries room for them)");
  }
  wire.sensors = std::move(sensors);
  wire.command = std::move(command);
  plant.sensor_routes.clear();
  for (std::size_t j = 0; j < sources.size(); ++j) {
    const auto& [i, t] = sensor_entries[j];
    Section e(*t, "signals[" + std::to_string(i) + "]", top.file());
    plant.sensor_routes.push_back(route_of(e, sources[j], plant));
  }
  // An FMU output of the paper's set that no signal reads is not asked of the FMU (a
  // single-rod FMU need not compute a load pressure for a table without one).
  for (std::size_t i = 0; i < plant::kPlantOutputCount; ++i) {
    plant.fmu.output_read[i] = std::any_of(
        plant.sensor_routes.begin(), plant.sensor_routes.end(),
        [i](const auto& r) { return r.kind == plant::SensorRoute::Kind::kOutput && r.index == i; });
  }
}

// Each law slot's signals against the signal table: the configured law's must resolve (the
// refusal names the law and the signal), the identifier's too where it runs; another slot that
// cannot is left unresolved (a live switch to it is refused by this check on the new file).
void wire_laws(Section& c, control::ControlSettings& s, const WireSettings& wire) {
  const auto table = [](const std::vector<daq::ChannelSettings>& list) {
    std::vector<control::TableSignal> out;
    for (const auto& ch : list) out.push_back({ch.name, ch.unit, ch.eng_min, ch.eng_max});
    return out;
  };
  const auto sensors = table(wire.sensors);
  const auto commands = table(wire.command);
  const std::string key = c.has("mode") ? "mode" : "law";
  for (std::size_t m = 0; m < control::kLawSlots; ++m) {
    const auto mode = static_cast<control::ControlMode>(m);
    const control::LawDescription* d = control::law_in_slot(mode, s.law);
    if (d == nullptr || (mode == control::ControlMode::kExternal && s.law_unresolved)) continue;
    auto w = control::wire_law(*d, sensors, commands, s.u_limit_ma);
    if (w) {
      s.wiring[m] = *w;
    } else if (mode == s.mode) {
      c.error(key, "controller.law '" + s.law_name + "': " + w.error().message);
    }
  }
  if (control::identifies(s)) {
    const auto& identify = *control::law_in_slot(control::ControlMode::kIdentify, nullptr);
    if (auto w = control::wire_law(identify, sensors, commands, s.u_limit_ma); !w) {
      c.error(key, "the identifier (controller.law '" + s.law_name +
                       "') needs the paper's five "
                       "sensors: " +
                       w.error().message);
    }
  }
}

// Each actuator of a multi-axis table, for the identifier per axis: its leg's four sensors
// and its valve's command, by name and unit.
void wire_axes(Section& c, control::ControlSettings& s, const WireSettings& wire) {
  s.axes.clear();
  if (!s.identification.per_axis) return;
  const auto sensor = [&](const std::string& name, const char* unit) -> std::optional<std::size_t> {
    for (std::size_t i = 0; i < wire.sensors.size(); ++i) {
      if (wire.sensors[i].name == name && wire.sensors[i].unit == unit) return i;
    }
    return std::nullopt;
  };
  for (const auto& ch : wire.sensors) {
    const std::string prefix = "position_";
    if (ch.name.rfind(prefix, 0) != 0 || ch.name.size() == prefix.size()) continue;
    const std::string leg = ch.name.substr(prefix.size());
    control::AxisWiring a;
    a.name = leg;
    const auto p = sensor("position_" + leg, "m"), v = sensor("velocity_" + leg, "m/s");
    const auto pl = sensor("load_pressure_" + leg, "Pa"), x = sensor("spool_" + leg, "m");
    std::optional<std::size_t> u;
    for (std::size_t i = 0; i < wire.command.size(); ++i) {
      if (wire.command[i].name == "valve_current_" + leg && wire.command[i].unit == "mA") u = i;
    }
    if (!p || !v || !pl || !x || !u) {
      c.error("identification.per_axis",
              "axis '" + leg + "' needs position_" + leg + " [m], velocity_" + leg +
                  " [m/s], load_pressure_" + leg + " [Pa], spool_" + leg +
                  " [m] and the command valve_current_" + leg + " [mA] in the signal table");
    }
    a.sensors = {*p, *v, *pl, *x};
    a.command = *u;
    for (std::size_t k = 0; k < 4; ++k) a.noise_rms[k] = noise_rms(wire.sensors[a.sensors[k]]);
    s.axes.push_back(a);
  }
  if (s.axes.empty()) {
    c.error("identification.per_axis",
            "the signal table has no axis (position_<leg>, velocity_<leg>, load_pressure_<leg>, "
            "spool_<leg> and valve_current_<leg>)");
  }
}

}  // namespace hil::rig
