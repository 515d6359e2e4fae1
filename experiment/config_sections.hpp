#pragma once
// The readers of the experiment file's sections, one per settings struct (internal to the
// loader). Each fills its settings from a Section, with the struct's initializers as defaults,
// and checks the keys' types; ranges are the settings' own validate().
#include <string>
#include <utility>
#include <vector>

#include "experiment/config.hpp"
#include "experiment/toml_reader.hpp"
#include "fmi/model_description.hpp"

namespace hil::rig {

void read_experiment(Section e, ExperimentSettings& cfg);
void read_rig(Section r, RigSettings& rig);
void read_wire(Section w, WireSettings& wire);
/// [[signals]] (or the paper's table): wire.sensors and wire.command in table order, with
/// their names, units and spans, and each sensor's route on the plant's side; after
/// read_plant (an FMU plant's variables join plant.fmu.record), before read_wire.
void read_signal_table(Section& top, WireSettings& wire, PlantSettings& plant);
/// "position, velocity, ...": for messages.
std::string signal_names(const std::vector<daq::ChannelSettings>& channels);
/// The plant's FMU opened and its mapping checked against the model description (the plant's
/// process); after the signal table.
void open_plant_fmu(Section& p, PlantSettings& plant);
void read_plant(Section p, PlantSettings& plant);
/// A cylinder's keys (Table 1's names) and its end stops' ([plant.limits]).
void read_params(Section& p, plant::CylinderSettings& c);
void read_limits(Section l, plant::LimitSettings& lim);
/// plant.model = "multi_axis": [plant.geometry], [plant.body], plant.start_pose and the legs'
/// own tables ([plant.legs.<name>]), from [plant]'s cylinder and limits; the start pose
/// checked (held, within every stroke).
void read_multi_axis(Section& p, PlantSettings& plant);
void read_load(Section l, plant::LoadProfile& load);
/// [controller]; after the signal table, against which the laws' signals are resolved
/// (ControlSettings::wiring).
void read_controller(Section c, control::ControlSettings& s, bool open_law,
                     const WireSettings& wire);
void read_signal(Section s, control::Signal& g);
/// Each law slot's signals against the signal table (ControlSettings::wiring); the configured
/// law's, and the identifier's where it runs, must resolve: else an error at controller.law.
void wire_laws(Section& c, control::ControlSettings& s, const WireSettings& wire);
/// identification.per_axis: each actuator's signals in the table (position_<leg>,
/// velocity_<leg>, load_pressure_<leg>, spool_<leg>, valve_current_<leg>), into s.axes.
void wire_axes(Section& c, control::ControlSettings& s, const WireSettings& wire);
/// A sensor channel's noise and quantisation at the controller's card, rms: 1 LSB of 16 bits
/// over its span, uniform (LSB^2 / 12), and its ADC noise.
double noise_rms(const daq::ChannelSettings& ch);

/// [plant.fmu.parameters], [controller.fmu.parameters]: any keys, each a start value of its
/// TOML type (number, integer, boolean, string).
void read_fmu_starts(Section s, std::vector<std::pair<std::string, fmi::StartValue>>& out);
/// A path relative to the file of section s (as experiment.plant_file is), else as given.
std::string resolve_against(const Section& s, const std::string& path);

/// Reads every section of root (overrides applied, the plant file filled in), derives the
/// controller's view of the loop's timing and validates; throws a ConfigError.
ExperimentSettings resolve_root(toml::table& root, const std::string& path, Resolve resolve);

}  // namespace hil::rig
